#pragma once
/// \file
/// Files of one evaluation in its output folder:
///   metrics.json   counts, R@k, R@1%, max-F1 (with threshold, precision, recall) and
///                  PR-AUC of both protocols, regime parameters
///   matches.csv    one row per query: query id, top-1 id, distance, correct, ...
///   pr_curve.csv   one row per (protocol, threshold)
///   pr_curve.png, trajectory.png  when plots are on (eval/plot.h)

#include <filesystem>
#include <nlohmann/json_fwd.hpp>

#include "bank/bank.h"
#include "eval/evaluate.h"

namespace lidarpr::eval {

/// The content of metrics.json.
nlohmann::json metrics_json(const EvaluationResult& result, const EvalConfig& config);

/// Writes every file of the evaluation to `dir` (created if needed), each atomically.
/// `database` is the bank the matches point into (the query bank unless inter).
void write_evaluation(const std::filesystem::path& dir, const EvaluationResult& result,
                      const bank::DescriptorBank& queries, const bank::DescriptorBank& database,
                      const EvalConfig& config);

/// One line for the console: "intra 00: R@1 0.912, max-F1 0.954 / 0.901 (paper / loop), ...".
std::string summary_line(const EvaluationResult& result);

}  // namespace lidarpr::eval
