// PlaceMap::search_gated against the exhaustive references: the policy's gates applied to
// every entry as PlaceRecognizer applied them (a mask, searched by PlaceMap::search), and a
// brute force over that mask. Flat must give the same ids and distances; HNSW must never
// return an entry the gates exclude; an IVF probing every list must be exact. A saved HNSW
// or IVF index is read back, not rebuilt, and a damaged or foreign one is refused.
#include <faiss/IndexIVF.h>
#include <faiss/index_io.h>
#include <faiss/invlists/InvertedLists.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <vector>

#include "bank/bank.h"
#include "core/rng.h"
#include "recognition/map_index.h"
#include "recognition/place_map.h"
#include "recognition/row_store.h"
#include "support/error_matchers.h"
#include "support/random_vectors.h"
#include "support/test_support.h"

namespace lidarpr::recognition {
namespace {

namespace fs = std::filesystem;
using lidarpr::testing::message_of;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

constexpr std::size_t kDimension = 16;

DescriberIdentity identity() {
  DescriberIdentity id;
  id.name = "synthetic";
  id.dimension = kDimension;
  return id;
}

std::vector<float> unit_vector(Rng& rng) {
  return lidarpr::testing::random_unit_vector(rng, kDimension);
}

/// `n` entries 0.1 s and 1 m apart around a 500 m square loop (laps), every 7th without a
/// pose estimate, every 50th a copy of the descriptor before (ties to break by id), and a
/// run of equal timestamps.
PlaceMap make_map(const MapIndexConfig& index, std::size_t n) {
  PlaceMap map(identity(), index);
  Rng rng(5);
  std::vector<float> previous;
  double travelled = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<float> d = i % 50 == 1 ? previous : unit_vector(rng);
    MapEntry e;
    e.frame_id = static_cast<std::int64_t>(i);
    e.timestamp_s = i >= 100 && i < 110 ? 10.0 : 0.1 * static_cast<double>(i);
    if (i % 7 != 3) {
      const double s = std::fmod(static_cast<double>(i), 500.0);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(s < 250 ? s : 250, s < 250 ? 0 : s - 250, 0.5);
      e.T_world_sensor = pose;
    }
    travelled += 1.0;
    e.travelled_m = travelled;
    map.add(d.data(), e);
    previous = d;
  }
  return map;
}

/// The same with an IVF trained inside add(), so that what follows sees it trained.
PlaceMap make_map(const std::string& factory, std::size_t n) {
  return make_map(MapIndexConfig{factory, /*background_training=*/false}, n);
}

/// The gates applied to every entry, as PlaceRecognizer::query_locked did.
std::vector<std::uint8_t> naive_mask(const PlaceMap& map, const MapGates& g) {
  std::vector<std::uint8_t> mask(map.size(), 0);
  for (std::size_t i = 0; i < map.size() && i < g.end_id; ++i) {
    const MapEntry& e = map.entry(static_cast<std::int64_t>(i));
    if (e.timestamp_s > g.latest_s) continue;
    if (e.timestamp_s < g.earliest_s) continue;
    if (g.radius) {
      if (!e.T_world_sensor) continue;
      const double radius =
          g.radius->radius_m + g.radius->drift_per_m * (g.radius->travelled_m - e.travelled_m);
      const double distance = (g.radius->centre_world - e.T_world_sensor->translation()).norm();
      if (distance > radius) continue;
    }
    mask[i] = 1;
  }
  return mask;
}

/// Brute force over the mask, nearest first, ties by id (distances in double).
std::vector<std::int64_t> brute_force(const PlaceMap& map, const float* query, std::size_t k,
                                      const std::vector<std::uint8_t>& mask) {
  std::vector<std::pair<double, std::int64_t>> all;
  for (std::size_t i = 0; i < map.size(); ++i) {
    if (mask[i] == 0) continue;
    const float* row = map.descriptor(static_cast<std::int64_t>(i));
    double d = 0;
    for (std::size_t j = 0; j < kDimension; ++j) d += (query[j] - row[j]) * (query[j] - row[j]);
    all.emplace_back(d, static_cast<std::int64_t>(i));
  }
  std::sort(all.begin(), all.end());
  std::vector<std::int64_t> ids;
  for (std::size_t r = 0; r < std::min(k, all.size()); ++r) ids.push_back(all[r].second);
  return ids;
}

RadiusGate radius_gate(double x, double y, double radius_m, double drift_per_m = 0,
                       double travelled_m = 20001) {
  return {Eigen::Vector3d(x, y, 0), radius_m, drift_per_m, travelled_m};
}

/// Gates from every regime: none, time only (large ranges), last entries, radius gates
/// keeping a few, thousands, or (with drift) most entries, and ones keeping nothing.
std::vector<MapGates> gate_cases() {
  std::vector<MapGates> cases(12);
  cases[1].latest_s = 1970.0;
  cases[2].latest_s = 1500.05;
  cases[2].earliest_s = 300.0;
  cases[3].end_id = 15000;
  cases[3].latest_s = 10.0;  // the run of equal timestamps
  cases[4].latest_s = 1970.0;
  cases[4].radius = radius_gate(120.3, 0.4, 10);
  cases[5].latest_s = 1970.0;
  cases[5].radius = radius_gate(250, 100, 60);  // about 120 of every 500 entries
  cases[6].latest_s = 1970.0;
  cases[6].radius = radius_gate(30, 0, 5, 0.02);  // grows to 400 m for the first entries
  cases[7].radius = radius_gate(1e7, 1e7, 10);    // far from every entry
  cases[8].latest_s = -1;                         // before every entry
  cases[9].end_id = 0;
  cases[10].radius = radius_gate(0, 0, 1e9);  // wider than the map: every cell visited
  cases[11].latest_s = 1970.0;
  cases[11].radius = radius_gate(120, 0, 10);
  cases[11].radius->centre_world.z() = 0.5;
  return cases;
}

constexpr std::size_t kEntries = 20000;

TEST(PlaceMapSearch, FlatWithGatesGivesTheExhaustiveResultsExactly) {
  const PlaceMap map = make_map("Flat", kEntries);
  Rng rng(9);
  for (const MapGates& gates : gate_cases()) {
    const auto mask = naive_mask(map, gates);
    std::vector<std::int64_t> expected_ids;
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (mask[i] != 0) expected_ids.push_back(static_cast<std::int64_t>(i));
    }
    EXPECT_EQ(map.eligible_ids(gates), expected_ids);
    for (int q = 0; q < 8; ++q) {
      // Half the queries are stored descriptors (distance 0, and a tie with the copies).
      const std::vector<float> query =
          q % 2 == 0 ? unit_vector(rng)
                     : std::vector<float>(map.descriptor(1 + 50 * q),
                                          map.descriptor(1 + 50 * q) + kDimension);
      for (const std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{120}}) {
        const auto gated = map.search_gated(query.data(), k, gates);
        const auto exhaustive = map.search(query.data(), k, mask);
        ASSERT_EQ(gated.size(), exhaustive.size());
        ASSERT_EQ(gated.size(), std::min(k, expected_ids.size()));
        for (std::size_t r = 0; r < gated.size(); ++r) {
          EXPECT_EQ(gated[r].id, exhaustive[r].id) << "rank " << r << ", k " << k;
          EXPECT_EQ(gated[r].distance, exhaustive[r].distance);
        }
        std::vector<std::int64_t> ids;
        for (const auto& n : gated) ids.push_back(n.id);
        EXPECT_EQ(ids, brute_force(map, query.data(), k, mask)) << "k " << k;
      }
    }
  }
}

