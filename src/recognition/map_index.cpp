#include "recognition/map_index.h"

#include <faiss/Index.h>
#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVF.h>
#include <faiss/IndexIVFFlat.h>
#include <faiss/impl/FaissException.h>
#include <faiss/index_factory.h>
#include <faiss/index_io.h>
#include <faiss/invlists/InvertedLists.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>
#include <typeinfo>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/rng.h"

namespace lidarpr::recognition {
namespace fs = std::filesystem;

namespace {

/// An IVF index is trained once the map holds this many entries per list (FAISS warns
/// below 39): before, the map is searched exactly (at 1024 lists, 41k entries: ~2 ms).
constexpr std::size_t kTrainPerList = 40;
/// k-means runs on at most this many entries per list (FAISS subsamples, seeded).
constexpr int kTrainSamplePerList = 64;
/// And is trained again from every entry whenever the map has grown this many times since,
/// so that its lists follow places the robot reached later.
constexpr std::size_t kRetrainGrowth = 4;

/// A trained IVF's lists are reserved for this many times the entries each holds: past the
/// next training (kRetrainGrowth), so that the old index, which takes the entries while the
/// next one trains in the background, never grows a list either. A list is one vector; one
/// of 20k entries (a place driven a hundred times) copies 10 MB when it grows, inside the
/// add() that grows it. Reserved, not touched: the pages are the kernel's until written.
constexpr std::size_t kListReserveGrowth = 2 * kRetrainGrowth;

/// Seed of the choice of the rows an IVF's k-means runs on (train_ivf).
constexpr std::uint64_t kTrainSampleSeed = 1234;

/// Whether `a` is an index of the kind `b` is (the same classes, HNSW with the same links
/// per level), so that a saved index can stand for a new one made from the same factory.
bool same_kind(const faiss::Index& a, const faiss::Index& b) {
  if (typeid(a) != typeid(b) || a.d != b.d || a.metric_type != b.metric_type) return false;
  if (const auto* ia = ivf_of(&a)) {
    const auto* ib = ivf_of(&b);
    // Flat quantizers only (index_factory's "IVF<n>,..."; read back as IndexFlat).
    const auto* qa = dynamic_cast<const faiss::IndexFlat*>(ia->quantizer);
    const auto* qb = dynamic_cast<const faiss::IndexFlat*>(ib->quantizer);
    return ia->nlist == ib->nlist && ia->code_size == ib->code_size && qa != nullptr &&
           qb != nullptr && qa->metric_type == qb->metric_type;
  }
  const auto* ha = dynamic_cast<const faiss::IndexHNSW*>(&a);
  const auto* hb = dynamic_cast<const faiss::IndexHNSW*>(&b);
  if (ha == nullptr) return true;
  if (ha->storage == nullptr || hb->storage == nullptr ||
      ha->storage->metric_type != hb->storage->metric_type ||
      ha->hnsw.cum_nneighbor_per_level != hb->hnsw.cum_nneighbor_per_level) {
    return false;
  }
  // read_index gives the flat storage back as an IndexFlat, not the IndexFlatL2 written.
  const bool flat_a = flat_storage(&a) != nullptr, flat_b = flat_storage(&b) != nullptr;
  return flat_a || flat_b ? flat_a == flat_b : typeid(*ha->storage) == typeid(*hb->storage);
}

/// Fails unless the HNSW graph of `index` is consistent with its `n` entries: every
/// offset, level and link within bounds (a damaged file would make searches read outside
/// the graph).
void check_graph(const faiss::IndexHNSW& index, std::size_t n, const fs::path& path) {
  const faiss::HNSW& g = index.hnsw;
  const auto bad = [&](const std::string& what) {
    fail("{}: {} (a damaged index; delete it and the map's index is rebuilt)", path.string(), what);
  };
  const auto& cum = g.cum_nneighbor_per_level;
  if (g.levels.size() != n || g.offsets.size() != n + 1 || g.offsets[0] != 0) {
    bad(fmt::format("a graph of {} levels and {} offsets for {} entries", g.levels.size(),
                    g.offsets.size(), n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int level = g.levels[i];
    if (level < 1 || static_cast<std::size_t>(level) >= cum.size() ||
        g.offsets[i + 1] - g.offsets[i] != static_cast<std::size_t>(cum[level])) {
      bad(fmt::format("entry {}: level {} and {} links", i, level,
                      g.offsets[i + 1] - g.offsets[i]));
    }
  }
  if (g.offsets[n] != g.neighbors.size()) {
    bad(fmt::format("{} links for offsets up to {}", g.neighbors.size(), g.offsets[n]));
  }
  for (std::size_t j = 0; j < g.neighbors.size(); ++j) {
    if (g.neighbors[j] < -1 || g.neighbors[j] >= static_cast<int>(n)) {
      bad(fmt::format("link {} names entry {}", j, g.neighbors[j]));
    }
  }
  const bool entry_ok = n == 0 ? g.entry_point == -1
                               : g.entry_point >= 0 && g.entry_point < static_cast<int>(n) &&
                                     g.max_level == g.levels[g.entry_point] - 1;
  if (!entry_ok) bad(fmt::format("entry point {} at level {}", g.entry_point, g.max_level));
}

/// Fails unless the inverted lists of `index` hold each of the map's `n` entries exactly
/// once (ids in range; an IVF-Flat's codes equal to the map's descriptors): a damaged file
/// would make searches return entries that do not exist.
void check_lists(const faiss::IndexIVF& index, const float* descriptors, std::size_t n,
                 const fs::path& path) {
  const auto bad = [&](const std::string& what) {
    fail("{}: {} (a damaged index; delete it and the map's index is rebuilt)", path.string(), what);
  };
  if (index.quantizer == nullptr ||
      index.quantizer->ntotal != static_cast<faiss::Index::idx_t>(index.nlist)) {
    bad(fmt::format("{} centroids for {} lists", index.quantizer ? index.quantizer->ntotal : 0,
                    index.nlist));
  }
  const bool flat_codes = dynamic_cast<const faiss::IndexIVFFlat*>(&index) != nullptr;
  const std::size_t row_bytes = static_cast<std::size_t>(index.d) * sizeof(float);
  std::vector<std::uint8_t> seen(n, 0);
  for (std::size_t list = 0; list < index.nlist; ++list) {
    const std::size_t size = index.invlists->list_size(list);
    const faiss::Index::idx_t* ids = index.invlists->get_ids(list);
    const std::uint8_t* codes = index.invlists->get_codes(list);
    for (std::size_t j = 0; j < size; ++j) {
      const faiss::Index::idx_t id = ids[j];
      if (id < 0 || static_cast<std::size_t>(id) >= n || seen[static_cast<std::size_t>(id)]) {
        bad(fmt::format("list {} holds entry {} (of {}, each once)", list, id, n));
      }
      seen[static_cast<std::size_t>(id)] = 1;
      if (flat_codes &&
          std::memcmp(codes + j * index.code_size,
                      descriptors + static_cast<std::size_t>(id) * index.d, row_bytes) != 0) {
        fail("{}: holds other descriptors than descriptors.npy (written with another map?)",
             path.string());
      }
    }
  }
  if (std::find(seen.begin(), seen.end(), 0) != seen.end()) {
    bad(fmt::format("entry {} is in no list",
                    std::find(seen.begin(), seen.end(), 0) - seen.begin()));
  }
}

/// Bytes of an HNSW graph (links, levels, offsets); 0 for other indexes.
std::size_t graph_bytes(const faiss::Index* index) {
  const auto* hnsw = dynamic_cast<const faiss::IndexHNSW*>(index);
  if (hnsw == nullptr) return 0;
  const faiss::HNSW& g = hnsw->hnsw;
  return g.neighbors.capacity() * sizeof(g.neighbors[0]) +
         g.levels.capacity() * sizeof(g.levels[0]) + g.offsets.capacity() * sizeof(g.offsets[0]);
}

}  // namespace

faiss::IndexIVF* ivf_of(faiss::Index* index) {
  return dynamic_cast<faiss::IndexIVF*>(index);
}
const faiss::IndexIVF* ivf_of(const faiss::Index* index) {
  return dynamic_cast<const faiss::IndexIVF*>(index);
}

void set_hnsw_depth(faiss::Index* index, int ef_search) {
  if (auto* hnsw = dynamic_cast<faiss::IndexHNSW*>(index)) hnsw->hnsw.efSearch = ef_search;
}

const faiss::IndexFlat* flat_storage(const faiss::Index* index) {
  if (const auto* flat = dynamic_cast<const faiss::IndexFlat*>(index)) return flat;
  if (const auto* hnsw = dynamic_cast<const faiss::IndexHNSW*>(index)) {
    return dynamic_cast<const faiss::IndexFlat*>(hnsw->storage);
  }
  return nullptr;
}

std::unique_ptr<faiss::Index> read_saved_index(const fs::path& path, const faiss::Index& fresh,
                                               const float* descriptors, std::size_t n) {
  std::error_code error;
  if (flat_storage(&fresh) == &fresh || !fs::exists(path, error)) return nullptr;  // Flat: a copy
  {
    const RegularFile file(path, "index file");  // a FIFO would block FAISS's read forever
  }
  std::unique_ptr<faiss::Index> index;
  try {
    index.reset(faiss::read_index(path.c_str()));
  } catch (const faiss::FaissException& e) {
    fail("{}: not a FAISS index FAISS can read ({})", path.string(), library_reason(e.msg));
  }
  if (!same_kind(*index, fresh)) {
    spdlog::info("{}: an index of another kind than the map's factory; rebuilding it",
                 path.string());
    return nullptr;
  }
  if (!index->is_trained && index->ntotal == 0) return nullptr;  // an IVF not yet trained
  if (index->ntotal != static_cast<faiss::Index::idx_t>(n)) {
    fail("{}: indexes {} entries, but descriptors.npy holds {}", path.string(), index->ntotal, n);
  }
  if (const auto* hnsw = dynamic_cast<const faiss::IndexHNSW*>(index.get())) {
    check_graph(*hnsw, n, path);
  }
  if (const auto* ivf = ivf_of(index.get())) check_lists(*ivf, descriptors, n, path);
  const faiss::IndexFlat* storage = flat_storage(index.get());
  if (storage != nullptr &&
      (storage->ntotal != index->ntotal ||
       std::memcmp(storage->get_xb(), descriptors,
                   n * static_cast<std::size_t>(index->d) * sizeof(float)) != 0)) {
    fail("{}: holds other descriptors than descriptors.npy (written with another map?)",
         path.string());
  }
  return index;
}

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
         library_reason(error.msg));
  }
  if (auto* ivf = ivf_of(index.get())) {
    ivf->cp.max_points_per_centroid = kTrainSamplePerList;
  } else if (!index->is_trained) {
    fail(
        "loop.index.factory '{}' needs training before entries can be added, which an "
        "incremental map cannot give it: use Flat (exact), an index without training (e.g. "
        "HNSW32) or an IVF (e.g. IVF1024,Flat), which the map trains itself",
        config.factory);
  }
  return index;
}

