#include "data/sensor_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "data/dataset_config.h"

namespace lidarpr::data {

double SensorModel::fov_up_deg() const {
  if (elevations_deg.empty()) fail("sensor model '{}' has no beams", name);
  return *std::max_element(elevations_deg.begin(), elevations_deg.end());
}

double SensorModel::fov_down_deg() const {
  if (elevations_deg.empty()) fail("sensor model '{}' has no beams", name);
  return *std::min_element(elevations_deg.begin(), elevations_deg.end());
}

std::vector<int> SensorModel::rows_top_down() const {
  std::vector<int> order(elevations_deg.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return elevations_deg[static_cast<std::size_t>(a)] >
           elevations_deg[static_cast<std::size_t>(b)];
  });
  return order;
}

int SensorModel::nearest_row(double elevation_deg) const {
  const auto order = rows_top_down();
  int best = 0;
  double best_gap = INFINITY;
  for (std::size_t row = 0; row < order.size(); ++row) {
    const double gap =
        std::abs(elevations_deg[static_cast<std::size_t>(order[row])] - elevation_deg);
    if (gap < best_gap) {
      best_gap = gap;
      best = static_cast<int>(row);
    }
  }
  return best;
}

SensorModel uniform_sensor_model(std::string name, double fov_up_deg, double fov_down_deg,
                                 int rings, double max_range) {
  if (rings < 1) fail("sensor model '{}': rings must be >= 1, got {}", name, rings);
  if (!(fov_up_deg > fov_down_deg)) {
    fail("sensor model '{}': fov_up ({}) must be above fov_down ({})", name, fov_up_deg,
         fov_down_deg);
  }
  SensorModel model;
  model.name = std::move(name);
  model.max_range = max_range;
  for (int i = 0; i < rings; ++i) {
    const double t = rings == 1 ? 0.0 : static_cast<double>(i) / (rings - 1);
    model.elevations_deg.push_back(fov_up_deg + t * (fov_down_deg - fov_up_deg));
  }
  return model;
}

SensorModel sensor_model_preset(const std::string& name) {
  if (name == "hdl64e") {
    // The paper's released code: np.linspace(2, -24.8, 64).
    auto model = uniform_sensor_model(name, 2.0, -24.8, 64, 120.0);
    model.azimuth_samples = 2000;
    return model;
  }
  if (name == "hdl64e_fov") {
    auto model = uniform_sensor_model(name, 3.0, -25.0, 64, 120.0);
    model.azimuth_samples = 2000;
    return model;
  }
  if (name == "hdl32e") {
    SensorModel model;
    model.name = name;
    model.elevations_deg = {-30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33,
                            -25.33, -4.00, -24.00, -2.67, -22.67, -1.33, -21.33, 0.00,
                            -20.00, 1.33,  -18.67, 2.67,  -17.33, 4.00,  -16.00, 5.33,
                            -14.67, 6.67,  -13.33, 8.00,  -12.00, 9.33,  -10.67, 10.67};
    model.max_range = 100.0;
    model.azimuth_samples = 2170;
    return model;
  }
  if (name == "vlp16") {
    SensorModel model;
    model.name = name;
    model.elevations_deg = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
    model.max_range = 100.0;
    model.azimuth_samples = 1800;
    return model;
  }
  if (name == "xt32") {
    auto model = uniform_sensor_model(name, 15.0, -16.0, 32, 120.0);
    model.azimuth_samples = 2000;
    return model;
  }
  if (name == "xt32m2x") {
    auto model = uniform_sensor_model(name, 19.5, -20.8, 32, 300.0);
    model.azimuth_samples = 2000;
    return model;
  }
  LIDARPR_CHECK(!is_sensor_model_name(name), "sensor preset '{}' has a name but no table", name);
  fail("unknown sensor model '{}' (expected one of: {}, or a custom table)", name,
       fmt::join(sensor_model_names(), ", "));
}

SensorModel sensor_model_from_config(const SensorConfig& config,
                                     const std::string& dataset_default) {
  SensorModel model;
  if (!config.elevations_deg.empty()) {
    model.name = "custom";
    model.elevations_deg = config.elevations_deg;
  } else if (config.fov_up_deg || config.fov_down_deg || config.rings > 0) {
    if (!config.fov_up_deg || !config.fov_down_deg || config.rings < 1) {
      fail("dataset.sensor: a uniform table needs fov_up_deg, fov_down_deg and rings together");
    }
    model = uniform_sensor_model("custom_uniform", *config.fov_up_deg, *config.fov_down_deg,
                                 config.rings, model.max_range);
  } else if (!config.model.empty()) {
    model = with_context("dataset.sensor.model", [&] { return sensor_model_preset(config.model); });
  } else if (!dataset_default.empty()) {
    model = sensor_model_preset(dataset_default);
  } else {
    fail(
        "dataset.sensor: this dataset format has no default sensor; set dataset.sensor.model "
        "(one of hdl64e, hdl64e_fov, hdl32e, vlp16, xt32, xt32m2x) or a custom table "
        "(elevations_deg, or fov_up_deg/fov_down_deg/rings)");
  }
  if (config.max_range) model.max_range = *config.max_range;
  if (config.min_range) model.min_range = *config.min_range;
  if (!(model.max_range > model.min_range)) {
    fail("dataset.sensor: max_range ({} m) must be above min_range ({} m)", model.max_range,
         model.min_range);
  }
  return model;
}

}  // namespace lidarpr::data
