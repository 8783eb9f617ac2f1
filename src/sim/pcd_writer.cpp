// PCL is confined to this file (its headers drag in Boost and heavy templates).
#include <fcntl.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include "core/error.h"
#include "sim/dataset_writer.h"

namespace lidarpr::sim {

void write_pcd_scan(const std::filesystem::path& path, const data::Scan& scan) {
  pcl::PointCloud<pcl::PointXYZI> cloud;
  cloud.resize(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const auto& p = scan.points[i];
    auto& q = cloud[i];
    q.x = p.x, q.y = p.y, q.z = p.z, q.intensity = p.intensity;
  }
  cloud.width = static_cast<std::uint32_t>(scan.size());
  cloud.height = 1;
  cloud.is_dense = true;
  // Same crash safety as atomic_write_file: temp file beside the target, fsync, rename.
  const std::filesystem::path temp = path.string() + ".tmp";
  pcl::PCDWriter writer;
  if (writer.writeBinary(temp.string(), cloud) != 0)
    fail("cannot write PCD file '{}'", temp.string());
  const int fd = ::open(temp.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    if (fd >= 0) ::close(fd);
    fail("cannot sync PCD file '{}'", temp.string());
  }
  ::close(fd);
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  if (error) fail("cannot rename '{}' to '{}': {}", temp.string(), path.string(), error.message());
}

}  // namespace lidarpr::sim
