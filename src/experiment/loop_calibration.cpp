#include "experiment/loop_calibration.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "experiment/loop_replay_engine.h"
#include "experiment/loop_run_files.h"
#include "recognizer_factory/recognizer_factory.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;

std::vector<recognition::CalibrationSample> samples_of(const std::vector<ReplayRow>& rows) {
  std::vector<recognition::CalibrationSample> samples;
  for (const auto& r : rows) {
    recognition::CalibrationSample s;
    s.has_candidate = r.decision.candidate.has_value();
    if (s.has_candidate) s.distance = r.decision.candidate->descriptor_distance;
    s.correct = r.correct;
    s.revisit_exists = r.revisit_exists;
    samples.push_back(s);
  }
  return samples;
}

/// Writes the threshold file (its folder created), saying which key decides where it goes.
void write_threshold_file(const ExperimentConfig& config, const fs::path& file,
                          const std::string& text) {
  with_context(fmt::format("writing the calibrated threshold to {} ({})", file.string(),
                           config.loop.threshold_file.empty()
                               ? "output.root/<experiment>/loop_threshold.json: set "
                                 "loop.threshold_file to write it elsewhere"
                               : "loop.threshold_file"),
               [&] {
                 std::error_code error;
                 if (!file.parent_path().empty()) fs::create_directories(file.parent_path(), error);
                 if (error) fail("cannot create its folder: {}", error.message());
                 atomic_write_file(file, text);
               });
}

}  // namespace

recognition::Calibration calibrate_loop(const ExperimentConfig& config,
                                        const LoopReplayOptions& options, const fs::path& run_dir) {
  const auto sequence = open_replayed(config, options.sequence);
  auto recognizer =
      recognizer_factory::make_recognizer(config, options.checkpoint, sequence->sensor(), false);
  // Every candidate that passes the gates is accepted, none verified: the distances decide.
  recognition::LoopPolicy policy = recognizer->policy();
  policy.threshold = recognition::kMaxAcceptanceThreshold;  // above any distance of unit vectors
  policy.verification.method = recognition::VerificationMethod::kNone;
  recognizer->set_policy(policy);
  recognition::EntryTruth truth;
  const double offset = load_map(options.map, policy, *recognizer, truth);
  const auto rows =
      replay(replay_settings(config, options.realtime), *sequence, *recognizer, truth, offset);
  write_rows(run_dir, rows);
  const auto calibration =
      recognition::calibrate_threshold(samples_of(rows), config.loop.calibration);
  const std::string text = recognizer_factory::threshold_text(
      config, calibration, recognizer->describer(), sequence->id());
  const fs::path file = recognizer_factory::threshold_file(config);
  write_threshold_file(config, file, text);
  atomic_write_file(run_dir / "threshold.json", text);
  if (config.loop.calibration.target == recognition::CalibrationTarget::kPrecision &&
      !calibration.target_met) {
    spdlog::warn("no threshold reaches precision {:.3f} on {}: the most precise one is written",
                 config.loop.calibration.target_precision, sequence->id());
  }
  const auto& c = calibration.counts;
  fmt::print(
      "calibrated on {} ({} scans): threshold {:.4f}: precision {:.3f}, recall {:.3f}, "
      "F1 {:.3f} -> {}\n",
      sequence->id(), rows.size(), calibration.threshold, c.precision(), c.recall(), c.f1(),
      file.string());
  return calibration;
}

}  // namespace lidarpr::experiment
