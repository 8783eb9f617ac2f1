#pragma once
/// \file
/// Opening a dataset sequence named in the config, and a stable identity of what was
/// opened (for caches keyed on the input data).

#include <memory>
#include <string>

#include "data/dataset_config.h"
#include "data/sensor_model.h"
#include "data/sequence.h"

namespace lidarpr::data {

/// Opens `sequence_name` of the dataset in `config` (format, root, sensor, selection).
/// Reads file lists, times and poses, never scans. Throws lidarpr::Error naming the
/// folder/file/line for a missing directory, malformed pose/time/calib lines, scans
/// without a pose line, unsorted or duplicate timestamps, or mismatched counts.
std::unique_ptr<Sequence> open_sequence(const DatasetConfig& config,
                                        const std::string& sequence_name);

/// 16 hex digits that change whenever the frames a sequence yields could change: format,
/// root, sequence, conventions, selection, sensor model, and for every frame its id,
/// timestamp, scan file name and size. Stable across runs and machines for the same data
/// (the absolute root path is part of it).
std::string dataset_identity(const Sequence& sequence);

/// The beam table a sequence of `config` carries (Sequence::sensor()), without opening
/// one: dataset.sensor when set, else the format's own sensor (KITTI HDL-64E, NCLT
/// HDL-32E in the configured axes, HeLiPR Velodyne VLP-16; Ouster and generic data have
/// none and need dataset.sensor). What a projector of scans read outside a sequence needs.
SensorModel dataset_sensor_model(const DatasetConfig& config);

/// The format's name as written in YAML ("kitti", "nclt", "helipr", "generic").
std::string format_name(DatasetFormat format);

}  // namespace lidarpr::data
