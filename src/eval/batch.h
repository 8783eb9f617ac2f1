#pragma once
/// \file
/// Batch evaluation (`eval.batch`): runs every entry (bank x regime x sequence), keeps
/// going when one fails, and writes one summary table in Markdown, CSV and LaTeX with the
/// published numbers beside ours, plus one overlaid PR plot per group (Figure 4 style).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bank/bank.h"
#include "eval/eval_config.h"
#include "eval/metrics.h"
#include "eval/plot.h"

namespace lidarpr::eval {

/// One row of the summary: the entry, and its metrics or the reason it failed.
struct BatchRow {
  BatchEntry entry;
  std::string regime;  ///< Resolved regime name
  std::string error;   ///< Empty when the entry succeeded
  std::optional<Metrics> metrics;
  std::size_t database_size = 0;
  std::size_t dimension = 0;
  PlotCurve paper_curve;  ///< For the group's overlaid plot

  bool ok() const { return error.empty(); }
};

/// Supplies the bank of a batch entry path. The default reads a bank folder; a describer
/// integration can compute (and cache) descriptors instead.
using BankLoader = std::function<bank::DescriptorBank(const std::string& path)>;

/// Runs every entry of `config.batch`; each writes its files to
/// `run_dir`/entries/<name>/. A bank used by several entries is loaded once and released
/// after its last entry. Failing entries are logged and reported in their row.
std::vector<BatchRow> run_batch(const EvalConfig& config, const std::filesystem::path& run_dir,
                                const BankLoader& loader = bank::read_bank);

std::string summary_markdown(const std::vector<BatchRow>& rows, const std::vector<int>& ks);
std::string summary_csv(const std::vector<BatchRow>& rows, const std::vector<int>& ks);
std::string summary_latex(const std::vector<BatchRow>& rows, const std::vector<int>& ks);

/// summary.md, summary.csv, summary.tex and pr_<group>.png in `run_dir`.
void write_batch_summary(const std::filesystem::path& run_dir, const std::vector<BatchRow>& rows,
                         const EvalConfig& config);

}  // namespace lidarpr::eval
