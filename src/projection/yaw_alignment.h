#pragma once
/// \file
/// A place model's re-ranking by the layout of its image, whatever the heading (YAML
/// `rerank`): the column shift of range and polar images (column_alignment.h), the rotation
/// search of BEV images (bev_rotation.h). One place for what describe (banks), eval (the
/// reranker) and recognition (the online describer) share: the kind a projection gets, its
/// parameters as banks store them, the signature of an image and the aligned comparison.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "bank/rerank_kind.h"
#include "projection/bev_rotation.h"
#include "projection/column_alignment.h"
#include "projection/rerank_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

using bank::RerankKind;

/// kColumnShift for range and polar images, kBevRotation for BEV; throws lidarpr::Error
/// naming `key` for the front view (neither its columns nor its rows turn with the yaw).
/// The functions below take those two kinds (another throws lidarpr::Error).
RerankKind rerank_kind(ProjectionKind kind, const char* key);

/// The parameters a bank stores for `kind` (those that shape its rows, and candidates).
std::vector<std::pair<std::string, double>> rerank_parameters(RerankKind kind,
                                                              const RerankConfig& config);
/// Throws lidarpr::Error naming the key (prefix `key`) when `config` cannot shape rows of
/// `kind` (too few sectors, bands, cells, rotations or candidates).
void check_rerank(RerankKind kind, const RerankConfig& config, const char* key);

/// The settings of `kind` read back from a bank's parameters (`parameter(name)` throws for a
/// missing one); checked, naming `what`.
RerankConfig rerank_config(RerankKind kind,
                           const std::function<double(const std::string&)>& parameter,
                           const char* what);

/// Floats per row of `kind` for images of `channels` channels.
std::size_t rerank_width(RerankKind kind, const RerankConfig& config, int channels);
/// The channels of rows `width` floats wide (throws when `width` is no row width of `kind`).
int rerank_channels(RerankKind kind, const RerankConfig& config, std::size_t width);

/// The row of a [channels, height, width] image.
std::vector<float> rerank_signature(RerankKind kind, const RerankConfig& config, const float* image,
                                    int channels, int height, int width);

struct YawAlignment {
  float distance = 2;  ///< [0, 2]
  double yaw_deg = 0;  ///< The query's yaw in the candidate's frame, (-180, 180]
};

/// The aligned distance of two rows (what ranks them; no yaw, so no projection needed).
float aligned_distance(RerankKind kind, const RerankConfig& config, const float* query,
                       const float* candidate, int channels);

/// The aligned comparison of two rows of images of `projection`, with the yaw.
YawAlignment align_rows(RerankKind kind, const RerankConfig& config, const float* query,
                        const float* candidate, int channels, ProjectionKind projection);

}  // namespace lidarpr::projection
