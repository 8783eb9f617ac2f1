#pragma once
/// \file
/// The FAISS index of a place map (place_map.h): the kinds a map accepts (Flat, an index
/// without training such as HNSW, an IVF the map trains itself as it grows), when an IVF is
/// trained, the saved index file (map_index.faiss) read back only when it is of the kind
/// asked for and consistent with the map's descriptors, and its memory. Inside recognition
/// only: the map's users see none of FAISS.

#include <cstddef>
#include <filesystem>
#include <memory>

#include "recognition/loop_config.h"
#include "recognition/row_store.h"

namespace faiss {
struct Index;
struct IndexFlat;
struct IndexIVF;
}  // namespace faiss

namespace lidarpr::recognition {

/// A new empty index of loop.index.factory over `dimension`-D descriptors; throws
/// lidarpr::Error naming the key for a factory string FAISS does not know or an index that
/// needs training other than an IVF's (an IVF's k-means samples at most 64 entries per list).
std::unique_ptr<faiss::Index> make_index(const MapIndexConfig& config, std::size_t dimension);

/// The IVF behind `index`, nullptr for other kinds.
faiss::IndexIVF* ivf_of(faiss::Index* index);
const faiss::IndexIVF* ivf_of(const faiss::Index* index);

/// The index's float rows when it stores them (Flat; HNSW over a flat storage), else nullptr.
const faiss::IndexFlat* flat_storage(const faiss::Index* index);

/// FAISS 1.7.3 sizes an HNSW search's queue by the index's efSearch, not by the one of
/// SearchParametersHNSW (which only moves the stopping rule): the depth is set on the index.
/// Nothing for other kinds.
void set_hnsw_depth(faiss::Index* index, int ef_search);

/// The map size at which an IVF `index` is trained next, given the size at its last
/// training (0: never): 40 entries per list first, then each time the map has grown 4 times;
/// 0 for other kinds.
std::size_t ivf_train_size(const faiss::Index* index, std::size_t trained_size);

/// A new IVF index of `config` trained on rows [0, count) of `rows` and holding them (ids 0
/// .. count - 1): k-means on a seeded choice of at most 64 rows per list (the same rows for
/// the same count, so a replay repeats), then the rows added in the store's runs. Runs in
/// the calling thread on its OpenMP threads; reads only rows below rows.published().
std::unique_ptr<faiss::Index> train_ivf(const MapIndexConfig& config, const RowStore& rows,
                                        std::size_t count);

/// Reserves each inverted list of an IVF `index` (nothing for other kinds) for 8 times the
/// entries it holds: beyond the map's next training (at 4 times), so that no add() copies a
/// list that grows (a list is one vector: 10 MB for a place a hundred times revisited).
/// The reserve is address space; its pages are only made resident when written.
void reserve_list_growth(faiss::Index* index);

/// Bytes the index holds beyond the float rows of flat_storage() (HNSW links and levels, an
/// IVF's lists and centroids, another index's own codes).
std::size_t index_bytes(const faiss::Index* index);

/// The saved index at `path`, when there is one of the kind `fresh` is and over exactly
/// `descriptors` ([n, d] row-major); nullptr when there is none, it is of another kind (the
/// map's factory changed: rebuilt) or an IVF not yet trained. Throws lidarpr::Error naming
/// the file when it is damaged (an HNSW graph or IVF list out of bounds) or holds other
/// descriptors. A Flat `fresh` has none (the bank's descriptors are its copy).
std::unique_ptr<faiss::Index> read_saved_index(const std::filesystem::path& path,
                                               const faiss::Index& fresh, const float* descriptors,
                                               std::size_t n);

/// Writes `index` to `path` (faiss::write_index); a failure (a full disk) is lidarpr::Error.
void write_saved_index(const faiss::Index& index, const std::filesystem::path& path);

}  // namespace lidarpr::recognition
