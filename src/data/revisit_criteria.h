#pragma once
/// \file
/// When two frames show the same place (a revisit). A plain struct so that the config
/// library can bind it without linking the data module (YAML section
/// `dataset.ground_truth`); the search itself is in data/ground_truth.h.

namespace lidarpr::data {

struct RevisitCriteria {
  /// A database frame is a positive of a query when their positions are closer than this
  /// [m] (the paper's tau = 5 m).
  double distance_m = 5.0;
  /// Distance in x, y only (2-D), ignoring height; false = 3-D distance.
  bool planar = false;
  /// Within one sequence: database frames whose frame id differs from the query's by at
  /// most this many frames are not positives (they are the same pass, not a revisit).
  int exclude_frames = 0;
  /// Within one sequence: database frames closer in time than or as close as this [s]
  /// are not positives. 0 = no time window.
  double exclude_seconds = 0.0;
};

}  // namespace lidarpr::data
