#include "data/open_sequence.h"

#include <fmt/format.h>

#include "core/checksum.h"
#include "core/error.h"
#include "data/sequence_formats.h"

namespace lidarpr::data {

namespace detail {

std::string describe_selection(const FrameSelectionConfig& selection) {
  return fmt::format("first={} last={} every={} min_distance={}", selection.first,
                     selection.last ? std::to_string(*selection.last) : std::string("-"),
                     selection.every, selection.min_distance_m);
}

}  // namespace detail

std::string format_name(DatasetFormat format) {
  return dataset_format_names().name(format);
}

SensorModel dataset_sensor_model(const DatasetConfig& config) {
  switch (config.format) {
    case DatasetFormat::kKitti:
      return sensor_model_from_config(config.sensor, "hdl64e");
    case DatasetFormat::kNclt:
      return detail::nclt_sensor(config);
    case DatasetFormat::kHelipr:
      return sensor_model_from_config(config.sensor,
                                      config.helipr.sensor == "Velodyne" ? "vlp16" : "");
    case DatasetFormat::kGeneric:
    case DatasetFormat::kRosbag:
      return sensor_model_from_config(config.sensor, "");
  }
  LIDARPR_CHECK(false, "dataset format {} has no sensor rule", static_cast<int>(config.format));
  return {};
}

std::unique_ptr<Sequence> open_sequence(const DatasetConfig& config,
                                        const std::string& sequence_name) {
  if (config.root.empty()) fail("dataset.root is empty: set it to the dataset's root folder");
  if (sequence_name.empty()) fail("dataset sequence name is empty");
  return with_context(fmt::format("opening {} sequence '{}' under {}", format_name(config.format),
                                  sequence_name, config.root),
                      [&]() -> std::unique_ptr<Sequence> {
                        switch (config.format) {
                          case DatasetFormat::kKitti:
                            return detail::open_kitti_sequence(config, sequence_name);
                          case DatasetFormat::kNclt:
                            return detail::open_nclt_sequence(config, sequence_name);
                          case DatasetFormat::kHelipr:
                            return detail::open_helipr_sequence(config, sequence_name);
                          case DatasetFormat::kGeneric:
                            return detail::open_generic_sequence(config, sequence_name);
                          case DatasetFormat::kRosbag:
                            return detail::open_rosbag_sequence(config, sequence_name);
                        }
                        LIDARPR_CHECK(false, "unknown dataset format {}",
                                      static_cast<int>(config.format));
                      });
}

std::string dataset_identity(const Sequence& sequence) {
  Checksum64 sum;
  sum.update(sequence.provenance());
  const SensorModel& sensor = sequence.sensor();
  sum.update(fmt::format("\nsensor={} max_range={} min_range={} elevations={}\n", sensor.name,
                         sensor.max_range, sensor.min_range,
                         fmt::join(sensor.elevations_deg, ",")));
  for (const auto& frame : sequence.frames()) {
    std::error_code error;
    const auto size = std::filesystem::file_size(frame.scan_path, error);
    sum.update(fmt::format("{} {:.9f} {} {}\n", frame.frame_id, frame.timestamp_s,
                           frame.scan_path.filename().string(),
                           error ? std::string("missing") : std::to_string(size)));
  }
  return hex64(sum.digest());
}

}  // namespace lidarpr::data