TEST(PlaceMapSearch, TiesAreBrokenById) {
  const PlaceMap map = make_map("Flat", kEntries);
  MapGates gates;
  gates.latest_s = 1970.0;
  const std::vector<float> query(map.descriptor(50 * 7), map.descriptor(50 * 7) + kDimension);
  const auto found = map.search_gated(query.data(), 2, gates);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].id, 350);  // entry 351 is its copy: the same distance, 0
  EXPECT_EQ(found[1].id, 351);
  EXPECT_EQ(found[0].distance, found[1].distance);
}

TEST(PlaceMapSearch, HnswNeverReturnsAnIneligibleEntry) {
  PlaceMap map = make_map("HNSW32", kEntries);
  Rng rng(13);
  std::size_t queries = 0, same_first = 0;
  for (const MapGates& gates : gate_cases()) {
    const auto mask = naive_mask(map, gates);
    const auto eligible = static_cast<std::size_t>(std::count(mask.begin(), mask.end(), 1));
    for (int q = 0; q < 8; ++q) {
      const auto query = unit_vector(rng);
      for (const int ef : {1, 64}) {
        map.set_ef_search(ef);
        const auto found = map.search_gated(query.data(), 5, gates);
        ASSERT_EQ(found.size(), std::min<std::size_t>(5, eligible));
        for (std::size_t r = 0; r < found.size(); ++r) {
          EXPECT_EQ(mask[static_cast<std::size_t>(found[r].id)], 1) << "id " << found[r].id;
          if (r > 0) {
            EXPECT_LE(found[r - 1].distance, found[r].distance);
          }
        }
        if (ef == 64 && !found.empty()) {
          ++queries;
          same_first += found[0].id == brute_force(map, query.data(), 1, mask)[0] ? 1 : 0;
        }
      }
    }
  }
  EXPECT_GE(static_cast<double>(same_first), 0.9 * static_cast<double>(queries));
}

