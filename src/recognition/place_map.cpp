#include "recognition/place_map.h"

#include <faiss/Index.h>
#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVF.h>
#include <faiss/impl/IDSelector.h>
#include <faiss/utils/distances.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npy.h"
#include "recognition/ivf_training.h"
#include "recognition/map_index.h"
#include "recognition/row_store.h"
#include "recognition/single_threaded.h"

namespace lidarpr::recognition {
namespace fs = std::filesystem;

namespace {

/// Eligible sets up to this size are searched exhaustively over the stored descriptors
/// (exact, and cheaper than filtering a whole-index search); larger ones through FAISS.
constexpr std::size_t kExhaustiveLimit = 4096;
/// An HNSW search with a selector keeping a share f of the entries looks at efSearch / f
/// nodes to find as many eligible ones as without; when that is at least a quarter of the
/// eligible set, scanning the set is about as cheap and exact.
constexpr std::size_t kExhaustiveShare = 4;
/// Side of a cell of the radius gate's grid [m]: about the policy's radius (10 m default).
constexpr double kGridCell_m = 16.0;
constexpr char kIndexFile[] = "map_index.faiss";

/// The grid cell of a coordinate [m], clamped so that any finite value has one.
std::int32_t cell_of(double x) {
  const double cell = std::floor(x / kGridCell_m);
  return static_cast<std::int32_t>(std::clamp(cell, -2147483648.0, 2147483647.0));
}

std::uint64_t cell_key(std::int32_t ix, std::int32_t iy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) |
         static_cast<std::uint32_t>(iy);
}

bool nearer(const Neighbour& a, const Neighbour& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.id < b.id);
}

/// The k nearest of the rows offered in ascending id order, nearest first: a max-heap
/// replaced only by a strictly nearer row, so that of equal distances the smaller id is
/// kept, as FAISS's scan of IndexFlatL2 keeps it (with fvec_L2sqr, its kernel, the same
/// distances too).
class NearestK {
 public:
  explicit NearestK(std::size_t k) : k_(k) { heap_.reserve(k + 1); }
  void offer(std::int64_t id, float distance) {
    if (heap_.size() == k_ && !nearer({id, distance}, heap_.front())) return;
    heap_.push_back({id, distance});
    std::push_heap(heap_.begin(), heap_.end(), nearer);
    if (heap_.size() > k_) {
      std::pop_heap(heap_.begin(), heap_.end(), nearer);
      heap_.pop_back();
    }
  }
  std::vector<Neighbour> take() {
    std::sort_heap(heap_.begin(), heap_.end(), nearer);
    return std::move(heap_);
  }

 private:
  std::size_t k_;
  std::vector<Neighbour> heap_;
};

}  // namespace

PlaceMap::PlaceMap(DescriberIdentity describer, MapIndexConfig index, bank::RerankData reranking)
    : describer_(std::move(describer)),
      index_config_(std::move(index)),
      reranking_(std::move(reranking)) {
  if (describer_.dimension == 0) fail("a place map needs descriptors of dimension >= 1");
  if (!reranking_.empty() && reranking_.width == 0) {
    fail("a place map re-ranked by {} needs rows of width >= 1", reranking_.kind_name());
  }
  reranking_.values.clear();  // the rows live in rerank_rows_
  if (!reranking_.empty()) rerank_rows_ = std::make_unique<RowStore>(reranking_.width);
  // Flat: the map scans its own rows (FAISS's IndexFlatL2 would keep them in one vector,
  // copied whole when it grows: 594 ms inside one add() at 1M entries).
  if (index_config_.factory != "Flat") index_ = make_index(index_config_, describer_.dimension);
  storage_ = flat_storage(index_.get());
  if (storage_ == nullptr) descriptors_ = std::make_shared<RowStore>(describer_.dimension);
  set_hnsw_depth(index_.get(), ef_search_);
}