std::size_t ivf_train_size(const faiss::Index* index, std::size_t trained_size) {
  const faiss::IndexIVF* ivf = ivf_of(index);
  if (ivf == nullptr) return 0;
  return trained_size == 0 ? kTrainPerList * ivf->nlist : kRetrainGrowth * trained_size;
}

void reserve_list_growth(faiss::Index* index) {
  faiss::IndexIVF* ivf = ivf_of(index);
  auto* lists = ivf != nullptr ? dynamic_cast<faiss::ArrayInvertedLists*>(ivf->invlists) : nullptr;
  if (lists == nullptr) return;
  for (std::size_t list = 0; list < lists->nlist; ++list) {
    const std::size_t reserved = kListReserveGrowth * lists->ids[list].size();
    lists->ids[list].reserve(reserved);
    lists->codes[list].reserve(reserved * lists->code_size);
  }
}

std::unique_ptr<faiss::Index> train_ivf(const MapIndexConfig& config, const RowStore& rows,
                                        std::size_t count) {
  auto fresh = make_index(config, rows.width());
  const faiss::IndexIVF* ivf = ivf_of(fresh.get());
  LIDARPR_CHECK(ivf != nullptr, "train_ivf for '{}', which is not an IVF", config.factory);
  // Selection sampling (Knuth's algorithm S): `sample` of the `count` rows, each set as
  // likely, in id order, read run by run (the store's rows are not one array).
  const std::size_t sample = std::min(count, ivf->nlist * kTrainSamplePerList);
  std::vector<float> chosen;
  chosen.reserve(sample * rows.width());
  Rng rng(kTrainSampleSeed);
  std::size_t seen = 0;
  rows.runs(0, count, [&](const float* run, std::size_t n) {
    for (std::size_t r = 0; r < n; ++r, ++seen) {
      const std::size_t wanted = sample - chosen.size() / rows.width();
      if (rng.uniform_index(count - seen) < wanted) {
        chosen.insert(chosen.end(), run + r * rows.width(), run + (r + 1) * rows.width());
      }
    }
  });
  fresh->train(static_cast<faiss::Index::idx_t>(sample), chosen.data());
  // Filled in batches of 64k rows: FAISS assigns a batch to its lists with one BLAS product
  // (a run of the store is only 256 KiB).
  constexpr std::size_t kBatchRows = 65536;
  std::vector<float> batch;
  batch.reserve(std::min(count, kBatchRows) * rows.width());
  const auto add_batch = [&] {
    fresh->add(static_cast<faiss::Index::idx_t>(batch.size() / rows.width()), batch.data());
    batch.clear();
  };
  rows.runs(0, count, [&](const float* run, std::size_t n) {
    batch.insert(batch.end(), run, run + n * rows.width());
    if (batch.size() >= kBatchRows * rows.width()) add_batch();
  });
  if (!batch.empty()) add_batch();
  reserve_list_growth(fresh.get());
  return fresh;
}

