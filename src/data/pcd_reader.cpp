// The only translation unit of the data module that includes PCL (its headers are heavy).
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "data/scan_readers.h"

namespace lidarpr::data {
namespace {

struct FieldReader {
  std::size_t offset = 0;
  std::uint8_t type = 0;

  double read(const std::uint8_t* point) const {
    const std::uint8_t* p = point + offset;
    auto get = [p](auto value) {
      std::memcpy(&value, p, sizeof(value));
      return static_cast<double>(value);
    };
    switch (type) {
      case pcl::PCLPointField::INT8:
        return get(std::int8_t{});
      case pcl::PCLPointField::UINT8:
        return get(std::uint8_t{});
      case pcl::PCLPointField::INT16:
        return get(std::int16_t{});
      case pcl::PCLPointField::UINT16:
        return get(std::uint16_t{});
      case pcl::PCLPointField::INT32:
        return get(std::int32_t{});
      case pcl::PCLPointField::UINT32:
        return get(std::uint32_t{});
      case pcl::PCLPointField::FLOAT32:
        return get(float{});
      case pcl::PCLPointField::FLOAT64:
        return get(double{});
      default:
        return 0.0;
    }
  }
};

std::optional<FieldReader> find_field(const pcl::PCLPointCloud2& cloud, const std::string& name,
                                      const std::filesystem::path& path, bool floating_only) {
  for (const auto& field : cloud.fields) {
    if (field.name != name) continue;
    const bool floating = field.datatype == pcl::PCLPointField::FLOAT32 ||
                          field.datatype == pcl::PCLPointField::FLOAT64;
    if ((floating_only && !floating) || field.datatype < pcl::PCLPointField::INT8 ||
        field.datatype > pcl::PCLPointField::FLOAT64) {
      fail("PCD file {}: field '{}' has type code {}, expected {}", path.string(), name,
           static_cast<int>(field.datatype), floating_only ? "float32 or float64" : "a number");
    }
    return FieldReader{field.offset, field.datatype};
  }
  return std::nullopt;
}

/// PCL 1.13 crashes on some malformed headers (e.g. a text file without PCD keys), so the
/// header is checked here first: the keys PCL needs, consistent field counts, a known DATA
/// kind, and for binary data a file long enough for the points the header announces.
void validate_pcd_header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open PCD file {}", path.string());
  std::map<std::string, std::vector<std::string>> keys;
  std::string line;
  std::size_t header_bytes = 0;
  while (std::getline(in, line)) {
    header_bytes += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key, word;
    words >> key;
    std::vector<std::string> values;
    while (words >> word) values.push_back(word);
    if (key != "VERSION" && key != "FIELDS" && key != "SIZE" && key != "TYPE" && key != "COUNT" &&
        key != "WIDTH" && key != "HEIGHT" && key != "VIEWPOINT" && key != "POINTS" &&
        key != "DATA") {
      fail(
          "PCD file {}: header line '{}' is not a PCD header key (expected FIELDS, SIZE, TYPE, "
          "COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)",
          path.string(), line.substr(0, 40));
    }
    keys[key] = values;
    if (key == "DATA") break;
    if (header_bytes > (1u << 16)) break;
  }
  for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"}) {
    if (keys.count(key) == 0 || keys[key].empty()) {
      fail("PCD file {}: header lacks {}", path.string(), key);
    }
  }
  const std::size_t fields = keys["FIELDS"].size();
  for (const char* key : {"SIZE", "TYPE", "COUNT"}) {
    if (keys.count(key) != 0 && keys[key].size() != fields) {
      fail("PCD file {}: header has {} FIELDS but {} {} entries", path.string(), fields,
           keys[key].size(), key);
    }
  }
  const std::string& data = keys["DATA"][0];
  if (data != "ascii" && data != "binary" && data != "binary_compressed") {
    fail("PCD file {}: DATA '{}' is not ascii, binary or binary_compressed", path.string(), data);
  }
  if (data == "binary") {
    std::size_t step = 0;
    for (std::size_t i = 0; i < fields; ++i) {
      const std::size_t count = keys.count("COUNT") != 0 ? std::stoul(keys["COUNT"][i]) : 1;
      step += std::stoul(keys["SIZE"][i]) * count;
    }
    const std::size_t points = std::stoul(keys["POINTS"][0]);
    const std::size_t size = std::filesystem::file_size(path);
    if (size < header_bytes + points * step) {
      fail(
          "PCD file {} is truncated: {} bytes, but its header announces {} points of {} bytes "
          "after a {}-byte header",
          path.string(), size, points, step, header_bytes);
    }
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
  try {
    validate_pcd_header(path);
  } catch (const std::invalid_argument&) {
    fail("PCD file {}: a SIZE, COUNT or POINTS value in the header is not a number", path.string());
  } catch (const std::out_of_range&) {
    fail("PCD file {}: a SIZE, COUNT or POINTS value in the header is out of range", path.string());
  }
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  if (reader.read(path.string(), cloud) != 0) {
    fail(
        "cannot read PCD file {}: PCL rejected it (bad header, or data shorter than the header "
        "says)",
        path.string());
  }
  const std::size_t count = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (count == 0) fail("PCD file {} holds no points", path.string());
  if (cloud.data.size() < count * cloud.point_step) {
    fail("PCD file {} is truncated: {} bytes of point data for {} points of {} bytes",
         path.string(), cloud.data.size(), count, cloud.point_step);
  }
  const auto x = find_field(cloud, "x", path, true);
  const auto y = find_field(cloud, "y", path, true);
  const auto z = find_field(cloud, "z", path, true);
  if (!x || !y || !z) {
    std::string names;
    for (const auto& field : cloud.fields) names += (names.empty() ? "" : " ") + field.name;
    fail("PCD file {} lacks field x, y or z (fields: {})", path.string(), names);
  }
  const auto intensity = find_field(cloud, "intensity", path, false);
  const auto ring = find_field(cloud, "ring", path, false);
  auto time = find_field(cloud, "time", path, false);
  if (!time) time = find_field(cloud, "t", path, false);

  Scan scan;
  scan.points.resize(count);
  if (ring) scan.ring.resize(count);
  if (time) scan.time.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* point = cloud.data.data() + i * cloud.point_step;
    Point& p = scan.points[i];
    p.x = static_cast<float>(x->read(point));
    p.y = static_cast<float>(y->read(point));
    p.z = static_cast<float>(z->read(point));
    p.intensity = intensity ? static_cast<float>(intensity->read(point)) : 0.0f;
    if (ring) scan.ring[i] = static_cast<std::uint16_t>(ring->read(point));
    if (time) scan.time[i] = static_cast<float>(time->read(point));
  }
  if (stats != nullptr) stats->records = count;
  drop_non_finite_points(scan, path, stats);
  return scan;
}

}  // namespace lidarpr::data
