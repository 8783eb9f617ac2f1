#pragma once
/// \file
/// Yaw by column shift on the projections whose columns are azimuth (range, polar): a
/// turn of the sensor about its vertical axis shifts such an image's columns circularly,
/// so the shift that best aligns two images' columns is their relative yaw, and the
/// aligned distance compares two places whatever their headings. The layout the orderless
/// pooling of a place model drops (a revisit in reverse is the same columns, shifted half
/// a turn).
///
/// An image's column signature: its W columns averaged into `sectors` sectors and its H
/// rows into `bands` bands, each channel standardised over the whole signature (zero mean,
/// unit variance: the channels' scales differ); sector j holds channels x bands values.
/// Two signatures are compared as Scan Context compares its matrices (Kim and Kim, IROS
/// 2018): for each circular shift s, the mean over sectors of 1 - cos(query sector j,
/// candidate sector j + s), sectors of zero norm skipped; the smallest over s is the
/// distance, in [0, 2], and its s the yaw.

#include <cstddef>
#include <vector>

#include "projection/types.h"

namespace lidarpr::projection {

struct ColumnAlignmentConfig {
  int sectors = 60;  ///< Azimuth sectors (6 degrees each); at most the image's width
  int bands = 4;     ///< Row bands per sector; at most the image's height
};

/// Throws lidarpr::Error naming the key (prefix `key`) for sectors or bands below 1.
void check_column_alignment(const ColumnAlignmentConfig& config, const char* key);

/// Throws lidarpr::Error naming `key` when the columns of `kind` images are not azimuth (bev,
/// front): a yaw by column shift needs range or polar images.
void require_azimuth_columns(ProjectionKind kind, const char* key);

/// Values of one signature: sectors x channels x bands.
std::size_t column_signature_size(const ColumnAlignmentConfig& config, int channels);

/// The column signature of a [channels, height, width] float32 image (row-major planes).
/// Throws lidarpr::Error when the image is narrower than `sectors` or lower than `bands`.
std::vector<float> column_signature(const float* image, int channels, int height, int width,
                                    const ColumnAlignmentConfig& config);

struct ColumnAlignment {
  float distance = 0;  ///< [0, 2]; 2 when no sector of either signature holds anything
  int shift = 0;       ///< Candidate sector j + shift matches query sector j
};

/// The aligned distance of two signatures of `channels` channels.
ColumnAlignment align_columns(const float* query, const float* candidate,
                              const ColumnAlignmentConfig& config, int channels);

/// The query's yaw in the candidate's frame [deg, (-180, 180]] that `shift` means for images
/// of `kind` (range: azimuth decreases with the column; polar: it increases). Throws for a
/// kind whose columns are not azimuth (bev, front).
double shift_to_yaw_deg(int shift, const ColumnAlignmentConfig& config, ProjectionKind kind);

}  // namespace lidarpr::projection
