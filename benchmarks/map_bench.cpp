// A map of a million places (docs/benchmarks.md, section loop): PlaceMap::search_gated, one
// query at a time, Flat (exact) against HNSW32, at 10k, 100k and 1M entries, with the loop
// policy's gates on; PlaceMap::save / load; the map's memory per place.
//
// The synthetic drive: 10 Hz, one entry per metre around a 10 km loop driven again and
// again (1, 10 and 100 laps). Descriptors are D = 128 (the tiny backbone's mean+std head,
// the one of configs/loop_benchmark.yaml), L2-normalised: each place of the loop has a base
// descriptor (a random walk on the sphere along the loop, correlation 0.9 per metre) and each
// visit adds appearance noise of norm 0.5, so a map holds 1-100 noisy copies of every
// place. A query is a new visit of a random place (fresh noise of the same norm, 1 m beside
// the loop), 10 s after the last entry.
//
// Gates (the third argument): 0 = temporal exclusion only (30 s: the query has no pose
// estimate, so no radius gate; the last 200 entries excluded), 1 = also the radius gate of
// the default policy (10 m, no drift: about 20 entries per lap), 2 = a radius gate with drift
// (10 m + 0.001 m/m travelled: about 1 km around the query for the first lap).
//
// Indexes: Flat, HNSW32 (efSearch the third argument), IVF1024,Flat (nprobe the third).
// Counters: p50 / p95 per query [ms] (gates included), recall@1 against the exact search of
// the same gates (the gates applied to every entry, as PlaceRecognizer::query_locked did
// before, then PlaceMap::search over that mask), mean eligible entries, mask_ms (that walk of
// every entry alone, mean). Built maps are cached in $LIDARPR_MAP_BENCH_CACHE (default
// /tmp/lidarpr-map-bench) and loaded from there on later runs (a 1M HNSW32 takes minutes to
// build); build_s is only reported by the run that built the map (Flat: entry by entry;
// HNSW32: PlaceMap::load of the Flat map's folder, one batch on both cores).
//
//   nice -n 19 build/benchmarks/map_bench --benchmark_filter='MapSearch.*/10000/'
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/memory.h"
#include "core/rng.h"
#include "recognition/place_map.h"

namespace {

namespace rec = lidarpr::recognition;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kDimension = 128;
constexpr std::size_t kLoopPlaces = 10000;  // 10 km at one entry per metre
constexpr double kLoopRadius_m = 10000.0 / (2 * M_PI);
constexpr double kVisitNoise = 0.5;  // norm of the appearance change between visits
constexpr double kPlaceCorrelation = 0.9;
constexpr double kExcludeRecent_s = 30.0;
constexpr double kQueryDelay_s = 10.0;
constexpr int kQueries = 200;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, index == 0 ? 0 : index - 1)];
}

rec::DescriberIdentity identity() {
  rec::DescriberIdentity id;
  id.name = "synthetic-mean_std";
  id.dimension = kDimension;
  return id;
}

void normalise(std::vector<float>& v) {
  double norm = 0;
  for (const float x : v) norm += static_cast<double>(x) * x;
  for (auto& x : v) x = static_cast<float>(x / std::sqrt(norm));
}

/// The base descriptor of every place of the loop: a random walk on the unit sphere.
const std::vector<std::vector<float>>& places() {
  static const std::vector<std::vector<float>> out = [] {
    lidarpr::Rng rng = lidarpr::Rng(1024).derive("map_bench.places");
    std::vector<std::vector<float>> p(kLoopPlaces, std::vector<float>(kDimension));
    const double step = std::sqrt(1 - kPlaceCorrelation * kPlaceCorrelation);
    for (auto& x : p[0]) x = static_cast<float>(rng.normal());
    normalise(p[0]);
    for (std::size_t s = 1; s < kLoopPlaces; ++s) {
      for (std::size_t j = 0; j < kDimension; ++j) {
        p[s][j] = static_cast<float>(kPlaceCorrelation * p[s - 1][j] +
                                     step / std::sqrt(double(kDimension)) * rng.normal());
      }
      normalise(p[s]);
    }
    return p;
  }();
  return out;
}

