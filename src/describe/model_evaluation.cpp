#include "describe/model_evaluation.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <utility>

#include "core/error.h"
#include "eval/report.h"

namespace lidarpr::describe {
namespace {

namespace fs = std::filesystem;

/// Why a stored bank cannot stand for a fresh one (empty when it can): the meta that
/// identifies the describer and the frames (ids, poses, timestamps) must be the same.
std::string mismatch(const bank::DescriptorBank& stored, const bank::DescriptorBank& expected) {
  const auto& a = stored.meta;
  const auto& b = expected.meta;
  if (a.describer != b.describer)
    return "describer '" + a.describer + "', expected '" + b.describer + "'";
  if (a.checkpoint_checksum != b.checkpoint_checksum) return "it was made from another checkpoint";
  if (a.projection_hash != b.projection_hash) return "it was made with other projection settings";
  if (a.model_hash.empty() || a.model_hash != b.model_hash) {
    return "it was made with other model settings, another backbone or seed";
  }
  if (a.dataset != b.dataset || a.sequence != b.sequence) return "it holds another sequence";
  if (a.normalized != b.normalized) return "its normalisation differs from eval.normalize";
  if (stored.rerank.kind != expected.rerank.kind ||
      stored.rerank.parameters != expected.rerank.parameters) {
    return "its re-ranking data differ from the settings' (rerank)";
  }
  if (stored.frame_ids != expected.frame_ids) return "its frame ids differ from the sequence's";
  if (stored.timestamps != expected.timestamps) return "its timestamps differ from the sequence's";
  for (std::size_t i = 0; i < stored.poses.size(); ++i) {
    if (stored.poses[i].matrix() != expected.poses[i].matrix()) {
      return "its pose of frame " + std::to_string(stored.frame_ids[i]) +
             " differs from the sequence's";
    }
  }
  return {};
}

}  // namespace

std::string folder_name(const std::string& sequence) {
  std::string name = sequence;
  std::replace(name.begin(), name.end(), '/', '-');
  return name;
}

std::vector<EvaluationTarget> evaluation_targets(eval::Regime regime,
                                                 const std::vector<std::string>& sequences,
                                                 const std::string& database_sequence) {
  if (sequences.empty())
    fail("dataset.sequences is empty: name the sequences to evaluate (or pass --sequence)");
  std::vector<EvaluationTarget> targets;
  if (regime != eval::Regime::kInter) {
    for (const auto& name : sequences) targets.push_back({name, name});
    return targets;
  }
  const std::string database = database_sequence.empty() ? sequences.front() : database_sequence;
  if (std::find(sequences.begin(), sequences.end(), database) == sequences.end()) {
    fail("--database-sequence {}: not among the evaluated sequences ({})", database,
         fmt::join(sequences, ", "));
  }
  for (const auto& name : sequences) {
    if (name != database) targets.push_back({name, database});
  }
  if (targets.empty()) {
    fail(
        "eval.regime inter needs a database session and at least one query session, but only {} is "
        "listed "
        "(list several in dataset.sequences or --sequence)",
        database);
  }
  return targets;
}

bank::DescriptorBank bank_of(BankDescriber& describer, const std::string& sequence, Purpose purpose,
                             const fs::path& bank_root, bool write) {
  const fs::path dir = bank_root.empty() ? fs::path() : bank_root / folder_name(sequence);
  if (!dir.empty() && fs::exists(dir / "meta.json")) {
    bank::DescriptorBank stored = bank::read_bank(dir);
    bank::DescriptorBank expected = describer.frames_of(sequence, purpose);
    const std::string why = mismatch(stored, expected);
    if (why.empty()) {
      spdlog::info("{}: reusing the descriptor bank {}", sequence, dir.string());
      return stored;
    }
    spdlog::info("{}: the bank in {} is not reused ({}): recomputing it", sequence, dir.string(),
                 why);
  }
  bank::DescriptorBank bank = describer.describe(sequence, purpose);
  if (!dir.empty() && write) {
    bank::write_bank(dir, bank);
    spdlog::info("{}: wrote the descriptor bank {}", sequence, dir.string());
  }
  return bank;
}

std::vector<ModelEvaluation> evaluate_model(BankDescriber& describer,
                                            const DescribeSettings& settings,
                                            const ModelEvaluationOptions& options,
                                            const fs::path& out_dir, bool write) {
  const auto& names = options.sequences.empty() ? settings.dataset.sequences : options.sequences;
  const auto targets = evaluation_targets(settings.eval.regime, names, options.database_sequence);
  std::map<std::string, bank::DescriptorBank> banks;  // each sequence is described once
  const auto bank = [&](const std::string& name) -> bank::DescriptorBank& {
    auto it = banks.find(name);
    if (it == banks.end()) {
      it = banks
               .emplace(name,
                        bank_of(describer, name, Purpose::kEvaluation, options.bank_root, write))
               .first;
    }
    return it->second;
  };
  std::vector<ModelEvaluation> evaluations;
  for (const auto& target : targets) {
    // The database first: an untrained NetVLAD without a chosen k-means sequence takes
    // the first sequence it describes.
    const bool inter = settings.eval.regime == eval::Regime::kInter;
    bank::DescriptorBank* database = inter ? &bank(target.database) : nullptr;
    bank::DescriptorBank& queries = bank(target.queries);
    if (!write) continue;  // the writing rank evaluates
    ModelEvaluation evaluation{
        target, eval::evaluate(queries, database, settings.eval),
        targets.size() == 1 ? out_dir : out_dir / folder_name(target.queries)};
    eval::write_evaluation(evaluation.folder, evaluation.result, queries,
                           database ? *database : queries, settings.eval);
    evaluations.push_back(std::move(evaluation));
  }
  return evaluations;
}

}  // namespace lidarpr::describe
