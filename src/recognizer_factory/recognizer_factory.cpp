#include "recognizer_factory/recognizer_factory.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "config/experiment.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "data/open_sequence.h"
#include "projection/types.h"
#include "recognition/ensemble_scan_describer.h"
#include "recognition/model_scan_describer.h"
#include "recognition/scan_context_scan_describer.h"

namespace lidarpr::recognizer_factory {
namespace {

namespace fs = std::filesystem;
using recognition::PlaceRecognizer;
using recognition::ScanDescriber;

constexpr const char* kThresholdFormat = "lidarpr-loop-threshold";

/// The place model of model.* over train.data.projection.
std::unique_ptr<ScanDescriber> model_describer(const ExperimentConfig& config,
                                               const fs::path& checkpoint,
                                               const data::SensorModel& sensor) {
  recognition::ModelDescriberOptions options;
  options.preprocess = config.preprocess;
  options.projection = config.projection;
  options.kind = projection::parse_projection(config.train.data.projection);
  options.tensor_dtype = config.cache.dtype;
  options.model = config.model;
  options.checkpoint = checkpoint;
  options.seed = config.seed;
  options.sensor = sensor;
  options.rerank = config.rerank;
  auto describer = std::make_unique<recognition::ModelScanDescriber>(options);
  if (describer->head_needs_initialization()) {
    fail(
        "an untrained NetVLAD head has no clusters: give a trained checkpoint (--checkpoint), or "
        "use a head without initialisation (model.head.type mean_std)");
  }
  return describer;
}

/// The describer `config.describer` names: the place model, Scan Context, or an ensemble of
/// them (each member from its own config and checkpoint).
std::unique_ptr<ScanDescriber> scan_describer(const ExperimentConfig& config,
                                              const fs::path& checkpoint,
                                              const data::SensorModel& sensor) {
  if (config.describer == DescriberKind::kScanContext) {
    if (!checkpoint.empty()) {
      fail("--checkpoint {}: describer: scan_context is training-free (no model to load it into)",
           checkpoint.string());
    }
    return std::make_unique<recognition::ScanContextScanDescriber>(config.scan_context);
  }
  if (config.describer != DescriberKind::kEnsemble)
    return model_describer(config, checkpoint, sensor);
  if (!checkpoint.empty()) {
    fail(
        "--checkpoint {}: describer: ensemble takes each member's checkpoint from "
        "ensemble.members",
        checkpoint.string());
  }
  if (config.ensemble.members.empty() ||
      config.ensemble_members.size() != config.ensemble.members.size()) {
    fail("describer: ensemble: no resolved members (load the config with config::load_experiment)");
  }
  std::vector<recognition::EnsembleScanDescriber::Member> members;
  for (std::size_t m = 0; m < config.ensemble.members.size(); ++m) {
    const auto& member = config.ensemble.members[m];
    members.push_back(
        {member.name, member.weight, with_context("ensemble member '" + member.name + "'", [&] {
           return scan_describer(*config.ensemble_members.at(m), member.checkpoint, sensor);
         })});
  }
  return std::make_unique<recognition::EnsembleScanDescriber>(
      std::move(members), config.ensemble.fusion,
      static_cast<std::size_t>(config.ensemble.candidates));
}

}  // namespace

std::unique_ptr<PlaceRecognizer> make_recognizer(const ExperimentConfig& config,
                                                 const fs::path& checkpoint,
                                                 const data::SensorModel& sensor,
                                                 bool need_threshold) {
  std::unique_ptr<ScanDescriber> describer = scan_describer(config, checkpoint, sensor);
  recognition::LoopPolicy policy = config.loop.policy;
  if (!policy.threshold && need_threshold) {
    policy.threshold = read_threshold(threshold_file(config), describer->identity());
  }
  return std::make_unique<PlaceRecognizer>(std::move(describer), policy, config.loop.index);
}

std::unique_ptr<PlaceRecognizer> make_recognizer(const fs::path& config_file,
                                                 const std::vector<std::string>& overrides,
                                                 const fs::path& checkpoint, bool need_threshold) {
  const ExperimentConfig config = config::load_experiment(config_file, overrides).config;
  return with_context(config_file.string(), [&] {
    return make_recognizer(config, checkpoint, data::dataset_sensor_model(config.dataset),
                           need_threshold);
  });
}

fs::path threshold_file(const ExperimentConfig& config) {
  if (!config.loop.threshold_file.empty()) return config.loop.threshold_file;
  return fs::path(config.output.root) / config.experiment / "loop_threshold.json";
}

double read_threshold(const fs::path& file, const bank::DescriberIdentity& identity) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) {
    fail(
        "loop.policy.threshold is not set and there is no calibrated threshold at {}: set the "
        "key, or calibrate one with `lidarpr loop calibrate <config> --sequence <validation "
        "session>`",
        file.string());
  }
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(read_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON ({})", file.string(), library_reason(e.what()));
  }
  if (!json.is_object() || !json.contains("format") || json["format"] != kThresholdFormat ||
      !json.contains("threshold") || !json["threshold"].is_number() ||
      !json.contains("describer")) {
    fail("{}: not a threshold written by `lidarpr loop calibrate`", file.string());
  }
  const auto differences = bank::identity_differences(
      bank::identity_from_json(json["describer"], file.string()), identity);
  if (!differences.empty()) {
    fail("{} was calibrated for another model: {}; calibrate again", file.string(),
         fmt::join(differences, "; "));
  }
  const double threshold = json["threshold"].get<double>();
  if (!(threshold > 0) || !(threshold <= recognition::kMaxAcceptanceThreshold)) {
    fail(
        "{}: threshold {} is not a squared distance of L2-normalised descriptors in (0, 4]: "
        "calibrate again",
        file.string(), threshold);
  }
  return threshold;
}

std::string threshold_text(const ExperimentConfig& config,
                           const recognition::Calibration& calibration,
                           const bank::DescriberIdentity& identity,
                           const std::string& sequence_id) {
  const auto& c = calibration.counts;
  const bool by_precision =
      config.loop.calibration.target == recognition::CalibrationTarget::kPrecision;
  const nlohmann::json json = {{"format", kThresholdFormat},
                               {"version", 1},
                               {"threshold", calibration.threshold},
                               {"describer", bank::identity_to_json(identity)},
                               {"sequence", sequence_id},
                               {"target", by_precision ? "precision" : "max_f1"},
                               {"target_precision", config.loop.calibration.target_precision},
                               {"target_met", calibration.target_met},
                               {"precision", c.precision()},
                               {"recall", c.recall()},
                               {"f1", c.f1()},
                               {"true_positives", c.true_positives},
                               {"false_positives", c.false_positives},
                               {"false_negatives", c.false_negatives},
                               {"true_negatives", c.true_negatives},
                               {"positive_distance_m", config.eval.positive_distance}};
  return json.dump(2) + "\n";
}

}  // namespace lidarpr::recognizer_factory
