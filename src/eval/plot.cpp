#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#if LIDARPR_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/error.h"

namespace lidarpr::eval {

PlotCurve curve_for_plot(std::string label, const PrCurve& curve) {
  PlotCurve out;
  out.label = fmt::format("{} (max-F1 {:.3f}, AUC {:.3f})", label, curve.best.f1, curve.auc);
  for (const PrPoint& p : curve.points) {
    out.recall.push_back(p.recall);
    out.precision.push_back(p.precision);
  }
  return out;
}

#if LIDARPR_HAVE_OPENCV

namespace {

constexpr int kWidth = 900, kHeight = 700;
constexpr int kLeft = 90, kRight = 30, kTop = 60, kBottom = 80;
const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

/// Distinct colours (BGR): matplotlib's tab10, then the light shades of tab20, so up to 20
/// curves never share a colour.
const cv::Scalar kPalette[] = {{180, 119, 31},  {14, 127, 255},  {44, 160, 44},   {40, 39, 214},
                               {189, 103, 148}, {75, 86, 140},   {194, 119, 227}, {127, 127, 127},
                               {34, 189, 188},  {207, 190, 23},  {232, 199, 174}, {120, 187, 255},
                               {138, 223, 152}, {150, 152, 255}, {213, 176, 197}, {148, 156, 196},
                               {210, 182, 247}, {199, 199, 199}, {141, 219, 219}, {229, 218, 158}};

/// Line styles as on/off dash lengths [px] along the curve; {0, 0} is solid.
struct LineStyle {
  double on = 0, off = 0;
};
const LineStyle kStyles[] = {{0, 0}, {14, 7}, {3, 5}, {14, 5}};

/// Curve c's colour and style: every curve its own colour, and the style changes from one
/// curve to the next, so neighbours in the legend differ twice over.
cv::Scalar curve_colour(std::size_t c) {
  return kPalette[c % std::size(kPalette)];
}
LineStyle curve_style(std::size_t c) {
  return kStyles[c % std::size(kStyles)];
}

/// A polyline in `style` (dashes measured along the whole path, so they run on across
/// vertices).
void draw_styled(cv::Mat& image, const std::vector<cv::Point>& points, const cv::Scalar& colour,
                 LineStyle style, int thickness) {
  if (points.size() < 2) return;
  if (style.on <= 0) {
    cv::polylines(image, points, false, colour, thickness, cv::LINE_AA);
    return;
  }
  const double period = style.on + style.off;
  double phase = 0;  // position within the current dash period
  for (std::size_t i = 1; i < points.size(); ++i) {
    const cv::Point2d a = points[i - 1], b = points[i];
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    double at = 0;
    while (at < length) {
      const bool drawing = phase < style.on;
      const double step = std::min(length - at, drawing ? style.on - phase : period - phase);
      if (drawing) {
        const cv::Point2d from = a + (b - a) * (at / length),
                          to = a + (b - a) * ((at + step) / length);
        cv::line(image, cv::Point(cvRound(from.x), cvRound(from.y)),
                 cv::Point(cvRound(to.x), cvRound(to.y)), colour, thickness, cv::LINE_AA);
      }
      at += step;
      phase = std::fmod(phase + step, period);
    }
  }
}

/// Maps data coordinates to pixels of the plot area.
struct Frame {
  double x0, x1, y0, y1;
  cv::Point to_pixel(double x, double y) const {
    const double u = kLeft + (x - x0) / (x1 - x0) * (kWidth - kLeft - kRight);
    const double v = kHeight - kBottom - (y - y0) / (y1 - y0) * (kHeight - kTop - kBottom);
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }
};

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.5,
              bool centred = false, const cv::Scalar& colour = kBlack) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  if (centred) at.x -= size.width / 2;
  cv::putText(image, text, at, kFont, scale, colour, 1, cv::LINE_AA);
}

/// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `count` ticks.
double tick_step(double range, int count) {
  const double raw = range / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

std::string tick_label(double value, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return fmt::format("{:.{}f}", value, decimals);
}

/// Axes with grid, ticks, labels and title.
void draw_axes(cv::Mat& image, const Frame& f, const std::string& title, const std::string& x_label,
               const std::string& y_label) {
  const double x_step = tick_step(f.x1 - f.x0, 8), y_step = tick_step(f.y1 - f.y0, 8);
  for (double x = std::ceil(f.x0 / x_step) * x_step; x <= f.x1 + 1e-9 * x_step; x += x_step) {
    cv::line(image, f.to_pixel(x, f.y0), f.to_pixel(x, f.y1), kGrid, 1);
    cv::line(image, f.to_pixel(x, f.y0), f.to_pixel(x, f.y0) + cv::Point(0, 6), kBlack, 1);
    put_text(image, tick_label(x, x_step), f.to_pixel(x, f.y0) + cv::Point(0, 24), 0.45, true);
  }
  for (double y = std::ceil(f.y0 / y_step) * y_step; y <= f.y1 + 1e-9 * y_step; y += y_step) {
    cv::line(image, f.to_pixel(f.x0, y), f.to_pixel(f.x1, y), kGrid, 1);
    cv::line(image, f.to_pixel(f.x0, y), f.to_pixel(f.x0, y) - cv::Point(6, 0), kBlack, 1);
    // Right-aligned next to the axis, clear of the rotated axis label.
    const std::string text = tick_label(y, y_step);
    int baseline = 0;
    const int width = cv::getTextSize(text, kFont, 0.45, 1, &baseline).width;
    put_text(image, text, f.to_pixel(f.x0, y) + cv::Point(-10 - width, 5), 0.45);
  }
  cv::rectangle(image, f.to_pixel(f.x0, f.y1), f.to_pixel(f.x1, f.y0), kBlack, 1);
  put_text(image, title, {kWidth / 2, kTop - 25}, 0.65, true);
  put_text(image, x_label, {kLeft + (kWidth - kLeft - kRight) / 2, kHeight - 25}, 0.6, true);
  // Rotated y label: draw horizontally on a strip and rotate it into place.
  int baseline = 0;
  const cv::Size size = cv::getTextSize(y_label, kFont, 0.6, 1, &baseline);
  cv::Mat strip(size.height + baseline + 4, size.width + 4, CV_8UC3, kWhite);
  cv::putText(strip, y_label, {2, size.height + 2}, kFont, 0.6, kBlack, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int top = kTop + (kHeight - kTop - kBottom - rotated.rows) / 2;
  if (top >= 0 && top + rotated.rows <= kHeight)
    rotated.copyTo(image(cv::Rect(10, top, rotated.cols, rotated.rows)));
}

/// Legend box with one coloured marker per entry, in the lower-left of the plot area.
void draw_legend(cv::Mat& image, const std::vector<std::pair<std::string, cv::Scalar>>& entries,
                 bool lines, cv::Point corner) {
  int width = 0;
  for (const auto& [label, colour] : entries) {
    int baseline = 0;
    width = std::max(width, cv::getTextSize(label, kFont, 0.5, 1, &baseline).width);
  }
  const int row = 22, height = row * static_cast<int>(entries.size()) + 10;
  const cv::Rect box(corner.x, corner.y - height, width + 60, height);
  cv::rectangle(image, box, kWhite, cv::FILLED);
  cv::rectangle(image, box, kBlack, 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = box.y + 18 + row * static_cast<int>(i);
    if (lines) {
      cv::line(image, {box.x + 8, y - 5}, {box.x + 38, y - 5}, entries[i].second, 2, cv::LINE_AA);
    } else {
      cv::circle(image, {box.x + 23, y - 5}, 5, entries[i].second, cv::FILLED, cv::LINE_AA);
    }
    put_text(image, entries[i].first, {box.x + 46, y});
  }
}

std::string encode_png(const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) fail("OpenCV could not encode a PNG image");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

std::string render_pr_curves(const std::string& title, const std::vector<PlotCurve>& curves) {
  if (curves.empty()) fail("a precision-recall plot needs at least one curve");
  cv::Mat plot(kHeight, kWidth, CV_8UC3, kWhite);
  const Frame f{0.0, 1.0, 0.0, 1.02};
  draw_axes(plot, f, title, "Recall", "Precision");
  for (std::size_t c = 0; c < curves.size(); ++c) {
    std::vector<cv::Point> points;
    for (std::size_t i = 0; i < curves[c].recall.size(); ++i) {
      points.push_back(f.to_pixel(curves[c].recall[i], curves[c].precision[i]));
    }
    draw_styled(plot, points, curve_colour(c), curve_style(c), 2);
  }
  // The legend in a band of its own below the axes: never over a curve, however many.
  constexpr int kRow = 22;
  cv::Mat band(kRow * static_cast<int>(curves.size()) + 16, kWidth, CV_8UC3, kWhite);
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const int y = 18 + kRow * static_cast<int>(c);
    draw_styled(band, {{kLeft, y - 5}, {kLeft + 44, y - 5}}, curve_colour(c), curve_style(c), 2);
    put_text(band, curves[c].label, {kLeft + 54, y});
  }
  cv::Mat image;
  cv::vconcat(plot, band, image);
  return encode_png(image);
}

void plot_pr_curves(const std::filesystem::path& png, const std::string& title,
                    const std::vector<PlotCurve>& curves) {
  atomic_write_file(png, render_pr_curves(title, curves));
}

namespace {

/// A frame with equal scale on both axes around `positions` (x, y of the world frame):
/// the shorter extent grows to the plot area's aspect ratio.
Frame map_frame(const std::vector<Eigen::Vector3d>& positions) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : positions) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  if (x0 > x1) fail("a trajectory map needs at least one pose");
  const double aspect = double(kWidth - kLeft - kRight) / double(kHeight - kTop - kBottom);
  double w = std::max(x1 - x0, 1.0) * 1.05, h = std::max(y1 - y0, 1.0) * 1.05;
  if (w / h > aspect)
    h = w / aspect;
  else
    w = h * aspect;
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  return Frame{cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2};
}

}  // namespace

