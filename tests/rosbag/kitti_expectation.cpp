#include "rosbag/kitti_expectation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lidarpr::testing {
namespace {

std::vector<std::string> lines_of(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

Eigen::Matrix4d matrix_of(std::istringstream& values) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) values >> m(r, c);
  }
  return m;
}

}  // namespace

std::vector<KittiFrame> kitti_frames(const std::filesystem::path& shared, std::size_t limit) {
  const auto root = shared / "data" / "kitti";
  const auto sequence = root / "sequences" / "00";
  const auto times = lines_of(sequence / "times.txt");
  const auto poses = lines_of(root / "poses" / "00.txt");
  Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
  for (const auto& line : lines_of(sequence / "calib.txt")) {
    if (line.rfind("Tr:", 0) == 0) {
      std::istringstream values(line.substr(3));
      tr = matrix_of(values);
    }
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(sequence / "velodyne")) {
    if (entry.path().extension() == ".bin") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.size() > limit) files.resize(limit);
  std::vector<KittiFrame> frames;
  for (const auto& file : files) {
    KittiFrame frame;
    frame.frame_id = std::stoi(file.stem().string());
    const double time_s = std::stod(times.at(static_cast<std::size_t>(frame.frame_id)));
    frame.bin = file;
    frame.stamp_ns = kKittiBaseEpochSeconds * 1'000'000'000 +
                     static_cast<std::int64_t>(std::nearbyint(time_s * 1e9));
    std::ifstream in(file, std::ios::binary);
    in.seekg(0, std::ios::end);
    const auto bytes = static_cast<std::size_t>(in.tellg());
    in.seekg(0);
    frame.records.resize(bytes / sizeof(float));
    in.read(reinterpret_cast<char*>(frame.records.data()), static_cast<std::streamsize>(bytes));
    std::istringstream values(poses.at(static_cast<std::size_t>(frame.frame_id)));
    // The general inverse, as the devkit's: Tr's rotation is orthonormal to ~1e-9 only.
    frame.T_world_velo = Eigen::Isometry3d(Eigen::Matrix4d(tr.inverse() * matrix_of(values) * tr));
    frames.push_back(std::move(frame));
  }
  return frames;
}

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace lidarpr::testing
