#pragma once
/// \file
/// Preview images of a scan, to see that it looks like LiDAR: a bird's-eye view
/// (intensity-shaded points, top down, sensor at the centre) and a range image (one row
/// per beam, highest first; columns = azimuth steps; brightness = inverse range).

#include <filesystem>

#include "data/scan.h"
#include "data/sensor_model.h"

namespace lidarpr::sim {

/// `extent` metres each way from the sensor on a `pixels` x `pixels` PNG.
void write_bev_png(const std::filesystem::path& path, const data::Scan& scan, double extent = 60.0,
                   int pixels = 800);

/// [rings, columns] PNG, rows scaled by `row_scale` for visibility.
void write_range_png(const std::filesystem::path& path, const data::Scan& scan,
                     const data::SensorModel& sensor, int columns = 1024, int row_scale = 4);

}  // namespace lidarpr::sim
