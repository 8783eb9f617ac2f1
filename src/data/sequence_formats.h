#pragma once
/// \file
/// The per-format Sequence implementations behind open_sequence (internal to the module).

#include <memory>
#include <string>

#include "data/dataset_config.h"
#include "data/sensor_model.h"
#include "data/sequence.h"

namespace lidarpr::data::detail {

std::unique_ptr<Sequence> open_kitti_sequence(const DatasetConfig& config, const std::string& name);
std::unique_ptr<Sequence> open_nclt_sequence(const DatasetConfig& config, const std::string& name);
std::unique_ptr<Sequence> open_helipr_sequence(const DatasetConfig& config,
                                               const std::string& name);
std::unique_ptr<Sequence> open_generic_sequence(const DatasetConfig& config,
                                                const std::string& name);
/// A ROS 1 bag, MCAP file or ROS 2 bag folder (rosbag_sequence.cpp; in a build without
/// LIDARPR_WITH_ROSBAG, an error naming the option).
std::unique_ptr<Sequence> open_rosbag_sequence(const DatasetConfig& config,
                                               const std::string& name);

/// The HDL-32E table of NCLT in the configured axes (dataset.sensor when set).
SensorModel nclt_sensor(const DatasetConfig& config);

/// "selection first=0 last=- every=1 min_distance=0": part of each provenance text.
std::string describe_selection(const FrameSelectionConfig& selection);

}  // namespace lidarpr::data::detail
