#include "train/session_pool.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "synthetic.h"
#include "train/tuples.h"
#include "train/validation.h"

namespace lidarpr::train {
namespace {

using ::testing::HasSubstr;

/// A source whose every pixel holds its frame index plus `base`, to see which part a read hits.
class IndexSource : public FrameSource {
 public:
  IndexSource(std::size_t size, float base, ImageShape shape = {1, 2, 2})
      : size_(size), base_(base), shape_(shape) {}
  std::size_t size() const override { return size_; }
  ImageShape shape() const override { return shape_; }
  void read(std::size_t index, double yaw_rad, float* out) const override {
    for (std::size_t i = 0; i < shape_.elements(); ++i)
      out[i] = base_ + static_cast<float>(index + yaw_rad);
  }

 private:
  std::size_t size_;
  float base_;
  ImageShape shape_;
};

TEST(SessionPool, ConcatenatedSourceReadsEachPartInOrder) {
  const IndexSource a(3, 100.0f), b(2, 200.0f), c(4, 300.0f);
  const ConcatFrameSource pool({&a, &b, &c});
  EXPECT_EQ(pool.size(), 9u);
  float pixels[4];
  const std::vector<float> expected = {100, 101, 102, 200, 201, 300, 301, 302, 303};
  for (std::size_t i = 0; i < pool.size(); ++i) {
    pool.read(i, 0.0, pixels);
    EXPECT_EQ(pixels[3], expected[i]) << i;
  }
  pool.read(4, 0.5, pixels);  // the yaw reaches the part
  EXPECT_EQ(pixels[0], 201.5f);
}

TEST(SessionPool, SubsetReadsTheSelectedFramesAndTheirPoses) {
  const IndexSource all(6, 10.0f);
  const SubsetFrameSource kept(all, {0, 2, 5});
  EXPECT_EQ(kept.size(), 3u);
  float pixels[4];
  const std::vector<float> expected = {10, 12, 15};
  for (std::size_t i = 0; i < kept.size(); ++i) {
    kept.read(i, 0.0, pixels);
    EXPECT_EQ(pixels[0], expected[i]) << i;
  }
  data::FrameSet frames;
  for (int i = 0; i < 6; ++i) {
    frames.positions.emplace_back(i, 0, 0);
    frames.times.push_back(0.1 * i);
    frames.frame_ids.push_back(100 + i);
  }
  const data::FrameSet selected = select_frames(frames, {0, 2, 5});
  ASSERT_EQ(selected.size(), 3u);
  EXPECT_EQ(selected.frame_ids, (std::vector<std::int64_t>{100, 102, 105}));
  EXPECT_EQ(selected.positions[2].x(), 5.0);
  EXPECT_DOUBLE_EQ(selected.times[1], 0.2);
  EXPECT_THROW(SubsetFrameSource(all, {6}), Error);
}

TEST(SessionPool, PartsOfAnotherShapeAreRefused) {
  const IndexSource a(3, 0.0f, {1, 2, 2}), b(2, 0.0f, {3, 2, 2});
  try {
    const ConcatFrameSource pool({&a, &b});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("training sequence 2 has images [3, 2, 2] but the first has [1, 2, 2]"));
  }
}

TEST(SessionPool, SharedFramePairsSessionsAndSeparateFramesNever) {
  // Two sessions driving the same loop: in a shared frame, every frame of the second has a
  // positive in the first even when each session's own pass is excluded; in separate frames
  // none has, and all frames of the other session are negatives.
  const auto first = testing::loop_frames(1, 120, 40.0, 7);
  const auto second = testing::loop_frames(1, 120, 40.0, 8);
  TupleConfig config;
  config.exclude_frames = 1000;  // no positive from the own session
  const data::FrameSet shared = join_sequences({first, second}, true);
  ASSERT_EQ(shared.size(), 240u);
  EXPECT_EQ(shared.frame_ids[120] - shared.frame_ids[0],
            kSequenceIdStride + second.frame_ids[0] - first.frame_ids[0]);
  EXPECT_EQ(shared.positions[130], second.positions[10]);
  const TupleSampler across(shared, config);
  EXPECT_EQ(across.anchors().size(), 240u);
  for (std::size_t p : across.positives(130))
    EXPECT_LT(p, 120u) << "positives of a second-session frame";

  const data::FrameSet separate = join_sequences({first, second}, false);
  EXPECT_NEAR(separate.positions[130].x() - second.positions[10].x(), kSequenceSeparationM, 1e-6);
  for (std::size_t j = 0; j < 120; ++j)
    EXPECT_TRUE(TupleSampler(separate, TupleConfig{}).is_negative(130, j));
  try {
    const TupleSampler none(separate, config);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("positive"));
  }
}

TEST(SessionPool, ValidationSessionFindsRevisitsAcrossSessionsDespiteEqualFrameIds) {
  // Frame ids restart at 0 in every session; without the id shift the temporal exclusion
  // would hide the revisits of a held-out session.
  const auto train_frames = testing::loop_frames(1, 120, 40.0, 7);
  const auto held_out = testing::loop_frames(1, 120, 40.0, 9);
  const data::FrameSet pool = join_sequences({train_frames, held_out}, true);
  data::FrameSet database, queries;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    data::FrameSet& to = i < 120 ? database : queries;
    to.positions.push_back(pool.positions[i]);
    to.times.push_back(pool.times[i]);
    to.frame_ids.push_back(pool.frame_ids[i]);
  }
  EXPECT_EQ(validation_targets(queries, database, 5.0, false, 120).with_positive(), 120u);
  EXPECT_EQ(validation_targets(held_out, train_frames, 5.0, false, 120).with_positive(), 0u)
      << "equal ids hide every revisit: the reason for kSequenceIdStride";
}

}  // namespace
}  // namespace lidarpr::train
