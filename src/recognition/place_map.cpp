#include "recognition/place_map.h"

#include <faiss/Index.h>
#include <faiss/IndexFlat.h>
#include <faiss/impl/FaissException.h>
#include <faiss/index_factory.h>
#include <faiss/utils/distances.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/atomic_file.h"
#include "core/checked_size.h"
#include "core/checksum.h"
#include "core/error.h"
#include "core/npy.h"

namespace lidarpr::recognition {
namespace fs = std::filesystem;

namespace {

constexpr char kCloudMagic[8] = {'L', 'P', 'R', 'C', 'L', 'D', '0', '1'};
/// Eligible sets up to this size are searched exhaustively over the stored descriptors
/// (exact, and cheaper than filtering a whole-index search); larger ones through FAISS.
constexpr std::size_t kExhaustiveLimit = 4096;

std::unique_ptr<faiss::Index> make_index(const MapIndexConfig& config, std::size_t dimension) {
  if (config.factory == "Flat") {
    return std::make_unique<faiss::IndexFlatL2>(static_cast<faiss::Index::idx_t>(dimension));
  }
  std::unique_ptr<faiss::Index> index;
  try {
    index.reset(faiss::index_factory(static_cast<int>(dimension), config.factory.c_str(),
                                     faiss::METRIC_L2));
  } catch (const faiss::FaissException& error) {
    fail("loop.index.factory '{}': FAISS does not know it ({})", config.factory,
         error.msg.substr(0, 200));
  }
  if (!index->is_trained) {
    fail(
        "loop.index.factory '{}' needs training before entries can be added, which an "
        "incremental map cannot give it: use Flat (exact) or an index without training, e.g. "
        "HNSW32",
        config.factory);
  }
  return index;
}

bool nearer(const Neighbour& a, const Neighbour& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.id < b.id);
}

void write_clouds(const fs::path& path,
                  const std::vector<std::optional<VerificationCloud>>& clouds) {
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
    fail("{}: {} (expected a lidarpr cloud file: see recognition/place_map.h)", path.string(),
         what);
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

}  // namespace

PlaceMap::PlaceMap(DescriberIdentity describer, MapIndexConfig index)
    : describer_(std::move(describer)), index_config_(std::move(index)) {
  if (describer_.dimension == 0) fail("a place map needs descriptors of dimension >= 1");
  index_ = make_index(index_config_, describer_.dimension);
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

const float* PlaceMap::descriptor(std::int64_t id) const {
  entry(id);  // checks the id
  return descriptors_.data() + static_cast<std::size_t>(id) * dimension();
}

const VerificationCloud* PlaceMap::cloud(std::int64_t id) const {
  entry(id);
  const auto& cloud = clouds_[static_cast<std::size_t>(id)];
  return cloud ? &*cloud : nullptr;
}

std::int64_t PlaceMap::add(const float* descriptor, const MapEntry& entry,
                           std::optional<VerificationCloud> cloud) {
  index_->add(1, descriptor);
  descriptors_.insert(descriptors_.end(), descriptor, descriptor + dimension());
  entries_.push_back(entry);
  clouds_.push_back(std::move(cloud));
  return static_cast<std::int64_t>(entries_.size()) - 1;
}

std::vector<Neighbour> PlaceMap::search(const float* query, std::size_t k,
                                        const std::vector<std::uint8_t>& eligible) const {
  std::vector<Neighbour> out;
  if (k == 0 || entries_.empty()) return out;
  const bool all = eligible.empty();
  LIDARPR_CHECK(all || eligible.size() == entries_.size(), "eligible mask of {} for {} entries",
                eligible.size(), entries_.size());
  const std::size_t candidates =
      all ? entries_.size()
          : static_cast<std::size_t>(std::count(eligible.begin(), eligible.end(), 1));
  if (candidates == 0) return out;
  k = std::min(k, candidates);
  if (!all && (candidates <= kExhaustiveLimit || index_config_.factory == "Flat")) {
    // Exact over the eligible rows: the same squared L2 (and SIMD kernel) IndexFlatL2 uses.
    out.reserve(candidates);
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (eligible[i] == 0) continue;
      out.push_back({static_cast<std::int64_t>(i),
                     faiss::fvec_L2sqr(query, descriptors_.data() + i * dimension(), dimension())});
    }
    std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(k), out.end(), nearer);
    out.resize(k);
    return out;
  }
  // The index, asking for more until k eligible ones are found (all: at once).
  for (std::size_t fetch = all ? k : std::min(entries_.size(), 4 * k);; fetch *= 2) {
    fetch = std::min(fetch, entries_.size());
    std::vector<float> distances(fetch);
    std::vector<faiss::Index::idx_t> ids(fetch);
    index_->search(1, query, static_cast<faiss::Index::idx_t>(fetch), distances.data(), ids.data());
    out.clear();
    for (std::size_t r = 0; r < fetch && out.size() < k; ++r) {
      if (ids[r] < 0 || (!all && eligible[static_cast<std::size_t>(ids[r])] == 0)) continue;
      out.push_back({ids[r], distances[r]});
    }
    if (out.size() == k || fetch == entries_.size()) break;
  }
  std::sort(out.begin(), out.end(), nearer);
  return out;
}

void PlaceMap::save(const fs::path& dir, const std::function<void(const fs::path&)>& extra) const {
  bank::DescriptorBank bank;
  bank.descriptors.rows = size();
  bank.descriptors.dim = dimension();
  bank.descriptors.values = descriptors_;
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
  bank.meta.normalized = true;
  const bool any_cloud = std::any_of(clouds_.begin(), clouds_.end(),
                                     [](const auto& cloud) { return cloud.has_value(); });
  const auto n = static_cast<std::int64_t>(size());
  bank::write_bank(dir, bank, [&](const fs::path& folder) {
    write_npy(folder / "has_pose.npy", has_pose, {n});
    write_npy(folder / "travelled.npy", travelled, {n});
    if (any_cloud) write_clouds(folder / "clouds.bin", clouds_);
    if (extra) extra(folder);
  });
}

PlaceMap PlaceMap::load(const fs::path& dir, const DescriberIdentity& expected,
                        MapIndexConfig index) {
  const bank::DescriptorBank bank = bank::read_bank(dir);  // rigid finite poses, equal lengths
  bank::require_same_identity(bank::identity_of(bank.meta, bank.descriptors.dim), expected,
                              "map " + dir.string(),
                              "load it into the recognizer that made it, or build a new map");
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

  PlaceMap map(expected, std::move(index));
  for (std::size_t i = 0; i < n; ++i) {
    MapEntry entry;
    entry.frame_id = bank.frame_ids[i];
    entry.timestamp_s = bank.timestamps[i];
    if (has_pose[i] != 0) entry.T_world_sensor = bank.poses[i];
    entry.travelled_m = travelled[i];
    map.add(bank.descriptors.row(i), entry, std::move(clouds[i]));
  }
  return map;
}

std::size_t PlaceMap::entries_without_cloud() const {
  return static_cast<std::size_t>(
      std::count_if(clouds_.begin(), clouds_.end(),
                    [](const auto& cloud) { return !cloud || cloud->size() == 0; }));
}

}  // namespace lidarpr::recognition
