#pragma once
/// \file
/// Yaw by rotation search on bird's-eye-view images: a turn of the sensor about its
/// vertical axis rotates its BEV image about the sensor, so the rotation that best aligns
/// two images is their relative yaw, and the aligned distance compares two places whatever
/// their headings (the layout a place model's orderless pooling drops).
///
/// An image's rotation signature: its pixels averaged into cells x cells cells, only those
/// within the disk inscribed in the image kept (a rotation keeps the disk, not the corners),
/// each channel standardised over them. Two signatures are compared at `rotations` yaws
/// evenly spaced over the turn: the query's signature turned by the yaw (each cell takes the
/// cell its centre turns back into, nearest neighbour) against the candidate's, as 1 - the
/// cosine of the two; the smallest over the yaws is the distance, in [0, 2], and its yaw the
/// query's yaw in the candidate's frame. Columns run along +x and rows along -y, the BEV's
/// orientation (projection/projector.h).

#include <cstddef>
#include <vector>

namespace lidarpr::projection {

struct BevRotationConfig {
  int cells = 16;      ///< Cells along each side of the signature
  int rotations = 36;  ///< Yaws searched (10 degrees apart)
};

/// Throws lidarpr::Error naming the key (prefix `key`) for cells below 2 or rotations below 1.
void check_bev_rotation(const BevRotationConfig& config, const char* key);

/// Values of one signature: channels x cells x cells (cells outside the disk hold 0).
std::size_t bev_signature_size(const BevRotationConfig& config, int channels);

/// The rotation signature of a [channels, height, width] float32 BEV image. Throws
/// lidarpr::Error for an image smaller than cells x cells.
std::vector<float> bev_signature(const float* image, int channels, int height, int width,
                                 const BevRotationConfig& config);

struct BevAlignment {
  float distance = 2;  ///< [0, 2]
  double yaw_deg = 0;  ///< The query's yaw in the candidate's frame, (-180, 180]
};

BevAlignment align_bev(const float* query, const float* candidate, const BevRotationConfig& config,
                       int channels);

}  // namespace lidarpr::projection