TEST(PlaceMapSearch, EmptyMapAndZeroK) {
  const PlaceMap empty(identity(), MapIndexConfig{"HNSW32"});
  const auto query = std::vector<float>(kDimension, 0.25f);
  EXPECT_TRUE(empty.search_gated(query.data(), 5, MapGates{}).empty());
  EXPECT_TRUE(empty.eligible_ids(MapGates{}).empty());
  const PlaceMap map = make_map("Flat", 10);
  EXPECT_TRUE(map.search_gated(query.data(), 0, MapGates{}).empty());
  EXPECT_EQ(map.search_gated(query.data(), 50, MapGates{}).size(), 10u);
}

/// 20 random queries give the same ids and distances from both maps (a time gate on).
void expect_identical_searches(const PlaceMap& a, const PlaceMap& b, std::uint64_t seed) {
  Rng rng(seed);
  MapGates gates;
  gates.latest_s = 500.0;
  for (int q = 0; q < 20; ++q) {
    const auto query = unit_vector(rng);
    const auto from_a = a.search_gated(query.data(), 5, gates);
    const auto from_b = b.search_gated(query.data(), 5, gates);
    ASSERT_EQ(from_a.size(), from_b.size());
    for (std::size_t r = 0; r < from_a.size(); ++r) {
      EXPECT_EQ(from_a[r].id, from_b[r].id) << "query " << q << ", rank " << r;
      EXPECT_EQ(from_a[r].distance, from_b[r].distance);
    }
  }
}

TEST(PlaceMapSearch, ASavedHnswIndexIsReadBackAndTheMapStaysABank) {
  TempDir work;
  const PlaceMap map = make_map("HNSW32", 6000);
  const fs::path dir = work / "map";
  map.save(dir);
  ASSERT_TRUE(fs::exists(dir / "map_index.faiss"));
  EXPECT_EQ(bank::read_bank(dir).size(), 6000u);  // index.faiss is still the exact Flat one

  const PlaceMap loaded = PlaceMap::load(dir, identity(), MapIndexConfig{"HNSW32"});
  expect_identical_searches(map, loaded, 17);                  // the same graph, not a rebuilt one
  EXPECT_GT(loaded.memory().index, 6000u * 64 * sizeof(int));  // the graph: >= 64 links each
  // Another factory: the saved index is of another kind and is rebuilt.
  EXPECT_EQ(PlaceMap::load(dir, identity(), MapIndexConfig{"HNSW16"}).size(), 6000u);
  EXPECT_EQ(PlaceMap::load(dir, identity(), MapIndexConfig{"Flat"}).size(), 6000u);
}