PlaceMap::~PlaceMap() = default;
PlaceMap::PlaceMap(PlaceMap&&) noexcept = default;
PlaceMap& PlaceMap::operator=(PlaceMap&&) noexcept = default;

const MapEntry& PlaceMap::entry(std::int64_t id) const {
  if (id < 0 || static_cast<std::size_t>(id) >= entries_.size()) {
    fail("map entry {} does not exist (the map holds ids 0 to {})", id,
         static_cast<std::int64_t>(entries_.size()) - 1);
  }
  return entries_[static_cast<std::size_t>(id)];
}

const float* PlaceMap::row(std::size_t id) const {
  return storage_ != nullptr ? storage_->get_xb() + id * dimension() : descriptors_->row(id);
}

const float* PlaceMap::rerank_row(std::int64_t id) const {
  entry(id);  // checks the id
  if (!rerank_rows_) return nullptr;
  return rerank_rows_->row(static_cast<std::size_t>(id));
}

const float* PlaceMap::descriptor(std::int64_t id) const {
  entry(id);  // checks the id
  return row(static_cast<std::size_t>(id));
}

const VerificationCloud* PlaceMap::cloud(std::int64_t id) const {
  entry(id);
  const auto& cloud = clouds_[static_cast<std::size_t>(id)];
  return cloud ? &*cloud : nullptr;
}

std::shared_ptr<const VerificationCloud> PlaceMap::shared_cloud(std::int64_t id) const {
  entry(id);
  return clouds_[static_cast<std::size_t>(id)];
}

void PlaceMap::replace_cloud(std::int64_t id, std::shared_ptr<const VerificationCloud> cloud) {
  entry(id);
  clouds_[static_cast<std::size_t>(id)] = std::move(cloud);
}

void PlaceMap::set_nprobe(int nprobe) {
  if (nprobe < 1) fail("IVF nprobe {}: expected >= 1", nprobe);
  nprobe_ = nprobe;
}

std::size_t PlaceMap::train_size() const {
  return ivf_train_size(index_.get(), trained_size_);
}

