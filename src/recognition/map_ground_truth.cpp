#include "recognition/map_ground_truth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/npy.h"
#include "data/poses.h"

namespace lidarpr::recognition {
namespace fs = std::filesystem;

std::optional<EntryTruth> read_map_ground_truth(const fs::path& dir, std::size_t entries) {
  const fs::path file = dir / kMapGroundTruthFile;
  std::error_code error;
  if (!fs::exists(file, error)) return std::nullopt;
  const NpyArray poses = read_npy(file);
  const auto rows = static_cast<std::int64_t>(entries);
  const bool full = poses.shape == std::vector<std::int64_t>{rows, 12};
  if (!full && poses.shape != std::vector<std::int64_t>{rows, 3}) {
    fail("{}: expected [{}, 12] poses (3x4 row-major) or [{}, 3] positions, one per map entry",
         file.string(), entries, entries);
  }
  if (poses.dtype != DType::kFloat64) fail("{}: expected float64 values", file.string());
  const std::size_t width = full ? 12 : 3;
  const double* p = poses.data<double>();
  EntryTruth truth;
  for (std::size_t i = 0; i < entries; ++i) {
    const double* row = p + width * i;
    if (!std::all_of(row, row + width, [](double v) { return std::isfinite(v); })) {
      fail(
          "{}: entry {} holds a value that is not finite: the ground truth that scores a "
          "replay's closures must be finite",
          file.string(), i);
    }
    if (!full) {
      truth.positions.emplace_back(row[0], row[1], row[2]);
      truth.poses.emplace_back();
      continue;
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.matrix().topRows<3>() = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(row);
    const std::string defect = data::rigid_defect(T.matrix());
    if (!defect.empty()) {
      fail("{}: entry {}: the pose is not a rigid transform: {}", file.string(), i, defect);
    }
    truth.push_back(T);
  }
  return truth;
}

void write_map_ground_truth(const fs::path& dir, const EntryTruth& truth) {
  const bool full = std::all_of(truth.poses.begin(), truth.poses.end(),
                                [](const auto& T) { return T.has_value(); });
  std::vector<double> values;
  for (std::size_t i = 0; i < truth.positions.size(); ++i) {
    if (full) {
      const Eigen::Matrix4d& m = truth.poses[i]->matrix();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) values.push_back(m(r, c));
      }
    } else {
      const auto& position = truth.positions[i];
      values.insert(values.end(), {position.x(), position.y(), position.z()});
    }
  }
  write_npy(dir / kMapGroundTruthFile, values,
            {static_cast<std::int64_t>(truth.positions.size()), full ? 12 : 3});
}
}  // namespace lidarpr::recognition
