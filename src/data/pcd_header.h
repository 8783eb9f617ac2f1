#pragma once
/// \file
/// The header of a PCD file (Point Cloud Library format, v0.5-0.7), parsed and validated in
/// full before any point is read: every number strict (no sign, no overflow), every per-field
/// list as long as FIELDS, every product checked, and the data size the header announces
/// checked against the bytes that follow it. A file that passes cannot make the reader
/// allocate more than a small multiple of its own size.
///
/// Layout of the data that follows `DATA`:
/// - ascii: one line per point, sum(COUNT) numbers separated by spaces;
/// - binary: POINTS records of `point_step` bytes, fields interleaved (field f of point i at
///   i * point_step + offset[f]);
/// - binary_compressed: uint32 compressed size, uint32 uncompressed size, then an LZF block
///   that expands to the fields one after the other (field f of point i at
///   points * offset[f] + i * size[f] * count[f]).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lidarpr::data {

enum class PcdData { kAscii, kBinary, kBinaryCompressed };

struct PcdField {
  std::string name;
  std::uint32_t size = 4;   ///< bytes per element: 1, 2, 4 or 8
  char type = 'F';          ///< 'I' signed, 'U' unsigned, 'F' floating point
  std::uint32_t count = 1;  ///< elements per point
  std::size_t offset = 0;   ///< bytes before this field within a point record
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 0, points = 0;
  PcdData data = PcdData::kAscii;
  std::size_t point_step = 0;        ///< bytes per point (sum of size * count)
  std::size_t values_per_point = 0;  ///< numbers per point (sum of count)
  std::size_t data_offset = 0;       ///< first byte after the DATA line

  /// The field called `name`, or nullptr.
  const PcdField* find(std::string_view name) const;
};

/// Limits on what a header may announce.
inline constexpr std::size_t kPcdMaxHeaderBytes = 1u << 16;
inline constexpr std::size_t kPcdMaxFields = 256;
inline constexpr std::uint32_t kPcdMaxCount = 1u << 16;  ///< elements of one field

/// Parses and validates the header at the start of `file` (the whole file's bytes);
/// throws lidarpr::Error naming `origin` and the offending key and value. Checks that a
/// binary body holds POINTS * point_step bytes and that a compressed body's sizes are
/// consistent with the file; an ascii body is checked while it is read.
PcdHeader parse_pcd_header(std::string_view file, const std::string& origin);

}  // namespace lidarpr::data
