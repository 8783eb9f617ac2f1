#pragma once
/// \file
/// Sensor models: the beam elevation table of a spinning LiDAR plus its range limits.
/// Used by the range and front-view projections (row = nearest beam) and by the simulator
/// (one ray per beam and azimuth step). Tables are in ../shared/docs/dataset-formats.md.

#include <algorithm>
#include <string>
#include <vector>

namespace lidarpr::data {

struct SensorConfig;

struct SensorModel {
  std::string name;
  /// Elevation of each laser [deg], indexed by laser id (ring) as the format stores it.
  std::vector<double> elevations_deg;
  double max_range = 120.0;    ///< [m]
  double min_range = 0.5;      ///< [m] returns closer than this are not produced
  int azimuth_samples = 2000;  ///< Firings per laser per revolution (simulation resolution)

  int rings() const { return static_cast<int>(elevations_deg.size()); }
  double fov_up_deg() const;    ///< Highest elevation
  double fov_down_deg() const;  ///< Lowest elevation
  /// Laser ids ordered from the highest beam to the lowest: image row r holds beam
  /// rows_top_down()[r].
  std::vector<int> rows_top_down() const;
  /// Index into rows_top_down() of the beam nearest to `elevation_deg`.
  int nearest_row(double elevation_deg) const;
};

/// Names accepted by sensor_model_preset, e.g. "hdl64e": the one list the presets, their
/// error message and the config schemas (dataset.sensor.model, simulation.sensor) read.
inline const std::vector<std::string>& sensor_model_names() {
  static const std::vector<std::string> names = {"hdl64e", "hdl64e_fov", "hdl32e",
                                                 "vlp16",  "xt32",       "xt32m2x"};
  return names;
}

/// True when `name` is one of sensor_model_names().
inline bool is_sensor_model_name(const std::string& name) {
  const auto& names = sensor_model_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

/// A built-in model. "hdl64e" is the paper's table (linspace(+2.0, -24.8, 64));
/// "hdl64e_fov" the common +3/-25 uniform table; "hdl32e", "vlp16", "xt32", "xt32m2x" as
/// in their manuals. Throws lidarpr::Error naming the valid names for anything else.
SensorModel sensor_model_preset(const std::string& name);

/// `rings` beams spaced evenly from `fov_up_deg` down to `fov_down_deg`.
SensorModel uniform_sensor_model(std::string name, double fov_up_deg, double fov_down_deg,
                                 int rings, double max_range);

/// The model a dataset config asks for: a custom table (elevations_deg), a uniform one
/// (fov_up_deg/fov_down_deg/rings), the preset `config.model`, or else the preset
/// `dataset_default` (empty = none: then the config must name one); then max_range /
/// min_range overrides. Throws lidarpr::Error naming the dataset.sensor key at fault.
SensorModel sensor_model_from_config(const SensorConfig& config,
                                     const std::string& dataset_default);

}  // namespace lidarpr::data
