// PCD files read without PCL: PCL 1.13 trusts the header (a negative COUNT segfaults, a
// 130-byte file can make it allocate gigabytes), so the header is validated in full
// (pcd_header.h) and the body decoded here with every size checked first.
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/lzf.h"
#include "data/pcd_header.h"
#include "data/scan_readers.h"

namespace lidarpr::data {
namespace {

/// Reads element 0 of one field of one point from raw little-endian bytes.
double decode_value(const PcdField& field, const std::uint8_t* p) {
  auto get = [p](auto value) {
    std::memcpy(&value, p, sizeof(value));
    return static_cast<double>(value);
  };
  switch (field.type) {
    case 'F':
      return field.size == 4 ? get(float{}) : get(double{});
    case 'I':
      switch (field.size) {
        case 1:
          return get(std::int8_t{});
        case 2:
          return get(std::int16_t{});
        case 4:
          return get(std::int32_t{});
        default:
          return get(std::int64_t{});
      }
    default:
      switch (field.size) {
        case 1:
          return get(std::uint8_t{});
        case 2:
          return get(std::uint16_t{});
        case 4:
          return get(std::uint32_t{});
        default:
          return get(std::uint64_t{});
      }
  }
}

/// Where each header field goes in the scan: the decoders hand every value to set(), which
/// keeps element 0 of the fields a scan uses (x, y, z, intensity, ring, time or t).
class ScanBuilder {
 public:
  ScanBuilder(const PcdHeader& header, const std::string& origin) : origin_(origin) {
    slots_.assign(header.fields.size(), Slot::kUnused);
    auto assign = [&](std::string_view name, Slot slot) {
      for (std::size_t f = 0; f < header.fields.size(); ++f) {
        if (header.fields[f].name == name) {
          slots_[f] = slot;
          return true;
        }
      }
      return false;
    };
    const bool xyz = assign("x", Slot::kX) && assign("y", Slot::kY) && assign("z", Slot::kZ);
    if (!xyz) {
      std::string names;
      for (const auto& field : header.fields) names += (names.empty() ? "" : " ") + field.name;
      fail("PCD file {} lacks field x, y or z (fields: {})", origin, names);
    }
    for (std::size_t f = 0; f < header.fields.size(); ++f) {
      const bool coordinate =
          slots_[f] == Slot::kX || slots_[f] == Slot::kY || slots_[f] == Slot::kZ;
      if (coordinate && header.fields[f].type != 'F') {
        fail("PCD file {}: field '{}' has TYPE {}, expected F (float32 or float64)", origin,
             header.fields[f].name, header.fields[f].type);
      }
    }
    assign("intensity", Slot::kIntensity);
    const bool ring = assign("ring", Slot::kRing);
    const bool time = assign("time", Slot::kTime) || assign("t", Slot::kTime);
    const auto count = static_cast<std::size_t>(header.points);
    scan_.points.resize(count);
    if (ring) scan_.ring.resize(count);
    if (time) scan_.time.resize(count);
  }

  void set(std::size_t point, std::size_t field, double value) {
    Point& p = scan_.points[point];
    switch (slots_[field]) {
      case Slot::kUnused:
        break;
      case Slot::kX:
        p.x = static_cast<float>(value);
        break;
      case Slot::kY:
        p.y = static_cast<float>(value);
        break;
      case Slot::kZ:
        p.z = static_cast<float>(value);
        break;
      case Slot::kIntensity:
        p.intensity = static_cast<float>(value);
        break;
      case Slot::kTime:
        scan_.time[point] = static_cast<float>(value);
        break;
      case Slot::kRing:
        if (!(value >= 0 && value <= 65535) || value != std::floor(value)) {
          fail("PCD file {}: point {} has ring {}, expected a whole number from 0 to 65535",
               origin_, point, value);
        }
        scan_.ring[point] = static_cast<std::uint16_t>(value);
        break;
    }
  }

  Scan take() { return std::move(scan_); }

