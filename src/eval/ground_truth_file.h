#pragma once
/// \file
/// The ground truth of an evaluation as other tools can use it: a content hash recorded in
/// metrics.json, and ground_truth.csv / ground_truth.npz holding every pair
/// (query_id, database_id, distance_m), sorted by query id, then database id.
///
/// The hash is XXH3-64 of the canonical text "query_id,database_id\n" per pair in that
/// order (decimal frame ids, no header): two evaluations share it exactly when they share
/// every pair, whatever produced them (EvalCli.WritesTheGroundTruthThatItsHashNames in
/// tests/eval/cli_eval_test.cpp recomputes it from the CSV).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "eval/eval_config.h"
#include "eval/evaluate.h"

namespace lidarpr::eval {

/// XXH3-64 of the canonical text of `pairs` (which must be sorted as EvaluationResult's).
std::uint64_t ground_truth_hash(const std::vector<GroundTruthPair>& pairs);

/// "xxh3:" and 16 hex digits, the form metrics.json records.
std::string ground_truth_hash_text(const std::vector<GroundTruthPair>& pairs);

/// The file name that `format` writes ("ground_truth.csv", "ground_truth.npz"); empty for
/// GroundTruthFile::kNone.
std::string ground_truth_file_name(GroundTruthFile format);

/// Writes the pairs to `dir / ground_truth_file_name(format)` atomically; nothing for kNone.
/// The npz holds int64 arrays query_id and database_id and a float64 array distance_m.
void write_ground_truth(const std::filesystem::path& dir, const std::vector<GroundTruthPair>& pairs,
                        GroundTruthFile format);

}  // namespace lidarpr::eval
