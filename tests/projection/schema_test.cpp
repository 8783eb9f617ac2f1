// YAML binding of the preprocess / projection / cache sections.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/experiment.h"
#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr::projection {
namespace {

using ::testing::HasSubstr;

TEST(ProjectionSchema, DefaultsAreThePapers) {
  const auto loaded = config::load_experiment(std::nullopt, {});
  const auto& c = loaded.config;
  EXPECT_EQ(c.preprocess.roi.x_min, -40);
  EXPECT_EQ(c.preprocess.roi.z_max, 1.5);
  EXPECT_EQ(c.preprocess.curvature.k, 30);
  EXPECT_EQ(c.projection.bev.channels, (std::vector<std::string>{"z", "intensity", "curvature"}));
  EXPECT_EQ(c.projection.range.channels,
            (std::vector<std::string>{"range", "intensity", "curvature"}));
  EXPECT_EQ(c.projection.range.height, 96);
  EXPECT_EQ(c.projection.range.width, 512);
  EXPECT_EQ(c.projection.front.width, 256);
  EXPECT_EQ(c.projection.front.fov_min_deg, -45);
  EXPECT_EQ(c.projection.front.min_range, 2);
  EXPECT_EQ(c.cache.dtype, CacheDtype::kFloat16);
}

TEST(ProjectionSchema, BindsOverrides) {
  const auto loaded = config::load_experiment(
      std::nullopt, {"preprocess.curvature.method=exact", "preprocess.ground.method=ransac",
                     "projection.polar.extent=fixed", "projection.bev.channels=[density]",
                     "cache.dtype=uint8", "projection.range.collision=mean"});
  const auto& c = loaded.config;
  EXPECT_EQ(c.preprocess.curvature.method, CurvatureMethod::kExact);
  EXPECT_EQ(c.preprocess.ground.method, GroundRemoval::kRansac);
  EXPECT_EQ(c.projection.polar.extent, Extent::kFixed);
  EXPECT_EQ(c.projection.bev.channels, std::vector<std::string>{"density"});
  EXPECT_EQ(c.cache.dtype, CacheDtype::kUint8);
  EXPECT_EQ(c.projection.range.collision, Collision::kMean);
  EXPECT_THAT(config::render_experiment(c), HasSubstr("fov_max_deg: 45"));
}

TEST(ProjectionSchema, ReportsBadValuesWithTheirKey) {
  testing::TempDir dir;
  const auto file = dir.write("bad.yaml",
                              "projection:\n"
                              "  bev:\n"
                              "    channels: [z, heigth]\n"
                              "    width: 250\n"
                              "  front:\n"
                              "    fov_min_deg: 60\n"
                              "preprocess:\n"
                              "  roi:\n"
                              "    x_min: 50\n"
                              "  curvature:\n"
                              "    methd: fast\n");
  try {
    config::load_experiment(file, {});
    FAIL();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr("projection.bev.channels: got"));
    EXPECT_THAT(what, HasSubstr("a list of z, range, intensity, curvature, density"));
    EXPECT_THAT(
        what,
        HasSubstr(
            "bad.yaml:4:12: projection.bev.width: got '250', expected a positive multiple of 16"));
    EXPECT_THAT(
        what,
        HasSubstr("projection.front.fov_max_deg: got '45', expected fov_max_deg > fov_min_deg"));
    EXPECT_THAT(what, HasSubstr("preprocess.roi.x_max: got '40', expected x_max > x_min"));
    EXPECT_THAT(what, HasSubstr("preprocess.curvature.methd: unknown key; did you mean "
                                "'preprocess.curvature.method'?"));
  }
}

}  // namespace
}  // namespace lidarpr::projection
