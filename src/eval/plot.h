#pragma once
/// \file
/// PNG figures drawn with OpenCV (no Python needed): precision-recall curves with axes,
/// ticks, labels and a legend (one evaluation, or several overlaid like the paper's
/// Figure 4) and a top-down trajectory map with each query coloured correct / wrong /
/// no revisit (like the paper's Figure 3).

#include <filesystem>
#include <string>
#include <vector>

#include "bank/bank.h"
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
                              const bank::DescriptorBank& queries,
                              const bank::DescriptorBank& database);

void plot_trajectory(const std::filesystem::path& png, const std::string& title,
                     const EvaluationResult& result, const bank::DescriptorBank& queries,
                     const bank::DescriptorBank& database);

/// A loop closure between trajectory frames `from` (the query) and `to` (the place it closed
/// with), indices into the positions of render_loop_closures.
struct LoopEdge {
  std::size_t from = 0, to = 0;
  bool correct = false;  ///< The ground truth calls it a revisit
};

/// PNG bytes of a trajectory (grey line, x-y of the world frame, equal axes) with loop
/// closures drawn as edges: green when true, red when false.
std::string render_loop_closures(const std::string& title,
                                 const std::vector<Eigen::Vector3d>& positions,
                                 const std::vector<LoopEdge>& edges);

void plot_loop_closures(const std::filesystem::path& png, const std::string& title,
                        const std::vector<Eigen::Vector3d>& positions,
                        const std::vector<LoopEdge>& edges);

/// One path of render_trajectories.
struct LabelledPath {
  std::string label;
  std::vector<Eigen::Vector3d> positions;
};

/// PNG bytes of several estimates of one trajectory overlaid (x-y, equal axes): the first
/// (the ground truth) grey with the loop closures drawn on it as render_loop_closures does,
/// the others in their own colours (at most 4 paths). Throws lidarpr::Error for no path.
std::string render_trajectories(const std::string& title, const std::vector<LabelledPath>& paths,
                                const std::vector<LoopEdge>& edges);

void plot_trajectories(const std::filesystem::path& png, const std::string& title,
                       const std::vector<LabelledPath>& paths, const std::vector<LoopEdge>& edges);

}  // namespace lidarpr::eval