TEST(PlaceMapSearch, ADamagedOrForeignSavedIndexIsRefused) {
  TempDir work;
  make_map("HNSW32", 300).save(work / "small");
  make_map("HNSW32", 400).save(work / "map");
  fs::copy_file(work / "small" / "map_index.faiss", work / "map" / "map_index.faiss",
                fs::copy_options::overwrite_existing);
  EXPECT_THAT(message_of([&] { PlaceMap::load(work / "map", identity(), {"HNSW32"}); }),
              HasSubstr("map_index.faiss: indexes 300 entries, but descriptors.npy holds 400"));
  fs::resize_file(work / "map" / "map_index.faiss", 1000);
  EXPECT_THAT(message_of([&] { PlaceMap::load(work / "map", identity(), {"HNSW32"}); }),
              HasSubstr("map_index.faiss: not a FAISS index"));
}

/// The same results up to the order of equal distances: the distances rank by rank, and
/// the ids of every rank whose distance is not the last one's (ties there may keep either).
void expect_same_results(const std::vector<Neighbour>& got, const std::vector<Neighbour>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t r = 0; r < got.size(); ++r) {
    EXPECT_EQ(got[r].distance, want[r].distance) << "rank " << r;
    if (got[r].distance != want.back().distance) {
      EXPECT_EQ(got[r].id, want[r].id) << "rank " << r;
    }
  }
}

TEST(PlaceMapSearch, AnIvfTrainsItselfAsTheMapGrows) {
  PlaceMap map(identity(), MapIndexConfig{"IVF64,Flat"});
  EXPECT_EQ(map.train_size(), 64u * 40);  // 40 entries per list
  EXPECT_EQ(map.memory().index, 0u);
  PlaceMap grown = make_map("IVF64,Flat", 2559);
  EXPECT_EQ(grown.train_size(), 2560u);
  EXPECT_EQ(grown.memory().index, 0u);  // searched exactly until then
  const auto d = std::vector<float>(kDimension, 0.25f);
  MapEntry e;
  e.timestamp_s = 1e6;
  grown.add(d.data(), e);
  EXPECT_EQ(grown.train_size(), 4u * 2560);  // trained again when 4 times larger
  // The lists hold every entry (codes and ids) and the centroids.
  EXPECT_EQ(grown.memory().index, 2560u * (kDimension * 4 + 8) + 64u * kDimension * 4);
}

// Probing every list makes an IVF exact: the results of the Flat map, before its training
// (searched exhaustively), after one and after a second.
TEST(PlaceMapSearch, AnIvfProbingEveryListGivesTheFlatResults) {
  for (const std::size_t n : {std::size_t{2000}, std::size_t{3000}, kEntries}) {
    const PlaceMap flat = make_map("Flat", n);
    PlaceMap ivf = make_map("IVF64,Flat", n);
    ivf.set_nprobe(64);
    Rng rng(21);
    for (const MapGates& gates : gate_cases()) {
      const auto mask = naive_mask(flat, gates);
      for (int q = 0; q < 4; ++q) {
        const auto query = unit_vector(rng);
        for (const std::size_t k : {std::size_t{1}, std::size_t{5}}) {
          const auto got = ivf.search_gated(query.data(), k, gates);
          for (const auto& found : got) {
            EXPECT_EQ(mask[static_cast<std::size_t>(found.id)], 1) << "id " << found.id;
          }
          expect_same_results(got, flat.search_gated(query.data(), k, gates));
        }
      }
    }
  }
}