std::string render_trajectory(const std::string& title, const EvaluationResult& result,
                              const bank::DescriptorBank& queries,
                              const bank::DescriptorBank& database) {
  std::vector<Eigen::Vector3d> all = queries.positions();
  if (&database != &queries) {
    for (const auto& p : database.positions()) all.push_back(p);
  }
  const Frame f = map_frame(all);
  cv::Mat image(kHeight, kWidth, CV_8UC3, kWhite);
  draw_axes(image, f, title, "x [m]", "y [m]");
  const cv::Scalar grey(170, 170, 170), green(60, 170, 40), red(40, 40, 220), blue(200, 120, 30);
  for (const auto& pose : database.poses) {
    cv::circle(image, f.to_pixel(pose.translation().x(), pose.translation().y()), 1, grey,
               cv::FILLED);
  }
  std::size_t correct = 0, wrong = 0, none = 0;
  for (std::size_t i = 0; i < result.outcomes.size(); ++i) {
    const QueryOutcome& o = result.outcomes[i];
    const auto& t = queries.poses[result.query_rows[i]].translation();
    const cv::Scalar& colour = !o.has_positive ? blue : (o.correct ? green : red);
    (!o.has_positive ? none : (o.correct ? correct : wrong)) += 1;
    cv::circle(image, f.to_pixel(t.x(), t.y()), 2, colour, cv::FILLED, cv::LINE_AA);
  }
  draw_legend(image,
              {{fmt::format("correct ({})", correct), green},
               {fmt::format("wrong ({})", wrong), red},
               {fmt::format("no revisit ({})", none), blue},
               {"database", grey}},
              false, f.to_pixel(f.x0, f.y0) + cv::Point(10, -10));
  return encode_png(image);
}

void plot_trajectory(const std::filesystem::path& png, const std::string& title,
                     const EvaluationResult& result, const bank::DescriptorBank& queries,
                     const bank::DescriptorBank& database) {
  atomic_write_file(png, render_trajectory(title, result, queries, database));
}

namespace {

/// Draws the closures between `positions` (green true, red false); returns {true, false}.
std::pair<std::size_t, std::size_t> draw_closures(cv::Mat& image, const Frame& f,
                                                  const std::vector<Eigen::Vector3d>& positions,
                                                  const std::vector<LoopEdge>& edges) {
  const cv::Scalar green(60, 170, 40), red(40, 40, 220);
  std::size_t correct = 0, wrong = 0;
  for (const LoopEdge& edge : edges) {
    if (edge.from >= positions.size() || edge.to >= positions.size()) {
      fail("loop edge {} -> {} names a frame beyond the {} of the trajectory", edge.from, edge.to,
           positions.size());
    }
    const auto& a = positions[edge.from];
    const auto& b = positions[edge.to];
    cv::line(image, f.to_pixel(a.x(), a.y()), f.to_pixel(b.x(), b.y()), edge.correct ? green : red,
             2, cv::LINE_AA);
    (edge.correct ? correct : wrong) += 1;
  }
  return {correct, wrong};
}

void draw_path(cv::Mat& image, const Frame& f, const std::vector<Eigen::Vector3d>& positions,
               const cv::Scalar& colour) {
  std::vector<cv::Point> path;
  for (const auto& p : positions) path.push_back(f.to_pixel(p.x(), p.y()));
  cv::polylines(image, path, false, colour, 2, cv::LINE_AA);
}

}  // namespace

