#include "experiment/dataset_stats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/distribution.h"
#include "core/error.h"
#include "core/progress.h"
#include "data/open_sequence.h"
#include "data/sequence.h"

namespace lidarpr::experiment {
namespace {

using projection::DatasetStatistics;
using projection::Statistic;

bool is_count(Statistic s) {
  return s == Statistic::kPoints || s == Statistic::kRoiPoints;
}
bool is_share(Statistic s) {
  return s == Statistic::kRoiShare || s == Statistic::kRoiAboveZero ||
         s == Statistic::kBevOccupancy || s == Statistic::kPolarOccupancy ||
         s == Statistic::kRangeDepthEdges;
}

// Counts in thousands, shares in percent, distributions as they are.
std::string format_value(Statistic s, double v) {
  if (is_count(s)) return fmt::format("{:.1f}k", v / 1000.0);
  if (is_share(s)) return fmt::format("{:.1f}%", 100.0 * v);
  return fmt::format("{:.3f}", v);
}

std::string mean_and_std(Statistic s, const std::vector<float>& values) {
  if (values.empty()) return "-";
  const MeanStd m = mean_std(values);
  return format_value(s, m.mean) + " / " + format_value(s, m.std);
}

std::string table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> widths(header.size(), 0);
  for (std::size_t c = 0; c < header.size(); ++c) widths[c] = header[c].size();
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) widths[c] = std::max(widths[c], row[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::string out;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      out += c == 0 ? fmt::format("{:<{}}", cells[c], widths[c])
                    : fmt::format("  {:>{}}", cells[c], widths[c]);
    }
    return out + "\n";
  };
  std::string out = line(header);  // cells: mean / std
  std::size_t total = 0;
  for (const auto w : widths) total += w + 2;
  out += std::string(total - 2, '-') + "\n";
  for (const auto& row : rows) out += line(row);
  return out;
}

nlohmann::json summary_json(const DatasetStatistics& statistics) {
  nlohmann::json out{{"label", statistics.label}, {"scans", statistics.scans}};
  for (const auto s : projection::all_statistics()) {
    const auto& values = statistics.of(s);
    const MeanStd m = mean_std(values);
    out["statistics"][projection::statistic_key(s)] = {
        {"mean", m.mean}, {"std", m.std}, {"count", values.size()}};
  }
  return out;
}

nlohmann::json report_json(const DatasetStatsReport& report) {
  nlohmann::json out{{"source", report.source}, {"sequences", nlohmann::json::array()}};
  for (const auto& sequence : report.sequences) out["sequences"].push_back(summary_json(sequence));
  out["all"] = summary_json(report.all);
  return out;
}

}  // namespace

DatasetStatsReport measure_dataset(const ExperimentConfig& config,
                                   const projection::PreprocessConfig& preprocess,
                                   const projection::StatisticsOptions& options,
                                   const std::vector<std::string>& sequences, int threads,
                                   std::string source) {
  const auto& names = sequences.empty() ? config.dataset.sequences : sequences;
  if (names.empty()) {
    fail("{}: dataset.sequences is empty: list the sequences to measure, or pass --sequence NAME",
         source);
  }
  DatasetStatsReport report;
  report.source = std::move(source);
  report.all.label = "all";
  for (const auto& name : names) {
    const auto sequence = data::open_sequence(config.dataset, name);
    if (sequence->empty()) fail("{}: sequence {} has no frames to measure", report.source, name);
    const projection::ScanStatistician statistician(preprocess, sequence->sensor(), options);
    const auto frames = projection::evenly_spaced_frames(sequence->size(), options.frames);
    ProgressBar progress("stats " + sequence->id(), frames.size(), config.output.progress,
                         config.output.progress_interval);
    report.sequences.push_back(projection::measure_sequence(*sequence, statistician, threads,
                                                            [&] { progress.advance(); }));
    report.all.merge(report.sequences.back());
  }
  return report;
}

std::string statistics_table(const DatasetStatsReport& report) {
  std::vector<const DatasetStatistics*> columns;
  for (const auto& sequence : report.sequences) columns.push_back(&sequence);
  if (report.sequences.size() > 1) columns.push_back(&report.all);
  std::vector<std::string> header{"statistic", "a value per"};
  for (const auto* column : columns) {
    header.push_back(fmt::format("{} ({} scans)", column->label, column->scans));
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto s : projection::all_statistics()) {
    std::vector<std::string> row{projection::statistic_label(s), projection::statistic_unit(s)};
    for (const auto* column : columns) row.push_back(mean_and_std(s, column->of(s)));
    rows.push_back(std::move(row));
  }
  return table(header, rows);
}

std::string comparison_table(const DatasetStatsReport& a, const DatasetStatsReport& b) {
  const std::vector<std::string> header{"statistic",
                                        "a value per",
                                        fmt::format("{} ({} scans)", a.source, a.all.scans),
                                        fmt::format("{} ({} scans)", b.source, b.all.scans),
                                        "means differ by",
                                        "KS"};
  std::vector<std::vector<std::string>> rows;
  for (const auto s : projection::all_statistics()) {
    const auto &va = a.all.of(s), &vb = b.all.of(s);
    std::string difference = "-", ks = "-";
    if (!va.empty() && !vb.empty()) {
      const double ma = mean_std(va).mean, mb = mean_std(vb).mean;
      if (std::abs(ma) > 1e-12)
        difference = fmt::format("{:+.0f}%", 100.0 * (mb - ma) / std::abs(ma));
      ks = fmt::format("{:.3f}", ks_statistic(va, vb));
    }
    rows.push_back({projection::statistic_label(s), projection::statistic_unit(s),
                    mean_and_std(s, va), mean_and_std(s, vb), difference, ks});
  }
  return table(header, rows);
}

void write_statistics_json(const std::filesystem::path& path, const DatasetStatsReport& a,
                           const DatasetStatsReport* b) {
  nlohmann::json out{{"datasets", nlohmann::json::array({report_json(a)})}};
  if (b != nullptr) {
    out["datasets"].push_back(report_json(*b));
    for (const auto s : projection::all_statistics()) {
      const auto &va = a.all.of(s), &vb = b->all.of(s);
      out["ks"][projection::statistic_key(s)] =
          va.empty() || vb.empty() ? nlohmann::json() : nlohmann::json(ks_statistic(va, vb));
    }
  }
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  atomic_write_file(path, out.dump(2) + "\n");
}

}  // namespace lidarpr::experiment