TEST(PlaceMapSearch, ASavedIvfIsReadBackAndAForeignOneRefused) {
  TempDir work;
  PlaceMap map = make_map("IVF64,Flat", 6000);
  map.save(work / "map");
  ASSERT_TRUE(fs::exists(work / "map" / "map_index.faiss"));
  PlaceMap loaded = PlaceMap::load(work / "map", identity(), MapIndexConfig{"IVF64,Flat"});
  EXPECT_EQ(loaded.train_size(), 4u * 6000);   // the saved index, trained on all 6000
  expect_identical_searches(map, loaded, 23);  // the same lists at the default nprobe 16
  Rng rng(29);
  // A small map is saved before its training and loads as one.
  make_map("IVF64,Flat", 500).save(work / "small");
  EXPECT_EQ(PlaceMap::load(work / "small", identity(), {"IVF64,Flat"}).size(), 500u);
  // Lists of another map of as many entries: refused, naming the file.
  PlaceMap other(identity(), MapIndexConfig{"IVF64,Flat", false});
  for (std::size_t i = 0; i < 6000; ++i) {
    MapEntry e;
    e.timestamp_s = static_cast<double>(i);
    other.add(unit_vector(rng).data(), e);
  }
  other.save(work / "other");
  fs::copy_file(work / "other" / "map_index.faiss", work / "map" / "map_index.faiss",
                fs::copy_options::overwrite_existing);
  EXPECT_THAT(message_of([&] { PlaceMap::load(work / "map", identity(), {"IVF64,Flat"}); }),
              HasSubstr("map_index.faiss: holds other descriptors than descriptors.npy"));
  // Another number of lists: of another kind, so rebuilt (and trained) from the map.
  EXPECT_EQ(PlaceMap::load(work / "map", identity(), {"IVF32,Flat"}).train_size(), 4u * 6000);
}

// A training in the background makes the index a training inside add() makes (the same
// seeded sample of the same snapshot, the same lists), while the map goes on: entries added
// meanwhile reach the trained index (carried over), and searches before the swap go to the
// old index, which holds every entry (before the first training: searched exactly).
TEST(PlaceMapSearch, ABackgroundTrainingGivesTheIndexOfATrainingInsideAdd) {
  constexpr std::size_t kMapped = 12000;  // trainings at 2560 and 10240 entries
  const PlaceMap blocking = make_map("IVF64,Flat", kMapped);
  PlaceMap background = make_map(MapIndexConfig{"IVF64,Flat", true}, kMapped);
  const PlaceMap flat = make_map("Flat", kMapped);
  // Before the swap, or after it: with every list probed, the results of the Flat map.
  background.set_nprobe(64);
  Rng rng(31);
  for (int q = 0; q < 10; ++q) {
    const auto query = unit_vector(rng);
    expect_same_results(background.search_gated(query.data(), 5, {}),
                        flat.search_gated(query.data(), 5, {}));
  }
  background.finish_training();
  EXPECT_FALSE(background.training());
  background.set_nprobe(PlaceMap::kDefaultNprobe);
  EXPECT_EQ(background.train_size(), blocking.train_size());
  EXPECT_EQ(background.train_size(), 4u * 10240);
  EXPECT_EQ(background.memory().index, blocking.memory().index);
  expect_identical_searches(background, blocking, 37);  // the same lists at nprobe 16
}