/// A visit of place s: its base descriptor plus appearance noise of norm about kVisitNoise.
std::vector<float> visit(std::size_t s, lidarpr::Rng& rng) {
  std::vector<float> v = places()[s % kLoopPlaces];
  const double sigma = kVisitNoise / std::sqrt(double(kDimension));
  for (auto& x : v) x = static_cast<float>(x + sigma * rng.normal());
  normalise(v);
  return v;
}

Eigen::Vector3d position(double s, double lateral_m = 0) {
  const double angle = 2 * M_PI * s / static_cast<double>(kLoopPlaces);
  const double r = kLoopRadius_m + lateral_m;
  return {r * std::cos(angle), r * std::sin(angle), 0.0};
}

struct BuiltMap {
  std::unique_ptr<rec::PlaceMap> map;
  double build_s = std::nan("");  // NaN: loaded from the cache
};

fs::path cache_dir() {
  const char* env = std::getenv("LIDARPR_MAP_BENCH_CACHE");
  return env != nullptr ? fs::path(env) : fs::path("/tmp/lidarpr-map-bench");
}

/// The map of `entries` entries, built once per process by adding entry after entry (as a
/// robot does), or loaded from the cache.
BuiltMap& map_of(std::size_t entries, const std::string& factory) {
  static std::map<std::string, BuiltMap> maps;
  const std::string name = fmt::format("{}_{}_D{}", entries, factory, kDimension);
  BuiltMap& slot = maps[name];
  if (slot.map) return slot;
  const fs::path cached = cache_dir() / name;
  if (fs::exists(cached / "meta.json")) {
    slot.map = std::make_unique<rec::PlaceMap>(
        rec::PlaceMap::load(cached, identity(), rec::MapIndexConfig{factory}));
    return slot;
  }
  if (factory != "Flat") {
    // FAISS 1.7.3 adds one vector to an HNSW in O(entries) (a lock and a visited flag per
    // entry are made for every add call), so a 1M map is not grown entry by entry here: the
    // Flat map's folder is loaded with this factory, which builds the graph in one call on
    // every core (an IVF: trained on every entry, then filled).
    map_of(entries, "Flat");
    const auto start = Clock::now();
    slot.map = std::make_unique<rec::PlaceMap>(
        rec::PlaceMap::load(cache_dir() / fmt::format("{}_Flat_D{}", entries, kDimension),
                            identity(), rec::MapIndexConfig{factory}));
    slot.build_s = seconds_since(start);
    slot.map->save(cached);
    return slot;
  }
  slot.map = std::make_unique<rec::PlaceMap>(identity(), rec::MapIndexConfig{factory});
  lidarpr::Rng rng = lidarpr::Rng(1024).derive("map_bench.visits");
  const auto start = Clock::now();
  for (std::size_t i = 0; i < entries; ++i) {
    rec::MapEntry e;
    e.frame_id = static_cast<std::int64_t>(i);
    e.timestamp_s = 0.1 * static_cast<double>(i);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = position(static_cast<double>(i));
    e.T_world_sensor = pose;
    e.travelled_m = static_cast<double>(i);  // one metre per entry
    const auto d = visit(i, rng);
    slot.map->add(d.data(), e);
  }
  slot.build_s = seconds_since(start);
  fs::create_directories(cache_dir());
  slot.map->save(cached);
  return slot;
}

struct Query {
  std::vector<float> descriptor;
  rec::MapGates gates;
};