 private:
  enum class Slot { kUnused, kX, kY, kZ, kIntensity, kRing, kTime };
  const std::string& origin_;
  std::vector<Slot> slots_;
  Scan scan_;
};

void decode_ascii(std::string_view body, const PcdHeader& header, const std::string& origin,
                  ScanBuilder& out) {
  std::size_t position = 0, line_number = 0;
  std::uint64_t point = 0;
  while (position < body.size()) {
    const std::size_t end = body.find('\n', position);
    std::string_view line = body.substr(
        position, end == std::string_view::npos ? body.size() - position : end - position);
    position = end == std::string_view::npos ? body.size() : end + 1;
    ++line_number;
    std::size_t i = 0, value = 0;
    std::size_t field = 0, element = 0;
    bool any = false;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i == line.size()) break;
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      const std::string_view word = line.substr(start, i - start);
      if (!any && point == header.points) {
        fail("PCD file {}: data line {} is a point beyond the {} the header announces", origin,
             line_number, header.points);
      }
      any = true;
      if (value == header.values_per_point) {
        fail("PCD file {}: data line {} has more than the {} numbers a point has", origin,
             line_number, header.values_per_point);
      }
      double number = 0;
      const auto [stop, error] = std::from_chars(word.data(), word.data() + word.size(), number);
      if (error == std::errc::result_out_of_range) {
        number = word[0] == '-' ? -INFINITY : INFINITY;  // dropped later as non-finite
      } else if (error != std::errc() || stop != word.data() + word.size()) {
        fail("PCD file {}: data line {}: '{}' is not a number (field '{}')", origin, line_number,
             word.substr(0, 40), header.fields[field].name);
      }
      if (element == 0) out.set(static_cast<std::size_t>(point), field, number);
      ++value;
      if (++element == header.fields[field].count) {
        element = 0;
        ++field;
      }
    }
    if (!any) continue;
    if (value != header.values_per_point) {
      fail("PCD file {}: data line {} has {} numbers, expected {} (one per FIELDS x COUNT)", origin,
           line_number, value, header.values_per_point);
    }
    ++point;
  }
  if (point != header.points) {
    fail("PCD file {} is truncated: {} points of ascii data, but its header announces {}", origin,
         point, header.points);
  }
}

void decode_binary(const std::uint8_t* body, const PcdHeader& header, ScanBuilder& out) {
  for (std::size_t i = 0; i < header.points; ++i) {
    const std::uint8_t* point = body + i * header.point_step;
    for (std::size_t f = 0; f < header.fields.size(); ++f) {
      out.set(i, f, decode_value(header.fields[f], point + header.fields[f].offset));
    }
  }
}

void decode_compressed(std::string_view body, const PcdHeader& header, const std::string& origin,
                       ScanBuilder& out) {
  if (body.size() < 8) {
    fail(
        "PCD file {} is truncated: the binary_compressed block needs 8 size bytes, {} follow "
        "the header",
        origin, body.size());
  }
  std::uint32_t compressed = 0, uncompressed = 0;
  std::memcpy(&compressed, body.data(), 4);
  std::memcpy(&uncompressed, body.data() + 4, 4);
  const std::uint64_t expected = header.points * header.point_step;  // checked by the header
  if (uncompressed != expected) {
    fail("PCD file {}: its compressed block expands to {} bytes, but {} points of {} bytes need {}",
         origin, uncompressed, header.points, header.point_step, expected);
  }
  if (compressed == 0 || compressed > body.size() - 8) {
    fail("PCD file {}: its compressed block announces {} bytes, {} follow its size fields", origin,
         compressed, body.size() - 8);
  }
  const std::vector<std::uint8_t> fields = with_context("PCD file " + origin, [&] {
    return lzf_decompress(reinterpret_cast<const std::uint8_t*>(body.data()) + 8, compressed,
                          uncompressed);
  });
  for (std::size_t f = 0; f < header.fields.size(); ++f) {
    const PcdField& field = header.fields[f];
    const std::uint8_t* block = fields.data() + header.points * field.offset;
    const std::size_t stride = static_cast<std::size_t>(field.size) * field.count;
    for (std::size_t i = 0; i < header.points; ++i)
      out.set(i, f, decode_value(field, block + i * stride));
  }
}

}  // namespace

Scan read_pcd_scan(const std::filesystem::path& path, ScanReadStats* stats) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    fail("PCD file {} does not exist or is not a regular file", path.string());
  }
  if (std::filesystem::file_size(path, error) == 0) {
    fail("PCD file {} is empty (0 bytes, no points)", path.string());
  }
  const std::string origin = path.string();
  const std::string file = read_file(path);
  const PcdHeader header = parse_pcd_header(file, origin);
  if (header.points == 0) fail("PCD file {} holds no points", origin);
  ScanBuilder builder(header, origin);
  const std::string_view body = std::string_view(file).substr(header.data_offset);
  switch (header.data) {
    case PcdData::kAscii:
      decode_ascii(body, header, origin, builder);
      break;
    case PcdData::kBinary:
      decode_binary(reinterpret_cast<const std::uint8_t*>(body.data()), header, builder);
      break;
    case PcdData::kBinaryCompressed:
      decode_compressed(body, header, origin, builder);
      break;
  }
  Scan scan = builder.take();
  const auto count = static_cast<std::size_t>(header.points);
  if (stats != nullptr) stats->records = count;
  drop_non_finite_points(scan, path, stats);
  return scan;
}

}  // namespace lidarpr::data
