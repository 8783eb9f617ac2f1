#pragma once
/// \file
/// A PNG of the training curves (OpenCV drawing, confined to curves.cpp): per-step loss
/// with a moving average, per-epoch loss, and validation Recall@1 with the share of
/// tuples that still violate the margin.

#include <filesystem>
#include <string>
#include <vector>

namespace lidarpr::train {

/// One plotted series: y over x; NaN values are skipped.
struct Curve {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
};

/// One panel of the figure.
struct CurvePanel {
  std::string title;
  std::vector<Curve> curves;
  std::string x_label;  ///< Axis titles, drawn under and beside the plot area
  std::string y_label;
};

/// Draws the panels side by side and writes a PNG to `path` atomically.
void write_curves_png(const std::filesystem::path& path, const std::vector<CurvePanel>& panels);

/// Trailing moving average over `window` values.
std::vector<double> moving_average(const std::vector<double>& values, std::size_t window);

}  // namespace lidarpr::train