std::vector<Query> queries_of(std::size_t entries, int gates) {
  lidarpr::Rng rng = lidarpr::Rng(1024).derive(fmt::format("map_bench.queries.{}", entries));
  const double now_s = 0.1 * static_cast<double>(entries - 1) + kQueryDelay_s;
  std::vector<Query> out;
  for (int q = 0; q < kQueries; ++q) {
    const std::size_t s = rng.uniform_index(kLoopPlaces);
    Query query;
    query.descriptor = visit(s, rng);
    query.gates.latest_s = now_s - kExcludeRecent_s;
    if (gates > 0) {
      rec::RadiusGate radius;
      radius.centre_world = position(static_cast<double>(s), 1.0);
      radius.radius_m = 10.0;
      radius.drift_per_m = gates == 2 ? 0.001 : 0.0;
      radius.travelled_m = static_cast<double>(entries) + 100.0;
      query.gates.radius = radius;
    }
    out.push_back(std::move(query));
  }
  return out;
}

/// The gates applied to every entry, as PlaceRecognizer::query_locked did before it passed
/// them to PlaceMap::search_gated.
std::vector<std::uint8_t> mask_of(const rec::PlaceMap& map, const rec::MapGates& g) {
  std::vector<std::uint8_t> mask(map.size(), 0);
  for (std::size_t i = 0; i < map.size() && i < g.end_id; ++i) {
    const rec::MapEntry& e = map.entry(static_cast<std::int64_t>(i));
    if (e.timestamp_s > g.latest_s || e.timestamp_s < g.earliest_s) continue;
    if (g.radius) {
      if (!e.T_world_sensor) continue;
      const double radius =
          g.radius->radius_m + g.radius->drift_per_m * (g.radius->travelled_m - e.travelled_m);
      if ((g.radius->centre_world - e.T_world_sensor->translation()).norm() > radius) continue;
    }
    mask[i] = 1;
  }
  return mask;
}

struct Reference {
  std::vector<std::int64_t> nearest;  // exact top-1 per query
  double mask_ms = 0;                 // mean time of the walk over every entry
  double eligible = 0;                // mean eligible entries
};

/// The exact answers of the queries, over the Flat map, through the mask of every entry.
const Reference& reference_of(std::size_t entries, int gates) {
  static std::map<std::pair<std::size_t, int>, Reference> cache;
  auto [it, inserted] = cache.try_emplace({entries, gates});
  if (!inserted) return it->second;
  const rec::PlaceMap& flat = *map_of(entries, "Flat").map;
  for (const Query& q : queries_of(entries, gates)) {
    const auto start = Clock::now();
    const auto mask = mask_of(flat, q.gates);
    it->second.mask_ms += 1e3 * seconds_since(start) / kQueries;
    it->second.eligible += static_cast<double>(std::count(mask.begin(), mask.end(), 1)) / kQueries;
    const auto found = flat.search(q.descriptor.data(), 1, mask);
    it->second.nearest.push_back(found.empty() ? -1 : found[0].id);
  }
  return it->second;
}

/// `depth`: efSearch for HNSW, nprobe for IVF, 0 for the map's default.
void map_search(benchmark::State& state, const std::string& factory, int depth) {
  const auto entries = static_cast<std::size_t>(state.range(0));
  const int gates = static_cast<int>(state.range(1));
  BuiltMap& built = map_of(entries, factory);
  rec::PlaceMap& map = *built.map;
  const bool ivf = factory.rfind("IVF", 0) == 0;
  if (depth > 0) ivf ? map.set_nprobe(depth) : map.set_ef_search(depth);
  const auto queries = queries_of(entries, gates);
  const Reference& reference = reference_of(entries, gates);
  std::vector<double> ms;
  std::size_t hits = 0;
  std::size_t q = 0;
  for (auto _ : state) {
    const Query& query = queries[q % queries.size()];
    const auto start = Clock::now();
    const auto found = map.search_gated(query.descriptor.data(), 5, query.gates);
    ms.push_back(1e3 * seconds_since(start));
    benchmark::DoNotOptimize(found.data());
    const std::int64_t first = found.empty() ? -1 : found[0].id;
    if (first == reference.nearest[q % queries.size()]) ++hits;
    ++q;
  }
  state.counters["p50_ms"] = percentile(ms, 0.5);
  state.counters["p95_ms"] = percentile(ms, 0.95);
  state.counters["recall_at_1"] = static_cast<double>(hits) / static_cast<double>(q);
  state.counters["eligible"] = reference.eligible;
  state.counters["mask_ms"] = reference.mask_ms;
  if (!std::isnan(built.build_s)) state.counters["build_s"] = built.build_s;
  const char* names[] = {"exclusion 30 s", "exclusion + radius 10 m",
                         "exclusion + radius 10 m + 0.001 m/m"};
  state.SetLabel(fmt::format(
      "{}{}, {}", factory,
      depth > 0 ? fmt::format(" {} {}", ivf ? "nprobe" : "efSearch", depth) : "", names[gates]));
}

