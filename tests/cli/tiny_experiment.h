#pragma once
/// \file
/// The tiny experiment of the command-line tests: a simulated KITTI world (VLP-16, two
/// sessions of 30 frames), the tiny random-init backbone, 32 x 32 BEV tensors and one
/// epoch, every path under one folder, so a whole pipeline runs in seconds.

#include <fmt/format.h>

#include <filesystem>
#include <string>

namespace lidarpr::testing {

/// The simulated KITTI world under `work`: `simulation` and `dataset` sections of two
/// VLP-16 sessions of 30 frames, the second in the other lane with changes.
inline std::string tiny_world(const std::filesystem::path& work) {
  return fmt::format(R"(simulation:
  format: kitti
  root: "{0}/kitti"
  sensor: vlp16
  threads: 2
  trajectory: {{shape: loop, length: 75, laps: 2, frame_distance: 5.0}}
  sessions: [{{name: "00"}}, {{name: "01", lateral_offset: 3.5, change: 0.3}}]
dataset: {{format: kitti, root: "{0}/kitti", sequences: ["00", "01"], sensor: {{model: vlp16}}}}
)",
                     work.string());
}

/// The experiment: every path under `work`, only the BEV projection, 1 epoch.
inline std::string tiny_experiment(const std::filesystem::path& work,
                                   const std::filesystem::path& backbone) {
  return fmt::format(R"(experiment: tiny
seed: 7
output: {{root: "{0}/runs", progress: "off"}}
{2}projection:
  bev: {{height: 32, width: 32, extent: fixed, half_extent: 40.0}}
  polar: {{enabled: false}}
  range: {{enabled: false}}
  front: {{enabled: false}}
cache: {{root: "{0}/cache", threads: 2}}
model:
  backbone: "{1}"
  device: cpu
  batch_size: 8
  lora: {{rank: 4, alpha: 8, dropout: 0.0}}
  head: {{type: netvlad, netvlad: {{clusters: 4, kmeans_samples_per_image: 8}}}}
train:
  epochs: 1
  batch_tuples: 4
  head_init_frames: 16
  tuples: {{negatives: 3}}
  validation: {{fraction: 0.3, exclude_frames: 5}}
  data: {{sequences: ["00"], projection: bev, frames: 0}}
eval:
  regime: inter
  batch_size: 8
  pr_points: 50
run: {{sequences: ["01", "00"]}}
)",
                     work.string(), backbone.string(), tiny_world(work));
}

}  // namespace lidarpr::testing
