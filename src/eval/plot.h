#pragma once
/// \file
/// PNG figures drawn with OpenCV (no Python needed): precision-recall curves with axes,
/// ticks, labels and a legend (one evaluation, or several overlaid like the paper's
/// Figure 4) and a top-down trajectory map with each query coloured correct / wrong /
/// no revisit (like the paper's Figure 3).

#include <filesystem>
#include <string>
#include <vector>

#include "eval/bank.h"
#include "eval/evaluate.h"
#include "eval/metrics.h"

namespace lidarpr::eval {

struct PlotCurve {
  std::string label;
  std::vector<double> recall;     ///< x, in [0, 1]
  std::vector<double> precision;  ///< y, in [0, 1]
};

/// The points of `curve`, labelled.
PlotCurve curve_for_plot(std::string label, const PrCurve& curve);

/// PNG bytes of a precision-recall figure; throws lidarpr::Error for an empty curve list.
std::string render_pr_curves(const std::string& title, const std::vector<PlotCurve>& curves);

/// Writes render_pr_curves() to `png` atomically.
void plot_pr_curves(const std::filesystem::path& png, const std::string& title,
                    const std::vector<PlotCurve>& curves);

/// PNG bytes of the trajectory map (x-y plane of the world frame, metres, equal axes):
/// database frames grey, queries green (top-1 correct), red (wrong) or blue (no revisit
/// in their database).
std::string render_trajectory(const std::string& title, const EvaluationResult& result,
                              const DescriptorBank& queries, const DescriptorBank& database);

void plot_trajectory(const std::filesystem::path& png, const std::string& title,
                     const EvaluationResult& result, const DescriptorBank& queries,
                     const DescriptorBank& database);

}  // namespace lidarpr::eval
