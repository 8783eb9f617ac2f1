#include "core/npy.h"

#include <cstdint>
#include <cstring>
#include <optional>
#include <regex>

#include "core/atomic_file.h"
#include "core/checked_size.h"

namespace lidarpr {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;
// NumPy aligns the data start to 64 bytes so memory-mapped arrays are aligned.
constexpr std::size_t kAlignment = 64;

struct DTypeInfo {
  DType dtype;
  const char* descr;
  const char* name;
  std::size_t size;
};

constexpr DTypeInfo kDTypes[] = {
    {DType::kFloat16, "<f2", "float16", 2}, {DType::kFloat32, "<f4", "float32", 4},
    {DType::kFloat64, "<f8", "float64", 8}, {DType::kInt32, "<i4", "int32", 4},
    {DType::kInt64, "<i8", "int64", 8},     {DType::kUInt8, "|u1", "uint8", 1},
    {DType::kUInt16, "<u2", "uint16", 2},   {DType::kUInt32, "<u4", "uint32", 4},
};

const DTypeInfo& info(DType dtype) {
  for (const auto& entry : kDTypes) {
    if (entry.dtype == dtype) return entry;
  }
  throw InternalError("unknown DType");
}

std::int64_t product(const std::vector<std::int64_t>& shape) {
  std::int64_t count = 1;
  for (auto extent : shape) count *= extent;
  return count;
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
  if (shape.size() == 1) return fmt::format("({},)", shape[0]);
  return fmt::format("({})", fmt::join(shape, ", "));
}

DType parse_descr(const std::string& descr, const std::string& origin) {
  for (const auto& entry : kDTypes) {
    if (descr == entry.descr) return entry.dtype;
  }
  // "<u1" and "|u1" are the same thing; numpy writes the latter.
  if (descr == "<u1") return DType::kUInt8;
  if (!descr.empty() && descr[0] == '>') {
    fail("{}: big-endian npy data ('{}') is not supported; save it little-endian", origin, descr);
  }
  fail("{}: npy dtype '{}' is not supported (expected one of f2 f4 f8 i4 i8 u1 u2 u4)", origin,
       descr);
}

}  // namespace

std::size_t dtype_size(DType dtype) {
  return info(dtype).size;
}
std::string dtype_descr(DType dtype) {
  return info(dtype).descr;
}
std::string dtype_name(DType dtype) {
  return info(dtype).name;
}

std::int64_t NpyArray::element_count() const {
  return product(shape);
}

std::string encode_npy(DType dtype, const void* data, const std::vector<std::int64_t>& shape) {
  for (auto extent : shape) {
    if (extent < 0) throw InternalError("encode_npy: negative extent");
  }
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
                                   dtype_descr(dtype), shape_text(shape));
  // Version 1.0 stores the header length in 2 bytes; 2.0 in 4.
  const bool wide = header.size() + 1 + kMagicSize + 4 > 65535;
  const std::size_t prefix = kMagicSize + 2 + (wide ? 4 : 2);
  const std::size_t padded =
      (prefix + header.size() + 1 + kAlignment - 1) / kAlignment * kAlignment;
  header.append(padded - prefix - header.size() - 1, ' ');
  header.push_back('\n');

  const std::size_t payload = static_cast<std::size_t>(product(shape)) * dtype_size(dtype);
  std::string out;
  out.reserve(padded + payload);
  out.append(kMagic, kMagicSize);
  out.push_back(static_cast<char>(wide ? 2 : 1));
  out.push_back(0);
  const auto length = static_cast<std::uint32_t>(header.size());
  out.push_back(static_cast<char>(length & 0xff));
  out.push_back(static_cast<char>((length >> 8) & 0xff));
  if (wide) {
    out.push_back(static_cast<char>((length >> 16) & 0xff));
    out.push_back(static_cast<char>((length >> 24) & 0xff));
  }
  out += header;
  out.append(static_cast<const char*>(data), payload);
  return out;
}

NpyArray decode_npy(const std::string& bytes, const std::string& origin) {
  if (bytes.size() < kMagicSize + 4 || std::memcmp(bytes.data(), kMagic, kMagicSize) != 0) {
    fail("{}: not a .npy file (missing the \\x93NUMPY magic)", origin);
  }
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_length = 0;
  std::size_t header_start = 0;
  auto byte = [&](std::size_t i) {
    return static_cast<std::size_t>(static_cast<unsigned char>(bytes[i]));
  };
  if (major == 1) {
    header_length = byte(8) | (byte(9) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) fail("{}: truncated npy header", origin);
    header_length = byte(8) | (byte(9) << 8) | (byte(10) << 16) | (byte(11) << 24);
    header_start = 12;
  } else {
    fail("{}: npy format version {} is not supported (expected 1, 2 or 3)", origin, major);
  }
  if (header_start + header_length > bytes.size()) fail("{}: truncated npy header", origin);
  const std::string header = bytes.substr(header_start, header_length);

  static const std::regex descr_re(R"('descr'\s*:\s*'([^']*)')");
  static const std::regex order_re(R"('fortran_order'\s*:\s*(True|False))");
  static const std::regex shape_re(R"('shape'\s*:\s*\(([^)]*)\))");
  std::smatch match;
  NpyArray array;
  array.origin = origin;
  if (!std::regex_search(header, match, descr_re)) fail("{}: npy header has no 'descr'", origin);
  array.dtype = parse_descr(match[1].str(), origin);
  if (!std::regex_search(header, match, order_re)) {
    fail("{}: npy header has no 'fortran_order'", origin);
  }
  if (match[1].str() == "True") {
    fail("{}: Fortran-ordered npy arrays are not supported; save with np.ascontiguousarray",
         origin);
  }
  if (!std::regex_search(header, match, shape_re)) fail("{}: npy header has no 'shape'", origin);
  const std::string dims = match[1].str();
  static const std::regex number_re(R"(\d+)");
  // The byte count is computed with overflow checks: a hostile shape such as (2**61, 8)
  // must not wrap around to a small number.
  std::optional<std::uint64_t> expected = dtype_size(array.dtype);
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), number_re);
       it != std::sregex_iterator(); ++it) {
    const auto extent = parse_unsigned(it->str());
    if (!extent || *extent > static_cast<std::uint64_t>(INT64_MAX)) {
      fail("{}: npy shape ({}) has an extent too large for any file", origin, dims.substr(0, 80));
    }
    array.shape.push_back(static_cast<std::int64_t>(*extent));
    if (expected) expected = checked_multiply(*expected, *extent);
  }

  const std::size_t data_start = header_start + header_length;
  if (!expected) {
    fail("{}: npy data holds {} bytes, but shape {} of {} needs more bytes than any file holds",
         origin, bytes.size() - data_start, shape_text(array.shape), dtype_name(array.dtype));
  }
  if (bytes.size() - data_start != *expected) {
    fail("{}: npy data holds {} bytes, but shape {} of {} needs {}", origin,
         bytes.size() - data_start, shape_text(array.shape), dtype_name(array.dtype), *expected);
  }
  array.bytes.assign(bytes.begin() + static_cast<std::ptrdiff_t>(data_start), bytes.end());
  return array;
}

void write_npy(const std::filesystem::path& path, DType dtype, const void* data,
               const std::vector<std::int64_t>& shape) {
  atomic_write_file(path, encode_npy(dtype, data, shape));
}

NpyArray read_npy(const std::filesystem::path& path) {
  return decode_npy(read_file(path), path.string());
}

}  // namespace lidarpr
