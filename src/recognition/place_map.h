#pragma once
/// \file
/// The map of places seen so far: one entry per added scan (descriptor, pose estimate,
/// timestamp, frame id, distance travelled, and optionally a downsampled cloud for
/// geometric verification), searched through a FAISS index. Entry ids are the insertion
/// order, 0, 1, 2, ..., and stay the same across save() / load().
///
/// On disk a map is a descriptor bank (bank/bank.h: descriptors.npy, poses.npy,
/// timestamps.npy, frame_ids.npy, meta.json, index.faiss as an exact IndexFlatL2), so a
/// bank written by `lidarpr export` loads as a map and a saved map evaluates as a bank;
/// the files a bank does not have are added:
///   has_pose.npy   [N] uint8: 1 when the entry had a pose estimate (poses.npy holds the
///                  identity otherwise); absent = all 1
///   travelled.npy  [N] float64: distance travelled by the pose estimates up to the entry
///                  [m]; absent = accumulated from poses.npy
///   clouds.bin     the verification clouds, absent when none is kept
///                  (verification_cloud_file.h)
///   rerank.npy     a re-ranking describer's rows (Scan Context's full matrices), the bank's
///                  own re-ranking data (bank.h)
///   map_index.faiss the approximate index (faiss::write_index), absent for Flat: read back
///                  instead of rebuilt when it is of the kind asked for and holds exactly
///                  the map's descriptors (a million-entry HNSW takes minutes to build);
///                  rebuilt when it is of another kind; refused when damaged (map_index.h)
/// Beside it, a replay may keep its entries' ground truth (map_ground_truth.h).
///
/// Memory: the descriptors are kept once, by the index itself when it stores them as
/// floats (HNSW over a flat storage), otherwise by the map in chunks that never move
/// (row_store.h; Flat, whose exact scan is the map's own, and an IVF, whose lists hold a
/// second copy).

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "bank/bank.h"
#include "recognition/loop_config.h"
#include "recognition/map_ground_truth.h"
#include "recognition/scan_describer.h"
#include "recognition/verification_cloud_file.h"

namespace faiss {
struct Index;
struct IndexFlat;
struct IDSelector;
}  // namespace faiss

namespace lidarpr::recognition {

class BackgroundIvfTraining;
class RowStore;

struct MapEntry {
  std::int64_t frame_id = 0;
  double timestamp_s = 0;
  std::optional<Eigen::Isometry3d> T_world_sensor;  ///< The pose estimate, when there was one
  double travelled_m = 0;  ///< Distance travelled by the pose estimates up to this entry
};

/// The distance travelled at a pose estimate that follows `previous`: its travelled_m plus
/// the step between the two estimates (none when either is missing).
double travelled_after(const MapEntry& previous, const std::optional<Eigen::Isometry3d>& T_world);

/// One search result: entry id and squared L2 descriptor distance.
struct Neighbour {
  std::int64_t id = -1;
  float distance = 0;
};

/// The radius gate of a loop policy: entry i passes when it has a pose estimate p_i and
/// |centre_world - p_i| <= radius_m + drift_per_m * (travelled_m - travelled_i).
struct RadiusGate {
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();  ///< The query's position [m]
  double radius_m = 0;                                     ///< [m]
  double drift_per_m = 0;  ///< Radius growth per metre travelled since the entry
  double travelled_m = 0;  ///< Distance travelled up to the query [m]
};

/// Which entries a search may return. Entry i is eligible when i < end_id,
/// earliest_s <= timestamp_i <= latest_s and it passes the radius gate, when there is one:
/// the loop policy's gates (temporal exclusion, window, last N entries, uncertainty radius).
/// The map applies them without visiting every entry: the time limits are a range of ids
/// (timestamps never decrease with the id), the radius gate looks only at the entries of
/// the grid cells that the largest radius reaches.
struct MapGates {
  std::size_t end_id = std::numeric_limits<std::size_t>::max();
  double latest_s = std::numeric_limits<double>::infinity();     ///< [s]
  double earliest_s = -std::numeric_limits<double>::infinity();  ///< [s]
  std::optional<RadiusGate> radius;
};

/// Bytes a map holds, by part (capacity of its arrays, not the allocator's overhead).
struct MapMemory {
  std::size_t descriptors = 0;  ///< The float rows (in the index when it stores them)
  std::size_t index = 0;        ///< The index beyond those rows (HNSW: graph links, levels)
  std::size_t entries = 0;      ///< MapEntry, cloud slots (without the clouds' points)
  std::size_t grid = 0;         ///< The spatial grid of the radius gate
  std::size_t clouds = 0;       ///< Points of the verification clouds
  std::size_t total() const { return descriptors + index + entries + grid + clouds; }
};

class PlaceMap {
 public:
  /// Search depth of an HNSW index (faiss efSearch) unless set_ef_search() says otherwise.
  /// Measured on 128-D maps (docs/benchmarks.md, loop): recall@1 0.99 at 100k entries,
  /// 0.84 at 1M (efSearch 1024: 0.95, p95 3.2 ms); 1.00 at every size with the radius gate.
  static constexpr int kDefaultEfSearch = 64;
  /// Lists an IVF index searches per query unless set_nprobe() says otherwise. Measured on
  /// 128-D maps of 1M entries with IVF1024,Flat (docs/benchmarks.md, loop): recall@1 1.00
  /// without a radius gate at p95 ~1 ms.
  static constexpr int kDefaultNprobe = 16;