// train_ivf fills the trained IVF with rows 0 .. n-1, each in one list once with its own
// codes, and reserves every list for 8 times its entries (no list copied before the map has
// grown past its next training).
TEST(PlaceMapSearch, TrainIvfHoldsEveryRowOnceAndReservesItsLists) {
  constexpr std::size_t kRows = 3000;
  RowStore rows(kDimension);
  Rng rng(43);
  for (std::size_t i = 0; i < kRows; ++i) rows.append(unit_vector(rng).data());
  const auto index = train_ivf(MapIndexConfig{"IVF64,Flat"}, rows, kRows);
  auto* ivf = dynamic_cast<faiss::IndexIVF*>(index.get());
  ASSERT_NE(ivf, nullptr);
  EXPECT_EQ(static_cast<std::size_t>(index->ntotal), kRows);
  auto* lists = dynamic_cast<faiss::ArrayInvertedLists*>(ivf->invlists);
  ASSERT_NE(lists, nullptr);
  std::vector<int> seen(kRows, 0);
  for (std::size_t list = 0; list < lists->nlist; ++list) {
    EXPECT_GE(lists->ids[list].capacity(), 8 * lists->ids[list].size()) << "list " << list;
    EXPECT_GE(lists->codes[list].capacity(), 8 * lists->codes[list].size()) << "list " << list;
    for (std::size_t j = 0; j < lists->ids[list].size(); ++j) {
      const auto id = static_cast<std::size_t>(lists->ids[list][j]);
      ASSERT_LT(id, kRows);
      ++seen[id];
      EXPECT_EQ(std::memcmp(lists->codes[list].data() + j * lists->code_size, rows.row(id),
                            kDimension * sizeof(float)),
                0);
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(kRows));
}

// A map saved while its training runs is consistent: it holds every entry once, and its
// index (the old one, which every entry reached) is read back or, not trained yet, trained
// by load: probing every list, the results of the Flat map.
TEST(PlaceMapSearch, AMapSavedDuringATrainingIsConsistent) {
  TempDir work;
  constexpr std::size_t kMapped = 10240;  // the second training starts at the last add
  PlaceMap map = make_map(MapIndexConfig{"IVF64,Flat", true}, kMapped);
  map.save(work / "map");
  PlaceMap loaded = PlaceMap::load(work / "map", identity(), MapIndexConfig{"IVF64,Flat"});
  ASSERT_EQ(loaded.size(), kMapped);
  for (const std::int64_t id : {0, 5119, 10239}) {
    EXPECT_TRUE(
        std::equal(map.descriptor(id), map.descriptor(id) + kDimension, loaded.descriptor(id)));
  }
  EXPECT_FALSE(loaded.training());  // load trains, when it must, before it returns
  EXPECT_EQ(loaded.train_size(), 4u * kMapped);
  loaded.set_nprobe(64);
  const PlaceMap flat = make_map("Flat", kMapped);
  Rng rng(41);
  for (int q = 0; q < 10; ++q) {
    const auto query = unit_vector(rng);
    expect_same_results(loaded.search_gated(query.data(), 5, {}),
                        flat.search_gated(query.data(), 5, {}));
  }
}

// Inverted lists that name an entry the map does not have (a damaged or hostile file) are
// refused on load, before a search could return that entry.
TEST(PlaceMapSearch, AnIvfWhoseListsNameAMissingEntryIsRefused) {
  TempDir work;
  make_map("IVF64,Flat", 3000).save(work / "map");
  const fs::path file = work / "map" / "map_index.faiss";
  std::unique_ptr<faiss::Index> index(faiss::read_index(file.c_str()));
  auto* ivf = dynamic_cast<faiss::IndexIVF*>(index.get());
  ASSERT_NE(ivf, nullptr);
  auto* lists = dynamic_cast<faiss::ArrayInvertedLists*>(ivf->invlists);
  ASSERT_NE(lists, nullptr);
  std::size_t list = 0;
  while (lists->ids[list].empty()) ++list;
  lists->ids[list][0] = 3005;
  faiss::write_index(index.get(), file.c_str());
  EXPECT_THAT(message_of([&] { PlaceMap::load(work / "map", identity(), {"IVF64,Flat"}); }),
              HasSubstr(fmt::format(
                  "map_index.faiss: list {} holds entry 3005 (of 3000, each once)", list)));
}

TEST(PlaceMapSearch, AnIndexThatNeedsTrainingOtherThanAnIvfIsRefused) {
  EXPECT_THAT(message_of([] { PlaceMap(identity(), MapIndexConfig{"PQ4"}); }),
              HasSubstr("loop.index.factory 'PQ4' needs training"));
  EXPECT_THAT(message_of([] { PlaceMap(identity(), MapIndexConfig{"IVF64,Flat"}).set_nprobe(0); }),
              HasSubstr("IVF nprobe 0: expected >= 1"));
}

TEST(PlaceMapSearch, ANonMonotonicTimestampIsABug) {
  PlaceMap map(identity());
  const auto d = std::vector<float>(kDimension, 0.25f);
  MapEntry e;
  e.timestamp_s = 2;
  map.add(d.data(), e);
  e.timestamp_s = 1;
  EXPECT_ANY_THROW(map.add(d.data(), e));
}

}  // namespace
}  // namespace lidarpr::recognition