void BM_MapSearchFlat(benchmark::State& state) {
  map_search(state, "Flat", 0);
}
void BM_MapSearchHnsw(benchmark::State& state) {
  map_search(state, "HNSW32", static_cast<int>(state.range(2)));
}
void BM_MapSearchIvf(benchmark::State& state) {
  map_search(state, "IVF1024,Flat", static_cast<int>(state.range(2)));
}
BENCHMARK(BM_MapSearchFlat)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1, 2}})
    ->Iterations(kQueries)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MapSearchHnsw)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1, 2}, {16, 32, 64, 128, 256, 512, 1024}})
    ->Iterations(kQueries)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_MapSearchIvf)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1, 2}, {4, 8, 16, 32, 64}})
    ->Iterations(kQueries)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// A map grown online, entry after entry as a robot adds them: the total time, a typical
/// add, the p99 and the longest one. Second argument: 0 = Flat, 1 = IVF1024,Flat trained
/// inside add() (loop.index.background_training: false), 2 = the same trained in the
/// background (the default). Third: adds per second (0: as fast as they go; a background
/// training then finds the map grown to 1M before its first k-means is done, so the swaps
/// are measured with the adds paced, 10k a second being 1000 times a 10 Hz sensor's rate).
/// An IVF's recall@1 at the end (200 queries of the search benchmarks' kind, temporal
/// exclusion only, default nprobe) is against the same map probing every list (exact).
void BM_MapGrow(benchmark::State& state) {
  const auto entries = static_cast<std::size_t>(state.range(0));
  const int kind = static_cast<int>(state.range(1));
  const std::string factory = kind == 0 ? "Flat" : "IVF1024,Flat";
  const double rate = static_cast<double>(state.range(2));
  // As every lidarpr front end (the CLI, the Python module, examples/loop_closure): freed
  // buffers stay in the process, so a background training's frees and a list's growth do
  // not take the address space's lock from the adds' page faults again and again.
  lidarpr::retain_freed_memory();
  std::vector<double> ms;
  double total_s = 0;
  double recall = std::nan("");
  for (auto _ : state) {
    rec::PlaceMap map(identity(), rec::MapIndexConfig{factory, kind == 2});
    lidarpr::Rng rng = lidarpr::Rng(1024).derive("map_bench.visits");
    ms.clear();
    ms.reserve(entries);
    const auto start = Clock::now();
    for (std::size_t i = 0; i < entries; ++i) {
      rec::MapEntry e;
      e.frame_id = static_cast<std::int64_t>(i);
      e.timestamp_s = 0.1 * static_cast<double>(i);
      const auto d = visit(i, rng);
      if (rate > 0) {
        std::this_thread::sleep_until(
            start + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(static_cast<double>(i) / rate)));
      }
      const auto added = Clock::now();
      map.add(d.data(), e);
      ms.push_back(1e3 * seconds_since(added));
    }
    total_s = seconds_since(start);
    if (kind != 0) {
      std::size_t hits = 0;
      const auto queries = queries_of(entries, 0);
      for (const Query& q : queries) {
        map.set_nprobe(rec::PlaceMap::kDefaultNprobe);
        const auto found = map.search_gated(q.descriptor.data(), 1, q.gates);
        map.set_nprobe(1024);
        const auto exact = map.search_gated(q.descriptor.data(), 1, q.gates);
        if (!found.empty() && !exact.empty() && found[0].id == exact[0].id) ++hits;
      }
      recall = static_cast<double>(hits) / static_cast<double>(queries.size());
      state.counters["training_at_end"] = map.training() ? 1 : 0;
    }
  }
  state.counters["total_s"] = total_s;
  state.counters["add_p50_ms"] = percentile(ms, 0.5);
  state.counters["add_p99_ms"] = percentile(ms, 0.99);
  state.counters["add_p999_ms"] = percentile(ms, 0.999);
  state.counters["add_max_ms"] = *std::max_element(ms.begin(), ms.end());
  state.counters["adds_over_10ms"] =
      static_cast<double>(std::count_if(ms.begin(), ms.end(), [](double m) { return m > 10; }));
  if (!std::isnan(recall)) state.counters["recall_at_1"] = recall;
  const char* kinds[] = {"Flat", "IVF1024,Flat trained inside add()",
                         "IVF1024,Flat trained in the background"};
  state.SetLabel(fmt::format("{}, {}", kinds[kind],
                             rate > 0 ? fmt::format("{:.0f} adds/s", rate) : "unpaced"));
}
BENCHMARK(BM_MapGrow)
    ->ArgsProduct({{100000, 1000000}, {0, 1, 2}, {0, 10000}})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