  /// An empty map for descriptors of `describer`; throws lidarpr::Error for an index
  /// factory string FAISS does not know or whose index would need training other than an
  /// IVF's. An IVF (e.g. "IVF1024,Flat") is trained by the map itself: searched exactly
  /// until it holds 40 entries per list, then trained (k-means on at most 64 entries per
  /// list, seeded) and trained again from every entry each time the map has grown 4 times.
  /// With index.background_training (the default) a training runs in a thread of its own
  /// on a snapshot of the map (ivf_training.h) while add() and search go on with the old
  /// index, which every entry still reaches; a later add() swaps the trained index in once
  /// it holds all but a few hundred entries (adding those). Without, the add() that reaches
  /// the training size trains (seconds: 1M entries at 1024 lists, ~6 s on 2 cores). Either
  /// way the trained index is the same (a save() meanwhile writes the old one, which holds
  /// every entry: a consistent map). load() trains a map that needs it before it returns.
  /// With `reranking` (a re-ranking describer's kind, parameters and width,
  /// ScanDescriber::reranking()), every entry keeps its row, saved as the bank's rerank.npy.
  PlaceMap(DescriberIdentity describer, MapIndexConfig index = {}, bank::RerankData reranking = {});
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
  /// The same, shared: it stays valid while the caller holds it, whatever the map does.
  std::shared_ptr<const VerificationCloud> shared_cloud(std::int64_t id) const;
  /// Replaces entry `id`'s cloud (e.g. by the same points with their normals).
  void replace_cloud(std::int64_t id, std::shared_ptr<const VerificationCloud> cloud);

  /// Replaces the pose estimates of entries first .. first + poses.size() - 1 (e.g. a
  /// session's, once it is known where they lie in the map's frame, or a trajectory
  /// corrected by a pose graph); the distances travelled from `first` on are accumulated
  /// again. The poses must be finite rigid transforms (a bug of the caller's otherwise).
  void set_poses(std::int64_t first, const std::vector<Eigen::Isometry3d>& poses);

  /// Entries without a verification cloud (added without their scan, or saved so).
  std::size_t entries_without_cloud() const;

  /// Appends an entry (its descriptor: dimension() floats); returns its id. Its timestamp
  /// must be finite and not before the last entry's (a bug of the caller's otherwise).
  /// A re-ranking map needs the entry's row (reranking().width floats).
  std::int64_t add(const float* descriptor, const MapEntry& entry,
                   std::optional<VerificationCloud> cloud = std::nullopt,
                   const float* rerank_row = nullptr);

  /// The kind and width of the rows entries keep (no kind: none).
  const std::optional<bank::RerankKind>& rerank_kind() const { return reranking_.kind; }
  std::size_t rerank_width() const { return reranking_.width; }
  /// Entry `id`'s re-ranking row; nullptr for a map without.
  const float* rerank_row(std::int64_t id) const;

  /// The `k` nearest entries among those with eligible[id] != 0 (every entry when
  /// `eligible` is empty), nearest first; ties by id. Exact for the Flat index and for
  /// small eligible sets; otherwise as exact as the approximate index.
  std::vector<Neighbour> search(const float* query, std::size_t k,
                                const std::vector<std::uint8_t>& eligible = {}) const;

  /// The `k` nearest entries that pass `gates`, nearest first; ties by id. Exact for the
  /// Flat index (the map's own scan of the eligible ids: the same ids and distances as
  /// search() with the gates' mask) and for eligible sets of up to 4096 entries or a small
  /// share of the map (searched exhaustively); otherwise the gates reach FAISS as an ID
  /// selector (no over-fetching), as exact as the approximate index, which never returns an
  /// entry the gates exclude.
  std::vector<Neighbour> search_gated(const float* query, std::size_t k,
                                      const MapGates& gates) const;

  /// The eligible ids of `gates`, ascending (what search_gated() searches among).
  std::vector<std::int64_t> eligible_ids(const MapGates& gates) const;