std::string render_loop_closures(const std::string& title,
                                 const std::vector<Eigen::Vector3d>& positions,
                                 const std::vector<LoopEdge>& edges) {
  return render_trajectories(title, {{"trajectory", positions}}, edges);
}

void plot_loop_closures(const std::filesystem::path& png, const std::string& title,
                        const std::vector<Eigen::Vector3d>& positions,
                        const std::vector<LoopEdge>& edges) {
  atomic_write_file(png, render_loop_closures(title, positions, edges));
}

std::string render_trajectories(const std::string& title, const std::vector<LabelledPath>& paths,
                                const std::vector<LoopEdge>& edges) {
  // Grey for the first path (the closures are drawn on it), then orange, blue and purple:
  // told apart from the green and red of the closures.
  const std::vector<cv::Scalar> colours{
      {150, 150, 150}, {0, 140, 255}, {200, 110, 20}, {160, 50, 150}};
  if (paths.empty() || paths.size() > colours.size()) {
    fail("a trajectory figure draws 1 to {} paths, got {}", colours.size(), paths.size());
  }
  std::vector<Eigen::Vector3d> everything;
  for (const auto& path : paths) {
    everything.insert(everything.end(), path.positions.begin(), path.positions.end());
  }
  const Frame f = map_frame(everything);
  cv::Mat image(kHeight, kWidth, CV_8UC3, kWhite);
  draw_axes(image, f, title, "x [m]", "y [m]");
  for (std::size_t i = paths.size(); i-- > 0;) draw_path(image, f, paths[i].positions, colours[i]);
  const auto [correct, wrong] = draw_closures(image, f, paths.front().positions, edges);
  std::vector<std::pair<std::string, cv::Scalar>> legend{
      {fmt::format("true closure ({})", correct), {60, 170, 40}},
      {fmt::format("false closure ({})", wrong), {40, 40, 220}}};
  for (std::size_t i = 0; i < paths.size(); ++i) legend.emplace_back(paths[i].label, colours[i]);
  draw_legend(image, legend, false, f.to_pixel(f.x0, f.y0) + cv::Point(10, -10));
  return encode_png(image);
}

void plot_trajectories(const std::filesystem::path& png, const std::string& title,
                       const std::vector<LabelledPath>& paths, const std::vector<LoopEdge>& edges) {
  atomic_write_file(png, render_trajectories(title, paths, edges));
}

#else  // a build without OpenCV draws nothing: the numbers are in the CSV / JSON beside

namespace {
constexpr const char* kInstead = "the figures are in the CSV and JSON files; build with OpenCV";
constexpr const char* kPlots = "PNG plots and maps (pr_curve.png, trajectory.png, ...)";
}  // namespace

std::string render_pr_curves(const std::string&, const std::vector<PlotCurve>&) {
  build::fail_without("OpenCV", "drawing a precision-recall plot", kInstead);
}

void plot_pr_curves(const std::filesystem::path&, const std::string&,
                    const std::vector<PlotCurve>&) {
  build::warn_once_without("OpenCV", kPlots);
}

std::string render_trajectory(const std::string&, const EvaluationResult&,
                              const bank::DescriptorBank&, const bank::DescriptorBank&) {
  build::fail_without("OpenCV", "drawing a trajectory map", kInstead);
}

void plot_trajectory(const std::filesystem::path&, const std::string&, const EvaluationResult&,
                     const bank::DescriptorBank&, const bank::DescriptorBank&) {
  build::warn_once_without("OpenCV", kPlots);
}

std::string render_loop_closures(const std::string&, const std::vector<Eigen::Vector3d>&,
                                 const std::vector<LoopEdge>&) {
  build::fail_without("OpenCV", "drawing a loop-closure map", kInstead);
}

void plot_loop_closures(const std::filesystem::path&, const std::string&,
                        const std::vector<Eigen::Vector3d>&, const std::vector<LoopEdge>&) {
  build::warn_once_without("OpenCV", kPlots);
}

std::string render_trajectories(const std::string&, const std::vector<LabelledPath>&,
                                const std::vector<LoopEdge>&) {
  build::fail_without("OpenCV", "drawing a trajectory figure", kInstead);
}

void plot_trajectories(const std::filesystem::path&, const std::string&,
                       const std::vector<LabelledPath>&, const std::vector<LoopEdge>&) {
  build::warn_once_without("OpenCV", kPlots);
}

#endif

}  // namespace lidarpr::eval
