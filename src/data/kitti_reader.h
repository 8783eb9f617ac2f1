#pragma once
/// \file
/// KITTI odometry readers: scans (`read_kitti_scan`), poses, times and calibration.
/// Convenience header; the functions live in scan_readers.h and poses.h.

#include "data/poses.h"
#include "data/scan_readers.h"
