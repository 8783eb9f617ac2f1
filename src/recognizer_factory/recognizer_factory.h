#pragma once
/// \file
/// The recognizer a lidarpr config describes, for a program that keeps its settings in the
/// experiment YAML (the `lidarpr loop` replay, Python's PlaceRecognizer(config), a robot):
/// the describer (the place model, Scan Context or an ensemble), loop.policy and loop.index,
/// and the threshold `lidarpr loop calibrate` wrote when loop.policy.threshold is unset.
/// A robot that builds its recognizer in code links lidarpr::recognition alone
/// (cmake/LidarprInstall.cmake says which to link).
///
/// ExperimentConfig is only declared here: a caller that loads the config from a file needs
/// no config header (the second make_recognizer).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bank/describer_identity.h"
#include "data/sensor_model.h"
#include "recognition/place_recognizer.h"
#include "recognition/threshold_calibration.h"

namespace lidarpr {
struct ExperimentConfig;
}

namespace lidarpr::recognizer_factory {

/// The recognizer of `config`: the place model of model.* (with `checkpoint`; empty = the
/// untrained model) over train.data.projection, tensors rounded as cache.dtype stores
/// them, or Scan Context (`describer: scan_context`, section scan_context), or an ensemble
/// of them (`describer: ensemble`, each member from its own config and checkpoint), with
/// loop.policy and loop.index. The threshold is loop.policy.threshold, else the one
/// calibrated in threshold_file(config) when `need_threshold` (an error when there is none,
/// or when it was calibrated for another model).
std::unique_ptr<recognition::PlaceRecognizer> make_recognizer(
    const ExperimentConfig& config, const std::filesystem::path& checkpoint,
    const data::SensorModel& sensor, bool need_threshold = true);

/// The same from a config file with `--set`-style overrides ("loop.policy.threshold=0.3"),
/// over the sensor of its dataset section: what a robot calls with the YAML of its
/// experiments. Errors name the file and key.
std::unique_ptr<recognition::PlaceRecognizer> make_recognizer(
    const std::filesystem::path& config_file, const std::vector<std::string>& overrides,
    const std::filesystem::path& checkpoint, bool need_threshold = true);

/// loop.threshold_file, or <output.root>/<experiment>/loop_threshold.json.
std::filesystem::path threshold_file(const ExperimentConfig& config);

/// The calibrated threshold in `file` (JSON of format "lidarpr-loop-threshold"), for the
/// describer `identity`: an error naming the file when it is missing, not such a file,
/// calibrated for another describer, or outside (0, 4].
double read_threshold(const std::filesystem::path& file, const bank::DescriberIdentity& identity);

/// The threshold file's text: `calibration` of `identity` on `sequence_id`, with what
/// config's loop.calibration aimed at (read back by read_threshold).
std::string threshold_text(const ExperimentConfig& config,
                           const recognition::Calibration& calibration,
                           const bank::DescriberIdentity& identity, const std::string& sequence_id);

}  // namespace lidarpr::recognizer_factory
