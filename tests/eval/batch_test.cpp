#include "eval/batch.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>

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
    bank::write_bank(tmp_ / "a", testing::make_bank({}));
    testing::BankOptions other;
    other.seed = 5;
    other.sequence = "other";
    bank::write_bank(tmp_ / "b", testing::make_bank(other));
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
    return bank::read_bank(path);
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
  EXPECT_THAT(md, HasSubstr("| bev_netvlad | kitti/02 | intra |  | 200 | 200 | 200 | 16 |"));
  // Published numbers with ours - published beside each (max-F1 and AUC: paper counting).
  const Metrics& bev = *rows[0].metrics;
  EXPECT_THAT(md,
              HasSubstr(fmt::format("0.912 | {:+.3f} | 0.954 | {:+.3f} | 0.967 | {:+.3f} | ok |",
                                    bev.recall_at[0].recall - 0.912, bev.paper.best.f1 - 0.954,
                                    bev.paper.auc - 0.967)));
  EXPECT_THAT(md, HasSubstr("| published R@1 | R@1 - published | published max-F1 |"));
  // An entry without published numbers leaves the differences empty.
  EXPECT_THAT(md, HasSubstr("|  |  |  |  |  |  | ok |"));
  EXPECT_THAT(md, HasSubstr("| missing | kitti/02 | intra |"));
  EXPECT_THAT(md, HasSubstr("failed: eval.batch entry 'missing'"));
  EXPECT_THAT(md, HasSubstr("max-F1 paper"));
  EXPECT_THAT(md, HasSubstr("max-F1 loop_closure"));
  const std::string csv = read_file(run / "summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_THAT(
      csv,
      HasSubstr("entry,group,regime,preset,queries,with revisit,database,D,R@1,R@5,R@10,R@1%"));
  const std::string tex = read_file(run / "summary.tex");
  EXPECT_THAT(tex, HasSubstr("bev\\_netvlad & kitti/02 & intra &  & 200"));
  EXPECT_THAT(tex, HasSubstr("R@1\\%"));
  EXPECT_THAT(tex, HasSubstr("\\end{tabular}"));
  EXPECT_TRUE(fs::exists(run / "pr_kitti_02.png"));
  EXPECT_TRUE(fs::exists(run / "pr_nclt.png"));
}

// With every entry placed (eval.batch[].table), summary.tex is the paper's Table III
// layout: a tabular per block, a row group per head, a column group per sequence.
TEST(BatchSummary, LatexFollowsThePapersLayout) {
  auto row = [](const std::string& group, const std::string& label, const std::string& column,
                double r1, double f1, double auc, std::optional<double> published_r1) {
    BatchRow out;
    out.entry.name = group + label + column;
    out.entry.table = {"KITTI", group, label, column};
    out.entry.published.recall_at_1 = published_r1;
    Metrics m;
    m.recall_at = {{1, r1}};
    m.paper.best.f1 = f1;
    m.paper.auc = auc;
    out.metrics = m;
    return out;
  };
  std::vector<BatchRow> rows = {row("NetVLAD", "BEV", "02", 0.9, 0.95, 0.97, 0.912),
                                row("NetVLAD", "BEV", "05", 0.8, 0.85, 0.87, std::nullopt),
                                row("NetVLAD", "Polar", "02", 0.7, 0.75, 0.77, 0.5),
                                row("Mean+Std", "BEV", "02", 0.6, 0.65, 0.67, std::nullopt)};
  rows[3].error = "bank missing";
  rows[3].metrics.reset();
  const std::string tex = summary_latex(rows, {1});
  EXPECT_THAT(tex,
              HasSubstr("\\begin{tabular}{llrrrrrr}\n\\toprule\n\\multicolumn{2}{l}{KITTI} & "
                        "\\multicolumn{3}{c}{02} & \\multicolumn{3}{c}{05} \\\\\n"
                        "\\cmidrule(lr){3-5}\\cmidrule(lr){6-8}\n & & R@1 & max-F1 & AUC & R@1 & "
                        "max-F1 & AUC \\\\\n\\midrule\n"));
  EXPECT_THAT(tex,
              HasSubstr("NetVLAD & BEV & 0.900 {\\scriptsize(-0.012)} & 0.950 & 0.970 & 0.800 & "
                        "0.850 & 0.870 \\\\\n & Polar & 0.700 {\\scriptsize(+0.200)} & 0.750 & "
                        "0.770 & & & \\\\\n\\midrule\n"));
  EXPECT_THAT(tex, HasSubstr("Mean+Std & BEV & -- & -- & -- & & & \\\\\n\\bottomrule"));
  // One entry without a place: the flat table.
  rows[1].entry.table = {};
  EXPECT_THAT(summary_latex(rows, {1}), HasSubstr("entry & group & regime"));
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
