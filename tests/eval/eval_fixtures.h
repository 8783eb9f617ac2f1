#pragma once
/// \file
/// Synthetic descriptor banks for the evaluator tests: a trajectory that drives a loop
/// twice (so the second lap revisits the first), with descriptors that are a smooth
/// function of position plus seeded noise, so nearby frames have nearby descriptors.

#include <cmath>
#include <cstdint>
#include <vector>

#include "bank/bank.h"
#include "core/rng.h"

namespace lidarpr::eval::testing {

struct BankOptions {
  std::size_t frames = 400;
  std::size_t dim = 16;
  double radius_m = 60.0;       ///< Loop radius
  double laps = 2.0;            ///< How many times the loop is driven
  double noise = 0.05;          ///< Descriptor noise (std. dev.)
  double frame_period_s = 0.1;  ///< Time between frames
  std::uint64_t seed = 7;       ///< Seeds the descriptor noise
  std::string sequence = "synthetic";
};

inline bank::DescriptorBank make_bank(const BankOptions& o) {
  bank::DescriptorBank bank;
  Rng rng = Rng(o.seed).derive("eval.test.noise");
  bank.descriptors = bank::DescriptorMatrix(o.frames, o.dim);
  // Random frequencies, the same for every bank (only the noise depends on the seed), so
  // descriptor components vary smoothly with x, y and two banks describe places alike.
  Rng field = Rng(1).derive("eval.test.field");
  std::vector<double> fx(o.dim), fy(o.dim), phase(o.dim);
  for (std::size_t j = 0; j < o.dim; ++j) {
    fx[j] = field.normal(0.0, 0.05);
    fy[j] = field.normal(0.0, 0.05);
    phase[j] = field.uniform(0.0, 6.283185307179586);
  }
  for (std::size_t i = 0; i < o.frames; ++i) {
    const double angle = 6.283185307179586 * o.laps * double(i) / double(o.frames);
    Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
    // Second lap shifted by 1 m sideways: revisits are close but not identical.
    const double lateral = i >= o.frames / 2 ? 1.0 : 0.0;
    T_world_sensor.translation() =
        Eigen::Vector3d((o.radius_m + lateral) * std::cos(angle),
                        (o.radius_m + lateral) * std::sin(angle), 0.1 * std::sin(angle * 3));
    bank.poses.push_back(T_world_sensor);
    bank.timestamps.push_back(double(i) * o.frame_period_s);
    bank.frame_ids.push_back(static_cast<std::int64_t>(i) * 2 + 10);
    const Eigen::Vector3d p = T_world_sensor.translation();
    for (std::size_t j = 0; j < o.dim; ++j) {
      bank.descriptors.row(i)[j] = static_cast<float>(
          std::sin(fx[j] * p.x() + fy[j] * p.y() + phase[j]) + rng.normal(0.0, o.noise));
    }
  }
  bank.meta.describer = "synthetic";
  bank.meta.dataset = "test";
  bank.meta.sequence = o.sequence;
  return bank;
}

}  // namespace lidarpr::eval::testing
