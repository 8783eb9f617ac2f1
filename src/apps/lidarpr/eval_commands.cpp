// `lidarpr eval` and `lidarpr eval-batch`: evaluation from descriptor banks.
// Computing descriptors with the place model (`lidarpr eval <config>` without --bank, and
// `lidarpr export`) joins once the describer is wired: see eval::Describer and
// eval::describe_bank.

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "eval/bank.h"
#include "eval/batch.h"
#include "eval/evaluate.h"
#include "eval/report.h"

namespace lidarpr::app {
namespace {

struct EvalOptions {
  std::string bank;
  std::string database_bank;
};

void run_eval(const ConfigArguments& arguments, const EvalOptions& options) {
  const auto loaded = load_config(arguments);
  const eval::EvalConfig& config = loaded.config.eval;
  // Read the banks before creating a run folder, so a wrong path leaves nothing behind.
  eval::DescriptorBank queries = eval::read_bank(options.bank);
  std::unique_ptr<eval::DescriptorBank> database;
  if (!options.database_bank.empty()) {
    database = std::make_unique<eval::DescriptorBank>(eval::read_bank(options.database_bank));
  }
  const auto run_dir = start_run(loaded.config);
  const eval::EvaluationResult result = eval::evaluate(queries, database.get(), config);
  eval::write_evaluation(run_dir, result, queries, database ? *database : queries, config);
  spdlog::info("wrote metrics.json, matches.csv, pr_curve.csv{} to {}",
               config.plots ? ", pr_curve.png, trajectory.png" : "", run_dir.string());
  fmt::print("{}\n", eval::summary_line(result));
}

void run_batch(const ConfigArguments& arguments) {
  const auto loaded = load_config(arguments);
  const eval::EvalConfig& config = loaded.config.eval;
  if (config.batch.empty()) {
    fail("{}: eval.batch lists no entries (expected a list of {{name, bank, ...}})", loaded.origin);
  }
  const auto run_dir = start_run(loaded.config);
  const auto rows = eval::run_batch(config, run_dir);
  eval::write_batch_summary(run_dir, rows, config);
  fmt::print("{}", eval::summary_markdown(rows, config.recall_at));
  std::size_t failed = 0;
  std::string names;
  for (const auto& row : rows) {
    if (row.ok()) continue;
    names += (failed++ > 0 ? ", " : "") + row.entry.name;
  }
  if (failed > 0) {
    fail("{} of {} batch entries failed ({}); the others are in {}", failed, rows.size(), names,
         (run_dir / "summary.md").string());
  }
}

}  // namespace

void register_eval_commands(CLI::App& app) {
  auto* eval = app.add_subcommand(
      "eval",
      "Evaluate a descriptor bank: R@k, R@1%, max-F1 and PR-AUC under the paper and "
      "loop_closure protocols");
  auto arguments = add_config_arguments(*eval, false);
  auto options = std::make_shared<EvalOptions>();
  eval->add_option("--bank", options->bank,
                   "descriptor bank folder (queries; also the database unless eval.regime is "
                   "inter)")
      ->required();
  eval->add_option("--database-bank", options->database_bank,
                   "database bank folder (eval.regime inter)");
  eval->callback([arguments, options] { run_eval(*arguments, *options); });

  auto* batch = app.add_subcommand(
      "eval-batch", "Run every entry of eval.batch; write summary.md, summary.csv, summary.tex");
  auto batch_arguments = add_config_arguments(*batch, true);
  batch->callback([batch_arguments] { run_batch(*batch_arguments); });
}

}  // namespace lidarpr::app