/// Save and load of the map (load with the saved HNSW graph, and without it: rebuilt), and
/// its memory per place by part [bytes].
void BM_MapSaveLoad(benchmark::State& state) {
  const auto entries = static_cast<std::size_t>(state.range(0));
  const std::string factory =
      state.range(1) == 0 ? "Flat" : (state.range(1) == 1 ? "HNSW32" : "IVF1024,Flat");
  const rec::PlaceMap& map = *map_of(entries, factory).map;
  const fs::path dir = cache_dir() / fmt::format("saveload_{}_{}", entries, factory);
  double save_s = 0, load_s = 0, rebuild_s = 0;
  std::uintmax_t bytes = 0;
  for (auto _ : state) {
    auto start = Clock::now();
    map.save(dir);
    save_s = seconds_since(start);
    for (const auto& f : fs::directory_iterator(dir)) bytes += f.file_size();
    start = Clock::now();
    const auto loaded = rec::PlaceMap::load(dir, identity(), rec::MapIndexConfig{factory});
    load_s = seconds_since(start);
    benchmark::DoNotOptimize(loaded.size());
    if (factory != "Flat") {
      fs::remove(dir / "map_index.faiss");
      start = Clock::now();
      const auto rebuilt = rec::PlaceMap::load(dir, identity(), rec::MapIndexConfig{factory});
      rebuild_s = seconds_since(start);
    }
  }
  fs::remove_all(dir);
  const auto n = static_cast<double>(entries);
  const rec::MapMemory m = map.memory();
  state.counters["save_s"] = save_s;
  state.counters["load_s"] = load_s;
  if (factory != "Flat") state.counters["load_rebuild_s"] = rebuild_s;
  state.counters["disk_B_per_place"] = static_cast<double>(bytes) / n;
  state.counters["descriptor_B"] = static_cast<double>(m.descriptors) / n;
  state.counters["index_B"] = static_cast<double>(m.index) / n;
  state.counters["entry_B"] = static_cast<double>(m.entries) / n;
  state.counters["grid_B"] = static_cast<double>(m.grid) / n;
  state.counters["total_B"] = static_cast<double>(m.total()) / n;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["peak_rss_GiB"] = static_cast<double>(usage.ru_maxrss) / (1024.0 * 1024.0);
  state.SetLabel(factory);
}
BENCHMARK(BM_MapSaveLoad)
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1, 2}})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