void PlaceMap::start_training(std::size_t snapshot, bool background) {
  if (background) {
    finished_training_.reset();  // long done: its worker has freed the index it replaced
    training_ = std::make_unique<BackgroundIvfTraining>(index_config_, descriptors_, snapshot);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  LIDARPR_CHECK(snapshot == size(), "a training inside add() of {} of {} entries", snapshot,
                size());
  index_ = train_ivf(index_config_, *descriptors_, snapshot);  // on every core
  trained_size_ = snapshot;
  spdlog::info("map index {}: trained on {} entries in {:.1f} s", index_config_.factory, size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

void PlaceMap::swap_in_trained(bool wait) {
  if (!training_) return;
  std::unique_ptr<faiss::Index> fresh;
  try {
    fresh = wait ? training_->wait() : training_->take_if_ready();
  } catch (...) {
    training_.reset();  // the old index, which holds every entry, stays
    throw;
  }
  if (!fresh) return;
  std::swap(index_, fresh);
  trained_size_ = training_->snapshot();
  training_->retire(std::move(fresh));
  finished_training_ = std::move(training_);
  spdlog::info("map index {}: trained on {} entries in the background, swapped in at {}",
               index_config_.factory, trained_size_, size());
}

void PlaceMap::finish_training() {
  // A swap that came late (after the next training size) starts the next training here.
  for (;;) {
    swap_in_trained(true);
    const std::size_t train_at = train_size();
    if (train_at == 0 || size() < train_at) return;
    start_training(train_at, true);
  }
}

void PlaceMap::set_ef_search(int ef_search) {
  if (ef_search < 1) fail("HNSW efSearch {}: expected >= 1", ef_search);
  ef_search_ = ef_search;
  set_hnsw_depth(index_.get(), ef_search_);
}

std::int64_t PlaceMap::add(const float* descriptor, const MapEntry& entry,
                           std::optional<VerificationCloud> cloud, const float* rerank_row) {
  LIDARPR_CHECK(std::isfinite(entry.timestamp_s) &&
                    (entries_.empty() || entry.timestamp_s >= entries_.back().timestamp_s),
                "entry stamped {} after one stamped {}", entry.timestamp_s,
                entries_.empty() ? 0.0 : entries_.back().timestamp_s);
  LIDARPR_CHECK(reranking_.empty() || rerank_row != nullptr,
                "an entry of a map re-ranked by {} without its row", reranking_.kind_name());
  if (rerank_rows_) rerank_rows_->append(rerank_row);
  if (index_ && index_->is_trained) {  // an IVF not yet trained holds nothing: searched exactly
    SingleThreaded one;
    index_->add(1, descriptor);
  }
  if (storage_ == nullptr) descriptors_->append(descriptor);

  entries_.push_back(entry);
  clouds_.push_back(cloud ? std::make_shared<const VerificationCloud>(std::move(*cloud)) : nullptr);
  const auto id = static_cast<std::int64_t>(entries_.size()) - 1;
  add_to_grid(id);
  // An IVF is (re)trained from every entry when enough have come (the old index, which
  // holds every entry, stays if that fails).
  swap_in_trained(false);
  const std::size_t train_at = train_size();
  // On the snapshot of the training size, whenever the training starts (a swap that came
  // late): the index is the one a training inside add() makes, however the threads ran.
  if (!training_ && train_at > 0 && size() >= train_at) {
    start_training(train_at, index_config_.background_training);
  }
  return id;
}

double travelled_after(const MapEntry& previous, const std::optional<Eigen::Isometry3d>& T_world) {
  if (!T_world || !previous.T_world_sensor) return previous.travelled_m;
  return previous.travelled_m +
         (T_world->translation() - previous.T_world_sensor->translation()).norm();
}

void PlaceMap::set_poses(std::int64_t first, const std::vector<Eigen::Isometry3d>& poses) {
  LIDARPR_CHECK(first >= 0 && static_cast<std::size_t>(first) + poses.size() <= entries_.size(),
                "poses for entries {} .. {} of a map of {}", first,
                first + static_cast<std::int64_t>(poses.size()) - 1, entries_.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    LIDARPR_CHECK(poses[k].matrix().allFinite(), "a non-finite pose for entry {}",
                  first + static_cast<std::int64_t>(k));
    entries_[static_cast<std::size_t>(first) + k].T_world_sensor = poses[k];
  }
  for (auto i = static_cast<std::size_t>(std::max<std::int64_t>(first, 1)); i < entries_.size();
       ++i) {
    entries_[i].travelled_m = travelled_after(entries_[i - 1], entries_[i].T_world_sensor);
  }
  // Rebuilt in id order: every cell's ids stay ascending, as select() expects.
  grid_.clear();
  for (std::size_t id = 0; id < entries_.size(); ++id) add_to_grid(static_cast<std::int64_t>(id));
}

void PlaceMap::add_to_grid(std::int64_t id) {
  const auto& pose = entries_[static_cast<std::size_t>(id)].T_world_sensor;
  if (!pose) return;
  const Eigen::Vector3d p = pose->translation();
  grid_[cell_key(cell_of(p.x()), cell_of(p.y()))].push_back(id);
}

PlaceMap::Selection PlaceMap::select(const MapGates& gates) const {
  Selection s;
  // Timestamps never decrease with the id: the time limits are a range of ids.
  const auto stamped_after = [&](double t) {
    return static_cast<std::size_t>(
        std::partition_point(entries_.begin(), entries_.end(),
                             [&](const MapEntry& e) { return !(e.timestamp_s > t); }) -
        entries_.begin());
  };
  s.end = std::min({gates.end_id, entries_.size(), stamped_after(gates.latest_s)});
  s.begin = static_cast<std::size_t>(
      std::partition_point(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(s.end),
                           [&](const MapEntry& e) { return e.timestamp_s < gates.earliest_s; }) -
      entries_.begin());
  if (!gates.radius || s.begin >= s.end) {
    s.end = std::max(s.begin, s.end);
    return s;
  }
  // The radius gate: entries of the cells the largest radius reaches, then each checked
  // with its own radius (the expression PlaceRecognizer used over every entry).
  const RadiusGate& g = *gates.radius;
  s.use_ids = true;
  const auto radius_of = [&](const MapEntry& e) {
    return g.radius_m + g.drift_per_m * (g.travelled_m - e.travelled_m);
  };
  // The radius is linear in travelled_m, which never decreases: largest at one end.
  const double largest = std::max(radius_of(entries_[s.begin]), radius_of(entries_[s.end - 1]));
  if (!(largest >= 0)) return s;
  const double reach = largest * (1 + 1e-9) + 1e-9;  // rounding of the norm against |dx|
  const std::int32_t x0 = cell_of(g.centre_world.x() - reach);
  const std::int32_t x1 = cell_of(g.centre_world.x() + reach);
  const std::int32_t y0 = cell_of(g.centre_world.y() - reach);
  const std::int32_t y1 = cell_of(g.centre_world.y() + reach);
  const auto take = [&](const std::vector<std::int64_t>& ids) {
    auto it = std::lower_bound(ids.begin(), ids.end(), static_cast<std::int64_t>(s.begin));
    for (; it != ids.end() && *it < static_cast<std::int64_t>(s.end); ++it) {
      const MapEntry& e = entries_[static_cast<std::size_t>(*it)];
      const double distance = (g.centre_world - e.T_world_sensor->translation()).norm();
      if (distance > radius_of(e)) continue;
      s.ids.push_back(*it);
    }
  };
  const double cells = (static_cast<double>(x1) - x0 + 1) * (static_cast<double>(y1) - y0 + 1);
  if (cells <= static_cast<double>(grid_.size())) {
    for (std::int32_t ix = x0;; ++ix) {
      for (std::int32_t iy = y0;; ++iy) {
        const auto it = grid_.find(cell_key(ix, iy));
        if (it != grid_.end()) take(it->second);
        if (iy == y1) break;
      }
      if (ix == x1) break;
    }
  } else {  // a radius wider than the map: every occupied cell within the square
    for (const auto& [key, ids] : grid_) {
      const auto ix = static_cast<std::int32_t>(static_cast<std::uint32_t>(key >> 32));
      const auto iy = static_cast<std::int32_t>(static_cast<std::uint32_t>(key));
      if (ix >= x0 && ix <= x1 && iy >= y0 && iy <= y1) take(ids);
    }
  }
  std::sort(s.ids.begin(), s.ids.end());
  return s;
}

std::vector<std::int64_t> PlaceMap::eligible_ids(const MapGates& gates) const {
  Selection s = select(gates);
  if (s.use_ids) return std::move(s.ids);
  std::vector<std::int64_t> ids(s.end - s.begin);
  std::iota(ids.begin(), ids.end(), static_cast<std::int64_t>(s.begin));
  return ids;
}

std::vector<Neighbour> PlaceMap::search_exhaustive(const float* query, std::size_t k,
                                                   const std::vector<std::int64_t>& ids) const {
  NearestK nearest(k);
  for (const std::int64_t id : ids) {
    nearest.offer(id, faiss::fvec_L2sqr(query, row(static_cast<std::size_t>(id)), dimension()));
  }
  return nearest.take();
}

std::vector<Neighbour> PlaceMap::search_range(const float* query, std::size_t k, std::size_t begin,
                                              std::size_t end) const {
  NearestK nearest(k);
  auto id = static_cast<std::int64_t>(begin);
  const auto scan = [&](const float* rows, std::size_t n) {
    for (std::size_t r = 0; r < n; ++r, ++id) {
      nearest.offer(id, faiss::fvec_L2sqr(query, rows + r * dimension(), dimension()));
    }
  };
  if (storage_ != nullptr) {
    scan(row(begin), end - begin);
  } else {
    descriptors_->runs(begin, end, scan);
  }
  return nearest.take();
}

std::vector<Neighbour> PlaceMap::search_index(
    const float* query, std::size_t k, std::size_t count, const faiss::IDSelector* selector,
    const std::function<bool(std::int64_t)>& eligible) const {
  std::vector<float> distances(k);
  std::vector<faiss::Index::idx_t> ids(k, -1);
  const auto kk = static_cast<faiss::Index::idx_t>(k);
  SingleThreaded one;
  if (ivf_of(index_.get()) != nullptr) {  // the selector filters the probed lists
    faiss::SearchParametersIVF params;
    params.sel = const_cast<faiss::IDSelector*>(selector);
    params.nprobe = static_cast<std::size_t>(nprobe_);
    index_->search(1, query, kk, distances.data(), ids.data(), &params);
  } else if (dynamic_cast<const faiss::IndexHNSW*>(index_.get()) != nullptr) {
    // Nodes outside the selection are walked but not returned: search as much deeper as
    // the selection is smaller than the map (in FAISS 1.7.3 this only delays the stop; the
    // queue keeps the index's efSearch).
    faiss::SearchParametersHNSW params;
    params.sel = const_cast<faiss::IDSelector*>(selector);
    const double deeper = static_cast<double>(entries_.size()) / static_cast<double>(count);
    params.efSearch = static_cast<int>(
        std::min(1e6, std::ceil(std::max<double>(ef_search_, static_cast<double>(k)) * deeper)));
    index_->search(1, query, kk, distances.data(), ids.data(), &params);
  } else {
    // An index without selectors in FAISS 1.7.3: ask for more until k eligible ones come.
    std::vector<Neighbour> out;
    for (std::size_t fetch = std::min(entries_.size(), 4 * k);; fetch *= 2) {
      fetch = std::min(fetch, entries_.size());
      std::vector<float> fetched_distances(fetch);
      std::vector<faiss::Index::idx_t> fetched(fetch);
      index_->search(1, query, static_cast<faiss::Index::idx_t>(fetch), fetched_distances.data(),
                     fetched.data());
      out.clear();
      for (std::size_t r = 0; r < fetch && out.size() < k; ++r) {
        if (fetched[r] >= 0 && eligible(fetched[r]))
          out.push_back({fetched[r], fetched_distances[r]});
      }
      if (out.size() == k || fetch == entries_.size()) break;
    }
    std::sort(out.begin(), out.end(), nearer);
    return out;
  }
  std::vector<Neighbour> out;
  for (std::size_t r = 0; r < k; ++r) {
    if (ids[r] < 0) continue;
    LIDARPR_CHECK(eligible(ids[r]), "FAISS returned entry {}, which the selector excludes", ids[r]);
    out.push_back({ids[r], distances[r]});
  }
  std::sort(out.begin(), out.end(), nearer);
  return out;
}

std::vector<Neighbour> PlaceMap::search_selection(const float* query, std::size_t k,
                                                  const Selection& s) const {
  const std::size_t count = s.count();
  if (k == 0 || count == 0) return {};
  k = std::min(k, count);
  const bool flat = index_ == nullptr;  // the map's own exact scan
  const double deeper = static_cast<double>(entries_.size()) / static_cast<double>(count);
  const faiss::IndexIVF* ivf = ivf_of(index_.get());
  // Exhaustive when cheaper than the index would be: an IVF scans about nprobe of its
  // lists (and is searched exactly until it is trained).
  const bool small =
      flat || count <= kExhaustiveLimit || !index_->is_trained ||
      (ivf != nullptr ? static_cast<double>(count) * static_cast<double>(ivf->nlist) <=
                            static_cast<double>(nprobe_) * static_cast<double>(entries_.size())
                      : static_cast<double>(kExhaustiveShare) * ef_search_ * deeper >=
                            static_cast<double>(count));
  if (s.use_ids && small) return search_exhaustive(query, k, s.ids);
  if (small) return search_range(query, k, s.begin, s.end);
  const auto in_range = [&](std::int64_t id) {
    return id >= static_cast<std::int64_t>(s.begin) && id < static_cast<std::int64_t>(s.end);
  };
  std::vector<Neighbour> out;
  if (!s.use_ids) {
    const faiss::IDSelectorRange selector(static_cast<faiss::Index::idx_t>(s.begin),
                                          static_cast<faiss::Index::idx_t>(s.end));
    const bool every = s.begin == 0 && s.end == entries_.size();
    out = search_index(query, k, count, every ? nullptr : &selector, in_range);
  } else {
    std::vector<std::uint8_t> bitmap((entries_.size() + 7) / 8, 0);
    for (const std::int64_t id : s.ids) {
      bitmap[static_cast<std::size_t>(id) / 8] |= static_cast<std::uint8_t>(1u << (id % 8));
    }
    const faiss::IDSelectorBitmap selector(bitmap.size(), bitmap.data());
    out = search_index(query, k, count, &selector, [&](std::int64_t id) {
      return std::binary_search(s.ids.begin(), s.ids.end(), id);
    });
  }
  // An approximate search that came back short (a selection FAISS's graph walk missed):
  // the eligible set, exhaustively.
  if (out.size() < k) {
    return s.use_ids ? search_exhaustive(query, k, s.ids) : search_range(query, k, s.begin, s.end);
  }
  return out;
}

std::vector<Neighbour> PlaceMap::search_gated(const float* query, std::size_t k,
                                              const MapGates& gates) const {
  return search_selection(query, k, select(gates));
}

std::vector<Neighbour> PlaceMap::search(const float* query, std::size_t k,
                                        const std::vector<std::uint8_t>& eligible) const {
  if (k == 0 || entries_.empty()) return {};
  const bool all = eligible.empty();
  LIDARPR_CHECK(all || eligible.size() == entries_.size(), "eligible mask of {} for {} entries",
                eligible.size(), entries_.size());
  Selection s;
  s.end = entries_.size();
  if (!all) {
    s.use_ids = true;
    for (std::size_t i = 0; i < eligible.size(); ++i) {
      if (eligible[i] != 0) s.ids.push_back(static_cast<std::int64_t>(i));
    }
  }
  return search_selection(query, k, s);
}

MapMemory PlaceMap::memory() const {
  MapMemory m;
  m.descriptors = storage_ != nullptr ? storage_->codes.capacity() : descriptors_->bytes();
  if (rerank_rows_) m.descriptors += rerank_rows_->bytes();
  m.index = index_bytes(index_.get());
  m.entries = entries_.size() * sizeof(MapEntry) + clouds_.size() * sizeof(clouds_[0]);
  for (const auto& [key, ids] : grid_) {
    m.grid += sizeof(key) + sizeof(ids) + ids.capacity() * sizeof(ids[0]) + 2 * sizeof(void*);
  }
  m.grid += grid_.bucket_count() * sizeof(void*);
  for (const auto& cloud : clouds_) {
    if (cloud) m.clouds += (cloud->xyz.capacity() + cloud->normals.capacity()) * sizeof(float);
  }
  return m;
}

void PlaceMap::save(const fs::path& dir, const std::function<void(const fs::path&)>& extra) const {
  bank::DescriptorBank bank;
  bank.descriptors.rows = size();
  bank.descriptors.dim = dimension();
  bank.descriptors.values.resize(size() * dimension());
  if (storage_ != nullptr) {
    std::copy_n(storage_->get_xb(), size() * dimension(), bank.descriptors.values.begin());
  } else {
    descriptors_->copy(0, size(), bank.descriptors.values.data());
  }
  std::vector<std::uint8_t> has_pose;
  std::vector<double> travelled;
  for (const auto& e : entries_) {
    bank.poses.push_back(e.T_world_sensor.value_or(Eigen::Isometry3d::Identity()));
    bank.timestamps.push_back(e.timestamp_s);
    bank.frame_ids.push_back(e.frame_id);
    has_pose.push_back(e.T_world_sensor ? 1 : 0);
    travelled.push_back(e.travelled_m);
  }
  bank.meta.describer = describer_.name;
  bank.meta.checkpoint_checksum = describer_.checkpoint_checksum;
  bank.meta.backbone_checksum = describer_.backbone_checksum;
  bank.meta.projection = describer_.projection;
  bank.meta.projection_hash = describer_.projection_hash;
  bank.meta.sequence = "online";
  // A re-ranking describer's keys are searched as they are (Scan Context's ring keys).
  bank.meta.normalized = reranking_.empty();
  bank.meta.normalizable = reranking_.empty();
  bank.rerank = reranking_;
  if (rerank_rows_) {
    bank.rerank.values.resize(size() * reranking_.width);
    rerank_rows_->copy(0, size(), bank.rerank.values.data());
  }
  const bool any_cloud = std::any_of(clouds_.begin(), clouds_.end(),
                                     [](const auto& cloud) { return cloud != nullptr; });
  const auto n = static_cast<std::int64_t>(size());
  bank::write_bank(dir, bank, [&](const fs::path& folder) {
    write_npy(folder / "has_pose.npy", has_pose, {n});
    write_npy(folder / "travelled.npy", travelled, {n});
    if (any_cloud) write_clouds(folder / "clouds.bin", clouds_);
    if (index_ != nullptr && storage_ != index_.get()) {
      write_saved_index(*index_, folder / kIndexFile);
    }
    if (extra) extra(folder);
  });
}

PlaceMap PlaceMap::load(const fs::path& dir, const DescriberIdentity& expected,
                        MapIndexConfig index, bank::RerankData reranking) {
  bank::DescriptorBank bank = bank::read_bank(dir);  // rigid finite poses, equal lengths
  bank::require_same_identity(bank::identity_of(bank.meta, bank.descriptors.dim), expected,
                              "map " + dir.string(),
                              "load it into the recognizer that made it, or build a new map");
  if (!reranking.empty() &&
      (bank.rerank.kind != reranking.kind || bank.rerank.width != reranking.width)) {
    fail("{}: a map of {} keeps every place's {} row ({} floats, rerank.npy), and this one {}",
         dir.string(), expected.name, reranking.kind_name(), reranking.width,
         bank.rerank.empty() ? std::string("has none")
                             : fmt::format("holds {} rows of {} floats", bank.rerank.kind_name(),
                                           bank.rerank.width));
  }
  const std::size_t n = bank.size();
  for (std::size_t i = 1; i < n; ++i) {
    if (!(bank.timestamps[i] >= bank.timestamps[i - 1])) {
      fail(
          "{}: entry {} (frame {}) is stamped {:.6f} s, before entry {} ({:.6f} s): a map's "
          "timestamps never decrease",
          (dir / "timestamps.npy").string(), i, bank.frame_ids[i], bank.timestamps[i], i - 1,
          bank.timestamps[i - 1]);
    }
  }
  const auto read_extra = [&](const char* name, DType dtype) {
    const fs::path path = dir / name;
    NpyArray array = read_npy(path);
    if (array.dtype != dtype ||
        array.shape != std::vector<std::int64_t>{static_cast<std::int64_t>(n)}) {
      fail("{}: holds {} of shape [{}], expected {} of shape [{}] (one per entry)", path.string(),
           dtype_name(array.dtype), fmt::join(array.shape, ", "), dtype_name(dtype), n);
    }
    return array;
  };
  std::vector<std::uint8_t> has_pose(n, 1);
  if (fs::exists(dir / "has_pose.npy")) {
    const NpyArray array = read_extra("has_pose.npy", DType::kUInt8);
    std::copy_n(array.data<std::uint8_t>(), n, has_pose.begin());
    for (std::size_t i = 0; i < n; ++i) {
      if (has_pose[i] > 1) {
        fail("{}: entry {} holds {}, expected 0 or 1", (dir / "has_pose.npy").string(), i,
             has_pose[i]);
      }
    }
  }
  std::vector<double> travelled(n, 0.0);
  if (fs::exists(dir / "travelled.npy")) {
    const NpyArray array = read_extra("travelled.npy", DType::kFloat64);
    std::copy_n(array.data<double>(), n, travelled.begin());
    for (std::size_t i = 0; i < n; ++i) {
      const bool ordered = i == 0 || travelled[i] >= travelled[i - 1];
      if (!std::isfinite(travelled[i]) || travelled[i] < 0 || !ordered) {
        fail(
            "{}: entry {} holds {} m, expected the distance travelled up to it: finite, >= 0 "
            "and never less than the entry before's{}",
            (dir / "travelled.npy").string(), i, travelled[i],
            i == 0 ? std::string() : fmt::format(" ({} m)", travelled[i - 1]));
      }
    }
  } else {
    // A bank of `lidarpr export`: its poses are the dataset's, travelled along in order.
    for (std::size_t i = 1; i < n; ++i) {
      travelled[i] =
          travelled[i - 1] + (bank.poses[i].translation() - bank.poses[i - 1].translation()).norm();
    }
  }
  std::vector<std::optional<VerificationCloud>> clouds(n);
  if (fs::exists(dir / "clouds.bin")) clouds = read_clouds(dir / "clouds.bin", n);
  read_map_ground_truth(dir, n);  // the file a replay judges by, refused here as there

  PlaceMap map(expected, std::move(index), reranking);
  if (map.rerank_rows_) map.rerank_rows_->append(bank.rerank.values.data(), n);
  for (std::size_t i = 0; i < n; ++i) {
    MapEntry entry;
    entry.frame_id = bank.frame_ids[i];
    entry.timestamp_s = bank.timestamps[i];
    if (has_pose[i] != 0) entry.T_world_sensor = bank.poses[i];
    entry.travelled_m = travelled[i];
    map.entries_.push_back(entry);
    map.add_to_grid(static_cast<std::int64_t>(i));
  }
  for (auto& cloud : clouds) {
    map.clouds_.push_back(cloud ? std::make_shared<const VerificationCloud>(std::move(*cloud))
                                : nullptr);
  }
  const float* descriptors = bank.descriptors.values.data();
  std::unique_ptr<faiss::Index> saved;
  if (map.index_ != nullptr)
    saved = read_saved_index(dir / kIndexFile, *map.index_, descriptors, n);
  if (saved) {
    map.index_ = std::move(saved);
    map.storage_ = flat_storage(map.index_.get());
    set_hnsw_depth(map.index_.get(), map.ef_search_);
    if (ivf_of(map.index_.get()) != nullptr) {
      map.trained_size_ = n;
      reserve_list_growth(map.index_.get());
    }
  } else if (map.index_ != nullptr && ivf_of(map.index_.get()) == nullptr) {
    map.index_->add(static_cast<faiss::Index::idx_t>(n), descriptors);  // HNSW: on every core
  }
  if (map.storage_ == nullptr) map.descriptors_->append(descriptors, n);
  if (map.trained_size_ == 0 && map.train_size() > 0 && n >= map.train_size()) {
    map.start_training(n, false);  // a start, not a robot's running loop: trained before use
  }
  return map;
}

std::size_t PlaceMap::entries_without_cloud() const {
  return static_cast<std::size_t>(
      std::count_if(clouds_.begin(), clouds_.end(),
                    [](const auto& cloud) { return !cloud || cloud->size() == 0; }));
}

}  // namespace lidarpr::recognition
