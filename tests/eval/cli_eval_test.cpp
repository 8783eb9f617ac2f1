// `lidarpr eval --bank` and `lidarpr eval-batch`, driven as a user would.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bank/bank.h"
#include "core/atomic_file.h"
#include "core/checksum.h"
#include "core/npy.h"
#include "eval/eval_fixtures.h"
#include "support/test_support.h"

namespace lidarpr::eval {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

/// The only run folder under root/experiment.
fs::path only_run(const fs::path& root, const std::string& experiment) {
  fs::path found;
  for (const auto& entry : fs::directory_iterator(root / experiment)) found = entry.path();
  return found;
}

TEST(EvalCli, EvaluatesABank) {
  lidarpr::testing::TempDir tmp;
  bank::write_bank(tmp / "bank", testing::make_bank({}));
  const auto config = tmp.write("eval.yaml", fmt::format("experiment: cli\n"
                                                         "output: {{root: {}, progress: off}}\n"
                                                         "eval:\n"
                                                         "  intra:\n"
                                                         "    split: {{synthetic: 200}}\n",
                                                         (tmp / "runs").string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval '{}' --bank '{}'", lidarpr::testing::lidarpr_binary(), config.string(),
                  (tmp / "bank").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("intra synthetic: R@1 "));
  EXPECT_THAT(result.output, HasSubstr("loop_closure: max-F1"));
  const fs::path run = only_run(tmp / "runs", "cli");
  for (const char* name : {"config.yaml", "metrics.json", "matches.csv", "pr_curve.csv",
                           "pr_curve.png", "trajectory.png"}) {
    EXPECT_TRUE(fs::exists(run / name)) << name;
  }
  const auto metrics = nlohmann::json::parse(read_file(run / "metrics.json"));
  EXPECT_EQ(metrics["database_size"], 200);
  EXPECT_EQ(metrics["queries"], 200);
  EXPECT_EQ(metrics["descriptor_dimension"], 16);
  const std::string matches = read_file(run / "matches.csv");
  EXPECT_EQ(std::count(matches.begin(), matches.end(), '\n'), 201);
  EXPECT_THAT(matches, HasSubstr("query_id,match_id,distance,correct"));
}

TEST(EvalCli, ABankWhosePosesAreNotRigidIsRefused) {
  lidarpr::testing::TempDir tmp;
  bank::write_bank(tmp / "bank", testing::make_bank({}));
  // Frame 5's rotation scaled by 1000: distances between poses would mean nothing.
  NpyArray poses = read_npy(tmp / "bank" / "poses.npy");
  std::vector<double> values(poses.data<double>(), poses.data<double>() + poses.element_count());
  for (std::size_t d = 0; d < 3; ++d) values[5 * 16 + d * 5] *= 1000.0;
  write_npy(tmp / "bank" / "poses.npy", values, poses.shape);
  const auto config = tmp.write(
      "eval.yaml", fmt::format("output: {{root: {}, progress: off}}\n", (tmp / "runs").string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval '{}' --bank '{}'", lidarpr::testing::lidarpr_binary(), config.string(),
                  (tmp / "bank").string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("pose 5 (frame 20) is not a rigid T_world_sensor"));
}

/// Rows of a CSV file after its header.
std::vector<std::string> csv_rows(const fs::path& path) {
  std::vector<std::string> rows;
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) rows.push_back(line);
  return rows;
}

TEST(EvalCli, WritesTheGroundTruthThatItsHashNames) {
  lidarpr::testing::TempDir tmp;
  bank::write_bank(tmp / "bank", testing::make_bank({}));
  auto run_eval = [&](const std::string& experiment, const std::string& flags) {
    return lidarpr::testing::run_command(fmt::format(
        "'{}' eval --bank '{}' --set output.root={} --set experiment={} --set eval.plots=false "
        "--set eval.preset=logg3d --set eval.time_window.gap_s=5 {}",
        lidarpr::testing::lidarpr_binary(), (tmp / "bank").string(), (tmp / "runs").string(),
        experiment, flags));
  };
  const auto csv = run_eval("csv", "--write-ground-truth csv");
  ASSERT_EQ(csv.exit_code, 0) << csv.output;
  const fs::path run = only_run(tmp / "runs", "csv");
  const auto metrics = nlohmann::json::parse(read_file(run / "metrics.json"));
  EXPECT_EQ(metrics["preset"], "logg3d");
  EXPECT_EQ(metrics["regime"], "time_window");
  const auto& truth = metrics["ground_truth"];
  EXPECT_EQ(truth["positive_distance_m"], 3.0);
  EXPECT_EQ(truth["negative_distance_m"], 20.0);
  EXPECT_EQ(truth["file"], "ground_truth.csv");
  EXPECT_EQ(metrics["parameters"]["gap_s"], "5");

  // The hash is XXH3-64 of "query_id,database_id\n" per pair: recompute it from the file.
  const auto rows = csv_rows(run / "ground_truth.csv");
  ASSERT_EQ(rows.size(), truth["pairs"].get<std::size_t>());
  EXPECT_GT(rows.size(), 100u);
  std::string canonical;
  for (const std::string& row : rows) canonical += row.substr(0, row.rfind(',')) + "\n";
  EXPECT_EQ(truth["hash"], "xxh3:" + hex64(checksum64(canonical)));
  // Every pair is a revisit within 3 m, of a frame at least 5 s (50 frames) older.
  for (const std::string& row : rows) {
    std::int64_t query = 0, database = 0;
    double metres = 0;
    ASSERT_EQ(std::sscanf(row.c_str(), "%ld,%ld,%lf", &query, &database, &metres), 3) << row;
    EXPECT_LT(metres, 3.0) << row;
    EXPECT_GE((query - database) / 2, 50) << row;  // frame ids are 2 * row + 10
  }

  // The npz holds the same pairs, and the same truth gives the same hash.
  const auto npz = run_eval("npz", "--write-ground-truth npz");
  ASSERT_EQ(npz.exit_code, 0) << npz.output;
  const fs::path npz_run = only_run(tmp / "runs", "npz");
  EXPECT_EQ(nlohmann::json::parse(read_file(npz_run / "metrics.json"))["ground_truth"]["hash"],
            truth["hash"]);
  EXPECT_FALSE(fs::exists(npz_run / "ground_truth.csv"));
  if (!lidarpr::testing::python_has("numpy")) LIDARPR_SKIP() << "no Python numpy";
  const auto script = tmp.write("pairs.py", R"PY(
import sys, numpy
data = numpy.load(sys.argv[1])
for q, d, m in zip(data["query_id"], data["database_id"], data["distance_m"]):
    print("%d,%d,%.4f" % (q, d, m))
)PY");
  const auto printed =
      lidarpr::testing::run_command(lidarpr::testing::python_binary() + " " + script.string() +
                                    " " + (npz_run / "ground_truth.npz").string());
  ASSERT_EQ(printed.exit_code, 0) << printed.output;
  std::string expected;
  for (const std::string& row : rows) expected += row + "\n";
  EXPECT_EQ(printed.output, expected);
}

TEST(EvalCli, UnknownGroundTruthFormatIsAUsageError) {
  lidarpr::testing::TempDir tmp;
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval --bank '{}' --write-ground-truth json",
                  lidarpr::testing::lidarpr_binary(), (tmp / "bank").string()));
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_THAT(result.output, HasSubstr("--write-ground-truth"));
}

