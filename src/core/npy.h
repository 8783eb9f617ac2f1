#pragma once
/// \file
/// NumPy .npy files (format 1.0/2.0/3.0, little-endian, C order), the exchange format of
/// descriptor banks and debugging dumps. Files are written atomically.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"

namespace lidarpr {

enum class DType { kFloat16, kFloat32, kFloat64, kInt32, kInt64, kUInt8, kUInt16, kUInt32 };

std::size_t dtype_size(DType dtype);
/// NumPy's descr string, e.g. "<f4".
std::string dtype_descr(DType dtype);
/// Human name, e.g. "float32".
std::string dtype_name(DType dtype);

template <typename T>
struct DTypeOf;
template <>
struct DTypeOf<float> {
  static constexpr DType value = DType::kFloat32;
};
template <>
struct DTypeOf<double> {
  static constexpr DType value = DType::kFloat64;
};
template <>
struct DTypeOf<std::int32_t> {
  static constexpr DType value = DType::kInt32;
};
template <>
struct DTypeOf<std::int64_t> {
  static constexpr DType value = DType::kInt64;
};
template <>
struct DTypeOf<std::uint8_t> {
  static constexpr DType value = DType::kUInt8;
};
template <>
struct DTypeOf<std::uint16_t> {
  static constexpr DType value = DType::kUInt16;
};
template <>
struct DTypeOf<std::uint32_t> {
  static constexpr DType value = DType::kUInt32;
};

/// An array read from a .npy file: raw little-endian bytes in C order.
struct NpyArray {
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> bytes;
  std::string origin;  ///< the file (or name) it was read from, for messages

  std::int64_t element_count() const;

  /// Typed view; throws lidarpr::Error when T does not match the stored dtype.
  template <typename T>
  const T* data() const {
    if (DTypeOf<T>::value != dtype) {
      fail("{}: npy array holds {}, but {} was expected", origin.empty() ? "npy data" : origin,
           dtype_name(dtype), dtype_name(DTypeOf<T>::value));
    }
    return reinterpret_cast<const T*>(bytes.data());
  }
};

/// Serialises an array to .npy bytes. `data` holds product(shape) elements of `dtype`.
std::string encode_npy(DType dtype, const void* data, const std::vector<std::int64_t>& shape);

/// Parses .npy bytes; `origin` names the file in error messages.
NpyArray decode_npy(const std::string& bytes, const std::string& origin);

void write_npy(const std::filesystem::path& path, DType dtype, const void* data,
               const std::vector<std::int64_t>& shape);

template <typename T>
void write_npy(const std::filesystem::path& path, const std::vector<T>& values,
               const std::vector<std::int64_t>& shape) {
  write_npy(path, DTypeOf<T>::value, values.data(), shape);
}

NpyArray read_npy(const std::filesystem::path& path);

}  // namespace lidarpr
