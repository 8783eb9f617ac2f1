#include "eval/batch.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "eval/eval_fixtures.h"
#include "support/test_support.h"

namespace lidarpr::eval {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

BatchEntry entry(std::string name, std::string group, std::string bank, std::string regime = "",
                 std::string database_bank = "") {
  BatchEntry e;
  e.name = std::move(name);
  e.group = std::move(group);
  e.bank = std::move(bank);
  e.regime = std::move(regime);
  e.database_bank = std::move(database_bank);
  return e;
}

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    write_bank(tmp_ / "a", testing::make_bank({}));
    testing::BankOptions other;
    other.seed = 5;
    other.sequence = "other";
    write_bank(tmp_ / "b", testing::make_bank(other));
    config_.plots = true;
    config_.pr_points = 40;
    config_.intra.split["synthetic"] = 200;
    config_.map.exclude_seconds = 3.0;  // the synthetic drive lasts 40 s
    BatchEntry bev = entry("bev_netvlad", "kitti/02", (tmp_ / "a").string());
    bev.published.recall_at_1 = 0.912;
    bev.published.max_f1 = 0.954;
    bev.published.auc = 0.967;
    config_.batch = {
        bev, entry("missing", "kitti/02", (tmp_ / "no_such_bank").string()),
        entry("sessions", "nclt", (tmp_ / "b").string(), "inter", (tmp_ / "a").string()),
        entry("map", "kitti/02", (tmp_ / "a").string(), "map")};
  }

  lidarpr::testing::TempDir tmp_;
  EvalConfig config_;
};

TEST_F(Batch, FailingEntryIsReportedAndTheRestContinue) {
  const fs::path run = tmp_ / "run";
  std::map<std::string, int> loads;
  const BankLoader loader = [&](const std::string& path) {
    ++loads[path];
    return read_bank(path);
  };
  const auto rows = run_batch(config_, run, loader);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_TRUE(rows[0].ok());
  EXPECT_FALSE(rows[1].ok());
  EXPECT_THAT(rows[1].error, HasSubstr("eval.batch entry 'missing'"));
  EXPECT_THAT(rows[1].error, HasSubstr("no_such_bank"));
  EXPECT_TRUE(rows[2].ok()) << rows[2].error;
  EXPECT_TRUE(rows[3].ok()) << rows[3].error;
  EXPECT_EQ(rows[2].regime, "inter");
  EXPECT_EQ(rows[3].regime, "map");
  // Bank a serves entries 0, 2 and 3 and is loaded once.
  EXPECT_EQ(loads[(tmp_ / "a").string()], 1);
  for (const char* name : {"bev_netvlad", "sessions", "map"}) {
    EXPECT_TRUE(fs::exists(run / "entries" / name / "metrics.json")) << name;
    EXPECT_TRUE(fs::exists(run / "entries" / name / "pr_curve.png")) << name;
  }
  EXPECT_FALSE(fs::exists(run / "entries" / "missing"));
  const auto metrics = nlohmann::json::parse(read_file(run / "entries" / "map" / "metrics.json"));
  EXPECT_EQ(metrics["regime"], "map");
  EXPECT_EQ(metrics["queries"], 400);
  EXPECT_TRUE(metrics["protocols"].contains("paper"));
  EXPECT_TRUE(metrics["protocols"].contains("loop_closure"));

  write_batch_summary(run, rows, config_);
  const std::string md = read_file(run / "summary.md");
  EXPECT_THAT(md, HasSubstr("| bev_netvlad | kitti/02 | intra | 200 | 200 | 200 | 16 |"));
  EXPECT_THAT(md, HasSubstr("0.912 | 0.954 | 0.967 | ok |"));
  EXPECT_THAT(md, HasSubstr("| missing | kitti/02 | intra |"));
  EXPECT_THAT(md, HasSubstr("failed: eval.batch entry 'missing'"));
  EXPECT_THAT(md, HasSubstr("max-F1 paper"));
  EXPECT_THAT(md, HasSubstr("max-F1 loop_closure"));
  const std::string csv = read_file(run / "summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_THAT(csv,
              HasSubstr("entry,group,regime,queries,with revisit,database,D,R@1,R@5,R@10,R@1%"));
  const std::string tex = read_file(run / "summary.tex");
  EXPECT_THAT(tex, HasSubstr("bev\\_netvlad & kitti/02 & intra"));
  EXPECT_THAT(tex, HasSubstr("R@1\\%"));
  EXPECT_THAT(tex, HasSubstr("\\end{tabular}"));
  EXPECT_TRUE(fs::exists(run / "pr_kitti_02.png"));
  EXPECT_TRUE(fs::exists(run / "pr_nclt.png"));
}

TEST_F(Batch, DuplicateOrEmptyBatchIsAnError) {
  EvalConfig empty = config_;
  empty.batch.clear();
  EXPECT_THROW(run_batch(empty, tmp_ / "run"), Error);
  EvalConfig twice = config_;
  twice.batch[1].name = "bev_netvlad";
  try {
    run_batch(twice, tmp_ / "run");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("'bev_netvlad' is used twice"));
  }
}

}  // namespace
}  // namespace lidarpr::eval