TEST(EvalCli, MissingBankIsAUserError) {
  lidarpr::testing::TempDir tmp;
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval --bank '{}' --set output.root={}", lidarpr::testing::lidarpr_binary(),
                  (tmp / "nothing").string(), (tmp / "runs").string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("reading descriptor bank"));
  EXPECT_FALSE(fs::exists(tmp / "runs"));  // no run folder for a failed start
}

TEST(EvalCli, BatchWithAMissingBankFinishesTheOthers) {
  lidarpr::testing::TempDir tmp;
  bank::write_bank(tmp / "bank", testing::make_bank({}));
  const auto config =
      tmp.write("batch.yaml", fmt::format("experiment: batch\n"
                                          "output: {{root: {0}/runs, progress: off}}\n"
                                          "eval:\n"
                                          "  plots: false\n"
                                          "  map: {{exclude_seconds: 3}}\n"
                                          "  batch:\n"
                                          "    - {{name: good, bank: {0}/bank, regime: map,"
                                          " published: {{recall_at_1: 0.5}}}}\n"
                                          "    - {{name: gone, bank: {0}/missing_bank}}\n",
                                          tmp.path().string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval-batch '{}'", lidarpr::testing::lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("1 of 2 batch entries failed (gone)"));
  EXPECT_THAT(result.output, HasSubstr("| good | "));
  const fs::path run = only_run(tmp / "runs", "batch");
  EXPECT_TRUE(fs::exists(run / "summary.md"));
  EXPECT_TRUE(fs::exists(run / "summary.tex"));
  EXPECT_TRUE(fs::exists(run / "entries" / "good" / "metrics.json"));
}

TEST(EvalCli, BatchGridRunsEveryPresetAndGroupsByDataset) {
  lidarpr::testing::TempDir tmp;
  bank::write_bank(tmp / "banks" / "model", testing::make_bank({}));
  const auto config =
      tmp.write("grid.yaml", fmt::format("experiment: grid\n"
                                         "output: {{root: {0}/runs, progress: off}}\n"
                                         "eval:\n"
                                         "  plots: false\n"
                                         "  intra: {{split: {{synthetic: 200}}}}\n"
                                         "  batch_grid:\n"
                                         "    - dataset: synthetic\n"
                                         "      describers: [{{name: model}}]\n"
                                         "      sequences: [synthetic]\n"
                                         "      presets: ['', logg3d]\n"
                                         "      bank: '{0}/banks/{{describer}}'\n",
                                         tmp.path().string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval-batch '{}'", lidarpr::testing::lidarpr_binary(), config.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const fs::path run = only_run(tmp / "runs", "grid");
  const auto own = nlohmann::json::parse(
      read_file(run / "entries" / "synthetic_synthetic_model" / "metrics.json"));
  EXPECT_EQ(own["preset"], "");
  EXPECT_EQ(own["regime"], "intra");
  EXPECT_EQ(own["queries"], 200);
  const auto logg3d = nlohmann::json::parse(
      read_file(run / "entries" / "synthetic_synthetic_model_logg3d" / "metrics.json"));
  EXPECT_EQ(logg3d["preset"], "logg3d");
  EXPECT_EQ(logg3d["regime"], "time_window");
  EXPECT_EQ(logg3d["ground_truth"]["negative_distance_m"], 20.0);
  EXPECT_EQ(logg3d["parameters"]["gap_s"], "30");
  EXPECT_EQ(logg3d["queries"], 100);  // frames from 30 s of the 40 s drive
  const std::string summary = read_file(run / "summary.md");
  EXPECT_THAT(summary, HasSubstr("### synthetic\n"));
  EXPECT_THAT(summary, HasSubstr("| synthetic_synthetic_model_logg3d | synthetic/synthetic | "
                                 "time_window | logg3d |"));
  // The run folder's config lists the expanded entries and loads back to the same batch.
  const std::string rendered = read_file(run / "config.yaml");
  EXPECT_THAT(rendered, HasSubstr("name: \"synthetic_synthetic_model_logg3d\""));
  EXPECT_THAT(rendered, HasSubstr("batch_grid: []"));
}

TEST(EvalCli, BatchEntryRegimeTypoIsAConfigError) {
  lidarpr::testing::TempDir tmp;
  const auto config = tmp.write("batch.yaml",
                                "eval:\n"
                                "  batch:\n"
                                "    - {name: a, bank: x, regime: intr}\n"
                                "    - {name: b, bank: x, regime: intra, database_bank: y}\n");
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval-batch '{}'", lidarpr::testing::lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("eval.batch[0].regime"));
  EXPECT_THAT(result.output, HasSubstr("one of , intra, inter, time_window, map"));
  EXPECT_THAT(result.output, HasSubstr("eval.batch[1].database_bank"));
}

}  // namespace
}  // namespace lidarpr::eval
