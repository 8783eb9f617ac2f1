#pragma once
/// \file
/// `lidarpr eval <config>` without --bank: the banks of the config's sequences are computed
/// with the place model (SequenceDescriber) and evaluated exactly as banks read from disk
/// are (eval::evaluate, eval::write_evaluation).
///
/// Which banks meet: for intra, time_window and map every sequence is evaluated on its
/// own; for inter the database session is `database_sequence` (default: the first of the
/// sequences) and every other sequence is a query session against it.

#include <filesystem>
#include <string>
#include <vector>

#include "describe/bank_describer.h"
#include "describe/describe_settings.h"
#include "describe/sequence_describer.h"
#include "eval/evaluate.h"

namespace lidarpr::describe {

/// One evaluation: query sequence against database sequence (equal unless inter).
struct EvaluationTarget {
  std::string queries;
  std::string database;
};

/// The evaluations of `regime` over `sequences` (non-empty). Throws lidarpr::Error for an
/// inter regime with fewer than two sequences or a database session not among them.
std::vector<EvaluationTarget> evaluation_targets(eval::Regime regime,
                                                 const std::vector<std::string>& sequences,
                                                 const std::string& database_sequence);

struct ModelEvaluationOptions {
  std::vector<std::string> sequences;  ///< Empty = dataset.sequences
  std::string database_sequence;       ///< Inter: empty = the first of the sequences
  /// Bank store: when set, the bank of each sequence lives in <bank_root>/<sequence>; an
  /// existing bank made by the same describer (name, checkpoint checksum, projection hash,
  /// frame count and ids) is reused, any other is (re)computed and written there.
  std::filesystem::path bank_root;
};

/// One finished evaluation and the folder its files were written to.
struct ModelEvaluation {
  EvaluationTarget target;
  eval::EvaluationResult result;
  std::filesystem::path folder;
};

/// Computes (or reuses) the banks, evaluates every target and writes each one's files with
/// eval::write_evaluation: to `out_dir` itself when there is one evaluation, else to
/// <out_dir>/<query sequence>. Without `write` (a rank above 0 of a shared evaluation) it
/// describes its share of the same banks in the same order, writes nothing and returns no
/// evaluation.
std::vector<ModelEvaluation> evaluate_model(BankDescriber& describer,
                                            const DescribeSettings& settings,
                                            const ModelEvaluationOptions& options,
                                            const std::filesystem::path& out_dir,
                                            bool write = true);

/// The bank of `sequence` from `bank_root` when it exists and matches `describer` (see
/// ModelEvaluationOptions::bank_root), else computed (and written there when bank_root is
/// set and `write`).
bank::DescriptorBank bank_of(BankDescriber& describer, const std::string& sequence, Purpose purpose,
                             const std::filesystem::path& bank_root, bool write = true);

/// A sequence name as one path component ('/' becomes '-').
std::string folder_name(const std::string& sequence);

}  // namespace lidarpr::describe