  /// HNSW search depth (faiss efSearch, >= 1); ignored by other indexes. Not saved.
  void set_ef_search(int ef_search);
  int ef_search() const { return ef_search_; }
  /// IVF lists searched per query (faiss nprobe, >= 1); ignored by other indexes. Not saved.
  void set_nprobe(int nprobe);
  int nprobe() const { return nprobe_; }
  /// The map size at which an IVF index is trained next (0 for other indexes): 40 entries
  /// per list first, then every time the map has grown 4 times since the last training
  /// (the one swapped in: a training still under way has passed it).
  std::size_t train_size() const;
  /// Whether a background training is under way (its index not swapped in yet).
  bool training() const { return training_ != nullptr; }
  /// Waits for a background training under way and swaps its index in (nothing without
  /// one): before a measurement, or a save that should hold the trained index.
  void finish_training();

  MapMemory memory() const;

  /// Writes the map to folder `dir` atomically (replacing what is there); `extra(folder)`
  /// may add files of the caller's to it first (e.g. a replay's ground-truth poses).
  void save(const std::filesystem::path& dir,
            const std::function<void(const std::filesystem::path&)>& extra = {}) const;
  /// Reads a map (or a bank of `lidarpr export`) from `dir`, validated as a whole. Throws
  /// lidarpr::Error naming the file when it is not one: arrays whose lengths disagree,
  /// poses that are not finite rigid transforms, timestamps that decrease, travelled
  /// distances that are not finite, non-negative and non-decreasing, a damaged cloud file,
  /// a ground truth beside it that read_map_ground_truth refuses;
  /// or when its describer identity differs from `expected` (bank/describer_identity.h: a
  /// map of another model, backbone, checkpoint or projection), naming the differences.
  /// With `reranking`, the map must hold rows of that kind and width (a map or bank of the
  /// same re-ranking describer); without, rows a bank holds are not kept.
  static PlaceMap load(const std::filesystem::path& dir, const DescriberIdentity& expected,
                       MapIndexConfig index = {}, bank::RerankData reranking = {});

 private:
  /// Eligible ids as a range [begin, end) of ids, narrowed to `ids` (ascending) when
  /// `use_ids`; `count` of them.
  struct Selection {
    std::size_t begin = 0, end = 0;
    bool use_ids = false;
    std::vector<std::int64_t> ids;
    std::size_t count() const { return use_ids ? ids.size() : end - begin; }
  };
  Selection select(const MapGates& gates) const;
  std::vector<Neighbour> search_selection(const float* query, std::size_t k,
                                          const Selection& selection) const;
  /// The exact k nearest of `ids` (ascending) / of the ids [begin, end), over the rows.
  std::vector<Neighbour> search_exhaustive(const float* query, std::size_t k,
                                           const std::vector<std::int64_t>& ids) const;
  std::vector<Neighbour> search_range(const float* query, std::size_t k, std::size_t begin,
                                      std::size_t end) const;
  std::vector<Neighbour> search_index(const float* query, std::size_t k, std::size_t count,
                                      const faiss::IDSelector* selector,
                                      const std::function<bool(std::int64_t)>& eligible) const;
  /// Entry `id`'s descriptor, dimension() floats: the index's own row when it keeps them.
  const float* row(std::size_t id) const;
  void add_to_grid(std::int64_t id);
  /// Trains an IVF on entries [0, snapshot) and fills it with every entry: in the
  /// background (carrying over those added meanwhile) or here (snapshot == size()).
  void start_training(std::size_t snapshot, bool background);
  /// Swaps a background training's index in when it is ready (`wait`: waits for it).
  void swap_in_trained(bool wait);

  DescriberIdentity describer_;
  MapIndexConfig index_config_;
  std::unique_ptr<faiss::Index> index_;        ///< Null for Flat: the map scans its rows
  const faiss::IndexFlat* storage_ = nullptr;  ///< The index's float rows, when it has them
  /// The descriptors when storage_ is null; shared with a background training.
  std::shared_ptr<RowStore> descriptors_;
  bank::RerankData reranking_;  ///< The kind, parameters and width (values empty)
  /// The re-ranking rows (Scan Context's 1,200 floats a place): chunks that never move, as
  /// the descriptors' (a vector of 100k such rows copies 480 MB when it grows).
  std::unique_ptr<RowStore> rerank_rows_;
  // Deques: a million entries grow without the copy a vector makes when it grows (tens of
  // ms inside one add()).
  std::deque<MapEntry> entries_;
  std::deque<std::shared_ptr<const VerificationCloud>> clouds_;  ///< nullptr: none kept
  /// Ids of the entries with a pose estimate, by grid cell of their x, y (ascending).
  std::unordered_map<std::uint64_t, std::vector<std::int64_t>> grid_;
  int ef_search_ = kDefaultEfSearch;
  int nprobe_ = kDefaultNprobe;
  std::size_t trained_size_ = 0;  ///< Entries at the IVF's last training; 0: not trained
  std::unique_ptr<BackgroundIvfTraining> training_;  ///< Under way; null: none
  /// The last one, done: its worker frees the replaced index (joined at the next start).
  std::unique_ptr<BackgroundIvfTraining> finished_training_;
};

}  // namespace lidarpr::recognition
