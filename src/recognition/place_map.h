#pragma once
/// \file
/// The map of places seen so far: one entry per added scan (descriptor, pose estimate,
/// timestamp, frame id, distance travelled, and optionally a downsampled cloud for
/// geometric verification), searched through a FAISS index. Entry ids are the insertion
/// order, 0, 1, 2, ..., and stay the same across save() / load().
///
/// On disk a map is a descriptor bank (eval/bank.h: descriptors.npy, poses.npy,
/// timestamps.npy, frame_ids.npy, meta.json, index.faiss as an exact IndexFlatL2), so a
/// bank written by `lidarpr export` loads as a map and a saved map evaluates as a bank;
/// three files a bank does not have are added:
///   has_pose.npy   [N] uint8: 1 when the entry had a pose estimate (poses.npy holds the
///                  identity otherwise); absent = all 1
///   travelled.npy  [N] float64: distance travelled by the pose estimates up to the entry
///                  [m]; absent = accumulated from poses.npy
///   clouds.bin     the verification clouds, absent when none is kept:
///                  "LPRCLD01" | u64 entries | per entry: u64 points, points x float32[3]
///                  | u64 XXH3-64 of every byte before it

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bank/bank.h"
#include "recognition/loop_config.h"
#include "recognition/scan_describer.h"

namespace faiss {
struct Index;
}

namespace lidarpr::recognition {

/// A cloud kept for verification: x, y, z of point i at xyz[3 * i .. 3 * i + 2] [m],
/// in the sensor frame of its scan.
struct VerificationCloud {
  std::vector<float> xyz;
  std::size_t size() const { return xyz.size() / 3; }
};

struct MapEntry {
  std::int64_t frame_id = 0;
  double timestamp_s = 0;
  std::optional<Eigen::Isometry3d> T_world_sensor;  ///< The pose estimate, when there was one
  double travelled_m = 0;  ///< Distance travelled by the pose estimates up to this entry
};

/// One search result: entry id and squared L2 descriptor distance.
struct Neighbour {
  std::int64_t id = -1;
  float distance = 0;
};

class PlaceMap {
 public:
  /// An empty map for descriptors of `describer`; throws lidarpr::Error for an index
  /// factory string FAISS does not know or whose index would need training.
  PlaceMap(DescriberIdentity describer, MapIndexConfig index = {});
  ~PlaceMap();
  PlaceMap(PlaceMap&&) noexcept;
  PlaceMap& operator=(PlaceMap&&) noexcept;

  const DescriberIdentity& describer() const { return describer_; }
  std::size_t size() const { return entries_.size(); }
  std::size_t dimension() const { return describer_.dimension; }
  const MapEntry& entry(std::int64_t id) const;
  const float* descriptor(std::int64_t id) const;
  /// The entry's verification cloud, nullptr when none was kept.
  const VerificationCloud* cloud(std::int64_t id) const;

  /// Entries without a verification cloud (added without their scan, or saved so).
  std::size_t entries_without_cloud() const;

  /// Appends an entry (its descriptor: dimension() floats); returns its id.
  std::int64_t add(const float* descriptor, const MapEntry& entry,
                   std::optional<VerificationCloud> cloud = std::nullopt);

  /// The `k` nearest entries among those with eligible[id] != 0 (every entry when
  /// `eligible` is empty), nearest first; ties by id. Exact for the Flat index and for
  /// small eligible sets; otherwise as exact as the approximate index.
  std::vector<Neighbour> search(const float* query, std::size_t k,
                                const std::vector<std::uint8_t>& eligible = {}) const;

  /// Writes the map to folder `dir` atomically (replacing what is there); `extra(folder)`
  /// may add files of the caller's to it first (e.g. a replay's ground-truth poses).
  void save(const std::filesystem::path& dir,
            const std::function<void(const std::filesystem::path&)>& extra = {}) const;
  /// Reads a map (or a bank of `lidarpr export`) from `dir`, validated as a whole. Throws
  /// lidarpr::Error naming the file when it is not one: arrays whose lengths disagree,
  /// poses that are not finite rigid transforms, timestamps that decrease, travelled
  /// distances that are not finite, non-negative and non-decreasing, a damaged cloud file;
  /// or when its describer identity differs from `expected` (eval/describer_identity.h: a
  /// map of another model, backbone, checkpoint or projection), naming the differences.
  static PlaceMap load(const std::filesystem::path& dir, const DescriberIdentity& expected,
                       MapIndexConfig index = {});

 private:
  DescriberIdentity describer_;
  MapIndexConfig index_config_;
  std::unique_ptr<faiss::Index> index_;
  std::vector<float> descriptors_;  ///< row-major [size, dimension]
  std::vector<MapEntry> entries_;
  std::vector<std::optional<VerificationCloud>> clouds_;
};

}  // namespace lidarpr::recognition
