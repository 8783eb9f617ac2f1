#pragma once
/// \file
/// Several sequences as one training pool: their frames (poses, times, ids) and their
/// images concatenated in order, so that the single-pool rules of tuples.h, mining.h and
/// validation.h apply across sequences unchanged. Torch-free.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "data/ground_truth.h"
#include "train/frame_source.h"

namespace lidarpr::train {

/// Frame ids of the s-th sequence are shifted by s times this: far beyond any temporal
/// exclusion window, so two frames of different sequences are never "the same pass".
inline constexpr std::int64_t kSequenceIdStride = std::int64_t{1} << 40;

/// Without a shared world frame, the s-th sequence's positions are moved s times this
/// along x [m]: farther than any negative threshold, so frames of different sequences are
/// negatives of each other and never positives (their poses are not comparable).
inline constexpr double kSequenceSeparationM = 1.0e7;

/// The frames of `sequences`, in order, as one pool: frame ids shifted by kSequenceIdStride
/// per sequence and, unless `shared_frame`, positions moved kSequenceSeparationM apart.
/// Throws lidarpr::Error when a sequence's arrays differ in length.
data::FrameSet join_sequences(const std::vector<data::FrameSet>& sequences, bool shared_frame);

/// Frames `rows` of `frames`, in that order (a pool without the frames a config leaves out).
data::FrameSet select_frames(const data::FrameSet& frames, const std::vector<std::size_t>& rows);

/// Frames `rows` of another source, in that order: index i reads frame rows[i] of `inner`
/// (which must outlive this). Pairs with select_frames() over the same rows.
class SubsetFrameSource : public FrameSource {
 public:
  /// Throws lidarpr::Error when a row is beyond `inner`.
  SubsetFrameSource(const FrameSource& inner, std::vector<std::size_t> rows);

  std::size_t size() const override { return rows_.size(); }
  ImageShape shape() const override { return inner_.shape(); }
  void read(std::size_t index, double yaw_rad, float* out) const override;
  void read_perturbed(std::size_t index, double yaw_rad, const PointPerturbation& points,
                      float* out) const override;

 private:
  std::size_t row(std::size_t index) const;

  const FrameSource& inner_;
  std::vector<std::size_t> rows_;
};

/// Frames of several sources read as one: index i < parts[0].size() is frame i of the first
/// part, the next ones of the second, and so on.
class ConcatFrameSource : public FrameSource {
 public:
  /// The parts must outlive this, and all have one shape (throws lidarpr::Error otherwise).
  explicit ConcatFrameSource(std::vector<const FrameSource*> parts);

  std::size_t size() const override { return offsets_.back(); }
  ImageShape shape() const override { return shape_; }
  void read(std::size_t index, double yaw_rad, float* out) const override;
  void read_perturbed(std::size_t index, double yaw_rad, const PointPerturbation& points,
                      float* out) const override;

 private:
  /// The part holding pool frame `index`, and the frame's index within it.
  std::pair<const FrameSource*, std::size_t> locate(std::size_t index) const;

  std::vector<const FrameSource*> parts_;
  std::vector<std::size_t> offsets_;  ///< offsets_[p] = first index of part p; back() = size
  ImageShape shape_;
};

}  // namespace lidarpr::train
