#pragma once
/// \file
/// A preview picture of one scan's projections (like the paper's Figure 1): one row per
/// projection with each channel in grey and the composite (first three channels as
/// R, G, B), each tile labelled.

#include <filesystem>
#include <vector>

#include "projection/projector.h"

namespace lidarpr::projection {

struct PreviewTile {
  ProjectionSpec spec;
  Image image;
};

/// Writes the preview as PNG (atomically). Throws lidarpr::Error when it cannot be encoded
/// or written.
void write_preview_png(const std::vector<PreviewTile>& tiles, const std::filesystem::path& path);

}  // namespace lidarpr::projection
