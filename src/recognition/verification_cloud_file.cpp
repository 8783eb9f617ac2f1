#include "recognition/verification_cloud_file.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/atomic_file.h"
#include "core/checked_size.h"
#include "core/checksum.h"
#include "core/error.h"

namespace lidarpr::recognition {
namespace fs = std::filesystem;

namespace {
constexpr char kCloudMagic[8] = {'L', 'P', 'R', 'C', 'L', 'D', '0', '1'};
}  // namespace

void write_clouds(const fs::path& path,
                  const std::deque<std::shared_ptr<const VerificationCloud>>& clouds) {
  std::string bytes(kCloudMagic, sizeof(kCloudMagic));
  const auto append = [&](const void* data, std::size_t size) {
    bytes.append(static_cast<const char*>(data), size);
  };
  const std::uint64_t entries = clouds.size();
  append(&entries, sizeof(entries));
  for (const auto& cloud : clouds) {
    const std::uint64_t points = cloud ? cloud->size() : 0;
    append(&points, sizeof(points));
    if (cloud) append(cloud->xyz.data(), cloud->xyz.size() * sizeof(float));
  }
  const std::uint64_t checksum = checksum64(bytes.data(), bytes.size());
  append(&checksum, sizeof(checksum));
  atomic_write_file(path, bytes);
}

std::vector<std::optional<VerificationCloud>> read_clouds(const fs::path& path,
                                                          std::size_t expected_entries) {
  const std::string bytes = read_file(path);
  const auto bad = [&](const std::string& what) {
    fail("{}: {} (expected a lidarpr cloud file: see recognition/verification_cloud_file.h)",
         path.string(), what);
  };
  if (bytes.size() < sizeof(kCloudMagic) + 16 ||
      std::memcmp(bytes.data(), kCloudMagic, sizeof(kCloudMagic)) != 0) {
    bad("no LPRCLD01 header");
  }
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, bytes.data() + bytes.size() - 8, 8);
  if (checksum64(bytes.data(), bytes.size() - 8) != checksum) bad("checksum mismatch");
  std::size_t at = sizeof(kCloudMagic);
  const std::size_t end = bytes.size() - 8;
  const auto read_u64 = [&]() {
    if (at + 8 > end) bad("truncated");
    std::uint64_t value = 0;
    std::memcpy(&value, bytes.data() + at, 8);
    at += 8;
    return value;
  };
  const std::uint64_t entries = read_u64();
  if (entries != expected_entries) {
    bad(fmt::format("{} clouds for {} entries", entries, expected_entries));
  }
  std::vector<std::optional<VerificationCloud>> clouds(expected_entries);
  for (auto& cloud : clouds) {
    const std::uint64_t points = read_u64();
    const auto bytes_needed = checked_multiply(points, 3 * sizeof(float));
    if (!bytes_needed || *bytes_needed > end - at) bad("a cloud runs past the end of the file");
    if (points == 0) continue;
    cloud.emplace();
    cloud->xyz.resize(static_cast<std::size_t>(points) * 3);
    std::memcpy(cloud->xyz.data(), bytes.data() + at, static_cast<std::size_t>(*bytes_needed));
    at += static_cast<std::size_t>(*bytes_needed);
    for (const float value : cloud->xyz) {
      if (!std::isfinite(value))
        bad(fmt::format("cloud {} holds {}", &cloud - clouds.data(), value));
    }
  }
  if (at != end) bad("bytes after the last cloud");
  return clouds;
}

}  // namespace lidarpr::recognition
