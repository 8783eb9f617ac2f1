#pragma once
/// \file
/// `lidarpr dataset stats <config> [--compare <other>]`: the scan statistics of
/// projection/scan_statistics.h for every sequence of a config's dataset, as a table, and
/// the side-by-side comparison of two datasets with a two-sample Kolmogorov-Smirnov
/// statistic per statistic. Both datasets are measured with one preprocessing (the first
/// config's), so what differs is the data, not the pipeline.

#include <filesystem>
#include <string>
#include <vector>

#include "config/experiment_config.h"
#include "projection/scan_statistics.h"

namespace lidarpr::experiment {

struct DatasetStatsReport {
  std::string source;  ///< What was measured, e.g. the config file
  std::vector<projection::DatasetStatistics> sequences;
  projection::DatasetStatistics all;  ///< Every sequence pooled (label "all")
};

/// Measures `sequences` (names of the config's dataset.sequences; all of them when empty)
/// with `preprocess` and `options`, on `threads` threads, with a progress bar per sequence.
DatasetStatsReport measure_dataset(const ExperimentConfig& config,
                                   const projection::PreprocessConfig& preprocess,
                                   const projection::StatisticsOptions& options,
                                   const std::vector<std::string>& sequences, int threads,
                                   std::string source);

/// One row per statistic, one column per sequence (and "all" when there are several):
/// mean and standard deviation.
std::string statistics_table(const DatasetStatsReport& report);

/// One row per statistic: mean and standard deviation of `a` and `b` (pooled), the
/// relative difference of the means and the KS statistic of the two distributions.
std::string comparison_table(const DatasetStatsReport& a, const DatasetStatsReport& b);

/// Every figure of the tables as JSON (mean, std, count per statistic; "ks" per statistic
/// when `b` is given), written atomically to `path`.
void write_statistics_json(const std::filesystem::path& path, const DatasetStatsReport& a,
                           const DatasetStatsReport* b);

}  // namespace lidarpr::experiment
