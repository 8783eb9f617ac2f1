// Evaluation time and peak memory for a 30k-frame map with synthetic descriptors
// (docs/benchmarks.md (section eval)). Peak memory is the process's maximum resident set, so run
// one case per process:
//   build/benchmarks/eval_bench --benchmark_filter='Eval/1536/0$'
// Arguments: descriptor dimension D, regime (0 intra, 1 inter, 2 time window, 3 map).

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>

#include "core/rng.h"
#include "eval/evaluate.h"

namespace {

using namespace lidarpr;

constexpr std::size_t kFrames = 30000;

/// A 30k-frame drive at 10 Hz along a 3 km loop driven 1.5 times, so a third of the
/// frames revisit; descriptors are uniform noise, L2-normalised (the cost does not depend
/// on their content).
bank::DescriptorBank synthetic_bank(std::size_t dim) {
  bank::DescriptorBank bank;
  bank.descriptors = bank::DescriptorMatrix(kFrames, dim);
  Rng rng = Rng(1024).derive("eval.bench");
  for (float& v : bank.descriptors.values) {
    v = static_cast<float>(rng.next_u64() >> 40) * (1.0f / 16777216.0f) - 0.5f;
  }
  const double radius = 3000.0 / (2.0 * M_PI);
  for (std::size_t i = 0; i < kFrames; ++i) {
    const double angle = 2.0 * M_PI * 1.5 * double(i) / double(kFrames);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), 0.0);
    bank.poses.push_back(T);
    bank.timestamps.push_back(0.1 * double(i));
    bank.frame_ids.push_back(static_cast<std::int64_t>(i));
  }
  bank.meta.sequence = "bench";
  return bank;
}

double peak_rss_gib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB
}

void Eval(benchmark::State& state) {
  const auto dim = static_cast<std::size_t>(state.range(0));
  const auto regime = static_cast<eval::Regime>(state.range(1));
  bank::DescriptorBank bank = synthetic_bank(dim);
  eval::EvalConfig config;
  config.regime = regime;
  config.plots = false;
  config.intra.split_fraction = 0.5;  // database 15k, queries 15k
  config.time_window.gap_s = 30.0;    // every older frame beyond 30 s
  config.time_window.length_s = 0.0;
  config.map.exclude_seconds = 30.0;
  eval::EvaluationResult result;
  for (auto _ : state) {
    result = eval::evaluate(bank, regime == eval::Regime::kInter ? &bank : nullptr, config);
    benchmark::DoNotOptimize(result.metrics.recall_at.data());
  }
  state.counters["queries"] = double(result.metrics.queries);
  state.counters["mean_db"] = result.mean_database_size;
  state.counters["peak_rss_GiB"] = peak_rss_gib();
  state.counters["bank_GiB"] = double(bank.descriptors.values.size() * 4) / (1 << 30);
  state.SetLabel(eval::regime_name(regime));
}

BENCHMARK(Eval)
    ->ArgsProduct({{1536, 24576}, {0, 1, 2, 3}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
