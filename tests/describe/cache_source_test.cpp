// The trainer's image source over a real cache of the tiny simulated sequence: unrotated
// reads are the cached tensors, rotated BEV frames are re-projections of the scan (one
// projection, not all enabled ones), and point augmentation perturbs the scan before that.

#include "train/cache_source.h"

#include <gtest/gtest.h>

#include "core/build_features.h"
#include "data/open_sequence.h"
#include "describe/describe_fixture.h"
#include "projection/cache_builder.h"
#include "projection/pipeline.h"
#include "projection/sequence_source.h"
#include "support/test_support.h"

namespace lidarpr::train {
namespace {

double max_difference(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a[i] - b[i])));
  return worst;
}

TEST(CacheFrameSource, ReadsRotatesAndPerturbsTheCachedSequence) {
  if (!build::kWithOpenCv) {
    LIDARPR_SKIP() << "built without OpenCV: the tiny world's range view is resized and its "
                      "BEV rotated";
  }
  lidarpr::testing::TempDir work;
  const auto config = describe::testing::tiny_experiment("unused-backbone.pt", work.path());
  const auto sequence = data::open_sequence(config.dataset, "00");
  const projection::CacheSettings settings{config.preprocess, config.projection, config.cache};
  const auto frames = projection::frame_source(*sequence);
  projection::build_cache(frames, settings);
  const auto kind = projection::ProjectionKind::kBev;
  const CacheFrameSource source(projection::open_cache(frames, settings, kind), kind, settings,
                                *sequence, 10);
  ASSERT_EQ(source.size(), 10u);
  EXPECT_FALSE(source.rotates_in_cache()) << "BEV is re-projected";
  const ImageShape shape = source.shape();
  ASSERT_EQ(shape.height, 64);

  std::vector<float> cached(shape.elements()), rotated(shape.elements()),
      reference(shape.elements());
  source.read(3, 0.0, cached.data());
  const projection::ScanProjector projector(config.preprocess, config.projection,
                                            sequence->sensor());
  const auto scan = sequence->load_scan(3);
  // The unrotated read is the cache (float16: within half a unit in the last place).
  const auto direct = projector.projector(kind).project(projector.preprocess(scan), 0.0);
  EXPECT_LT(max_difference(cached, direct.data), 1e-3);
  // A rotated read is the re-projection under that yaw.
  source.read(3, 1.0, rotated.data());
  const auto expected = projector.projector(kind).project(projector.preprocess(scan), 1.0);
  EXPECT_EQ(max_difference(rotated, expected.data), 0.0);
  EXPECT_GT(max_difference(rotated, cached), 0.1);

  // Inactive perturbation: a plain read; active: another image, the same for the same seed.
  source.read_perturbed(3, 1.0, {}, reference.data());
  EXPECT_EQ(max_difference(reference, rotated), 0.0);
  std::vector<float> perturbed(shape.elements()), again(shape.elements()), other(shape.elements());
  source.read_perturbed(3, 1.0, {0.3, 0.05, 17}, perturbed.data());
  source.read_perturbed(3, 1.0, {0.3, 0.05, 17}, again.data());
  source.read_perturbed(3, 1.0, {0.3, 0.05, 18}, other.data());
  EXPECT_GT(max_difference(perturbed, rotated), 0.1);
  EXPECT_EQ(max_difference(perturbed, again), 0.0);
  EXPECT_GT(max_difference(perturbed, other), 0.0);
}

}  // namespace
}  // namespace lidarpr::train