std::size_t index_bytes(const faiss::Index* index) {
  std::size_t bytes = graph_bytes(index);
  if (const faiss::IndexIVF* ivf = ivf_of(index)) {  // lists (codes, ids), centroids
    for (std::size_t list = 0; list < ivf->nlist; ++list) {
      bytes += ivf->invlists->list_size(list) * (ivf->code_size + sizeof(faiss::Index::idx_t));
    }
    bytes += static_cast<std::size_t>(ivf->quantizer->ntotal) * static_cast<std::size_t>(ivf->d) *
             sizeof(float);
  }
  if (flat_storage(index) == nullptr) {  // the index's own codes (e.g. HNSW over SQfp16)
    const auto* hnsw = dynamic_cast<const faiss::IndexHNSW*>(index);
    const faiss::Index* inner = hnsw != nullptr ? hnsw->storage : index;
    if (const auto* codes = dynamic_cast<const faiss::IndexFlatCodes*>(inner)) {
      bytes += codes->codes.capacity();
    }
  }
  return bytes;
}

void write_saved_index(const faiss::Index& index, const fs::path& path) {
  try {
    faiss::write_index(&index, path.c_str());
  } catch (const faiss::FaissException& error) {  // a full disk: a user's error, not a bug
    fail("cannot write {}: {}", path.filename().string(), library_reason(error.msg));
  }
}

}  // namespace lidarpr::recognition
