#include "train/session_pool.h"

#include <algorithm>

#include "core/error.h"

namespace lidarpr::train {

data::FrameSet join_sequences(const std::vector<data::FrameSet>& sequences, bool shared_frame) {
  data::FrameSet pool;
  // Headings travel when every part has them (a rigid shift apart keeps them).
  const bool headings = std::all_of(sequences.begin(), sequences.end(), [](const auto& part) {
    return part.headings.size() == part.size();
  });
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const data::FrameSet& part = sequences[s];
    if (part.times.size() != part.size() || part.frame_ids.size() != part.size()) {
      fail(
          "training sequence {} of {}: {} poses, {} timestamps, {} frame ids (expected equal "
          "counts)",
          s + 1, sequences.size(), part.size(), part.times.size(), part.frame_ids.size());
    }
    const Eigen::Vector3d shift(shared_frame ? 0.0 : static_cast<double>(s) * kSequenceSeparationM,
                                0.0, 0.0);
    for (std::size_t i = 0; i < part.size(); ++i) {
      pool.positions.push_back(part.positions[i] + shift);
      pool.times.push_back(part.times[i]);
      pool.frame_ids.push_back(part.frame_ids[i] +
                               static_cast<std::int64_t>(s) * kSequenceIdStride);
      if (headings) pool.headings.push_back(part.headings[i]);
    }
  }
  return pool;
}

ConcatFrameSource::ConcatFrameSource(std::vector<const FrameSource*> parts)
    : parts_(std::move(parts)) {
  LIDARPR_CHECK(!parts_.empty(), "ConcatFrameSource needs at least one part");
  shape_ = parts_.front()->shape();
  offsets_.push_back(0);
  for (std::size_t p = 0; p < parts_.size(); ++p) {
    const ImageShape s = parts_[p]->shape();
    if (s.channels != shape_.channels || s.height != shape_.height || s.width != shape_.width) {
      fail(
          "training sequence {} has images [{}, {}, {}] but the first has [{}, {}, {}] (one "
          "projection "
          "config for all)",
          p + 1, s.channels, s.height, s.width, shape_.channels, shape_.height, shape_.width);
    }
    offsets_.push_back(offsets_.back() + parts_[p]->size());
  }
}

std::pair<const FrameSource*, std::size_t> ConcatFrameSource::locate(std::size_t index) const {
  LIDARPR_CHECK(index < size(), "frame {} of a pool of {}", index, size());
  // offsets_ is ascending: the part is the last one starting at or before index.
  const auto next = std::upper_bound(offsets_.begin(), offsets_.end(), index);
  const std::size_t part = static_cast<std::size_t>(next - offsets_.begin()) - 1;
  return {parts_[part], index - offsets_[part]};
}

void ConcatFrameSource::read(std::size_t index, double yaw_rad, float* out) const {
  const auto [part, local] = locate(index);
  part->read(local, yaw_rad, out);
}

void ConcatFrameSource::read_perturbed(std::size_t index, double yaw_rad,
                                       const PointPerturbation& points, float* out) const {
  const auto [part, local] = locate(index);
  part->read_perturbed(local, yaw_rad, points, out);
}

data::FrameSet select_frames(const data::FrameSet& frames, const std::vector<std::size_t>& rows) {
  data::FrameSet selected;
  for (std::size_t row : rows) {
    LIDARPR_CHECK(row < frames.size(), "frame {} of a set of {}", row, frames.size());
    selected.positions.push_back(frames.positions[row]);
    selected.times.push_back(frames.times[row]);
    selected.frame_ids.push_back(frames.frame_ids[row]);
    if (frames.headings.size() == frames.size()) selected.headings.push_back(frames.headings[row]);
  }
  return selected;
}

SubsetFrameSource::SubsetFrameSource(const FrameSource& inner, std::vector<std::size_t> rows)
    : inner_(inner), rows_(std::move(rows)) {
  for (std::size_t r : rows_) {
    if (r >= inner_.size()) fail("frame {} selected from a source of {} frames", r, inner_.size());
  }
}

std::size_t SubsetFrameSource::row(std::size_t index) const {
  LIDARPR_CHECK(index < rows_.size(), "frame {} of a subset of {}", index, rows_.size());
  return rows_[index];
}

void SubsetFrameSource::read(std::size_t index, double yaw_rad, float* out) const {
  inner_.read(row(index), yaw_rad, out);
}

void SubsetFrameSource::read_perturbed(std::size_t index, double yaw_rad,
                                       const PointPerturbation& points, float* out) const {
  inner_.read_perturbed(row(index), yaw_rad, points, out);
}

}  // namespace lidarpr::train
