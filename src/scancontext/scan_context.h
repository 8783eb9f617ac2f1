#pragma once
/// \file
/// Scan Context (G. Kim and A. Kim, "Scan Context: Egocentric Spatial Descriptor for Place
/// Recognition within 3D Point Cloud Map", IROS 2018), as its authors' implementation
/// (gisbi-kim/scancontext, SCManager) computes it by default:
///
/// - The scan's x-y plane is split into `rings` rings of equal width up to `max_radius_m`
///   and `sectors` sectors of equal angle; bin (ring, sector) holds the largest height
///   z + lidar_height_m of its points (heights shifted by the sensor's mounting height so
///   that they are positive), 0 for an empty bin. A point at range r and azimuth theta
///   (degrees in [0, 360), counter-clockwise from +x) falls in ring ceil(r / R * rings) and
///   sector ceil(theta / 360 * sectors), both counted from 1 and clamped to [1, count];
///   points beyond R are dropped.
/// - Ring key: the mean of each ring (row), rotation invariant: the coarse key that finds
///   candidates. Sector key: the mean of each sector (column), for the initial alignment.
/// - Distance: columns are shifted circularly (column c to (c + s) mod sectors); the shift
///   s0 minimising the L2 distance of the sector keys is found first, then the shifts
///   within round(0.5 * search_ratio * sectors) of s0 are tried, and the distance is the
///   smallest over them of 1 - (mean cosine similarity of the column pairs in which both
///   columns are non-empty). 1 when no column pair is non-empty in both.
///
/// Matrices are row-major [rings, sectors] float32: bin (r, s) at values[r * sectors + s].

#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "data/scan.h"
#include "scancontext/scan_context_config.h"

namespace lidarpr::scancontext {

struct ScanContext {
  int rings = 0, sectors = 0;
  std::vector<float> values;  ///< [rings, sectors]
  float at(int ring, int sector) const {
    return values[static_cast<std::size_t>(ring) * static_cast<std::size_t>(sectors) +
                  static_cast<std::size_t>(sector)];
  }
};

/// What names Scan Context descriptors of `config` in banks and maps: "scan_context-20x60",
/// and the hex64 checksum of every setting (a bank's projection_hash): two describers with
/// the same pair make interchangeable descriptors.
std::string describer_name(const ScanContextConfig& config);
std::string settings_hash(const ScanContextConfig& config);

/// Throws lidarpr::Error naming the key for rings or sectors < 1, a radius <= 0, a search
/// ratio outside [0, 1] or candidates < 1.
void check_config(const ScanContextConfig& config);

/// The settings a bank or an online map of Scan Context re-ranking rows records beside them
/// (meta.json's "reranker" parameters): every setting, so that rows of other settings are
/// told apart. The one list export, the recognizer and evaluation read.
std::vector<std::pair<std::string, double>> row_parameters(const ScanContextConfig& config);
/// The settings read back from those parameters (`parameter(name)` throws for a missing
/// one), checked.
ScanContextConfig config_of_row_parameters(
    const std::function<double(const std::string&)>& parameter);
/// Floats per re-ranking row: the [rings, sectors] matrix.
std::size_t row_width(const ScanContextConfig& config);
/// The matrix a re-ranking row of `config` holds (row_width floats from `row`).
ScanContext context_of_row(const float* row, const ScanContextConfig& config);

/// The scan's matrix. Throws lidarpr::Error for a scan of which no point fills a bin (empty,
/// no finite point, none within max_radius_m): its matrix of zeros would be at distance 1
/// from every other.
ScanContext make_scan_context(const data::Scan& scan, const ScanContextConfig& config);
std::vector<float> ring_key(const ScanContext& context);    ///< [rings]: row means
std::vector<float> sector_key(const ScanContext& context);  ///< [sectors]: column means

struct Alignment {
  double distance = 1.0;  ///< In [0, 2]; 0 = the same up to rotation
  int shift = 0;  ///< Columns of `candidate` shifted right (yaw = shift * 360 / sectors deg)
};

/// The Scan Context distance of `query` and `candidate` (same shape), and the shift it takes.
Alignment distance(const ScanContext& query, const ScanContext& candidate,
                   const ScanContextConfig& config);

/// 1 - mean cosine similarity of the non-empty column pairs of `query` and `candidate`
/// shifted by `shift` (the distance at one shift).
double distance_at_shift(const ScanContext& query, const ScanContext& candidate, int shift);

/// The yaw the alignment stands for: the rotation about z of `query`'s sensor frame in
/// `candidate`'s (that of T_candidate_query, counter-clockwise positive), in (-180, 180]
/// [deg]. A structure at azimuth theta in the candidate's frame is at theta - yaw in the
/// query's, where the alignment finds it `shift` columns to the right: yaw = -shift * 360 /
/// sectors, to one sector's width (6 deg by default) plus what the translation between the
/// two scans turns nearby structures by. Checked against the 17 real KITTI 00 loop pairs.
double relative_yaw_deg(const Alignment& alignment, const ScanContextConfig& config);

namespace detail {

/// Bound on |approximate_azimuth_deg - exact azimuth| used to decide when the fast sector is
/// certain [deg]: the polynomial is within 6.6e-4 deg (1.15e-5 rad); the margin is 15 times.
inline constexpr double kApproximateAzimuthError = 1e-2;

/// Azimuth of (x, y) in [0, 360) [deg] from a polynomial arctangent, within 6.6e-4 deg of
/// atan2's (checked over the whole circle by the tests).
double approximate_azimuth_deg(double x, double y);

/// The 1-based sector of point (x, y) exactly as the original computes it,
/// clamp(ceil(atan2-azimuth / 360 * sectors), 1, sectors): from the polynomial azimuth when
/// it is certain, from atan2 near a sector edge.
int sector_index(double x, double y, int sectors);

}  // namespace detail

}  // namespace lidarpr::scancontext
