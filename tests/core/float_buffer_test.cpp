#include "core/float_buffer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using ::testing::HasSubstr;

TEST(FloatBuffer, SmallBuffersStayOnTheHeap) {
  testing::TempDir dir;
  FloatBuffer buffer(1000, 4000, dir / "scratch.f32");
  EXPECT_FALSE(buffer.on_disk());
  EXPECT_FALSE(std::filesystem::exists(dir / "scratch.f32"));
  ASSERT_EQ(buffer.size(), 1000u);
  EXPECT_EQ(buffer.data()[999], 0.0f);
}

TEST(FloatBuffer, LargeBuffersLiveInAScratchFileThatGoesWithThem) {
  testing::TempDir dir;
  const auto file = dir / "scratch.f32";
  {
    FloatBuffer buffer(1001, 4000, file);
    ASSERT_TRUE(buffer.on_disk());
    EXPECT_TRUE(std::filesystem::exists(file));
    EXPECT_EQ(std::filesystem::file_size(file), 1001u * sizeof(float));
    EXPECT_EQ(buffer.data()[1000], 0.0f);
    for (std::size_t i = 0; i < buffer.size(); ++i) buffer.data()[i] = static_cast<float>(i) * 0.5f;
    FloatBuffer moved = std::move(buffer);
    EXPECT_TRUE(moved.on_disk());
    EXPECT_EQ(moved.data()[1000], 500.0f);
    EXPECT_EQ(buffer.data(), nullptr);
    EXPECT_TRUE(std::filesystem::exists(file)) << "the move keeps the file";
  }
  EXPECT_FALSE(std::filesystem::exists(file));
}

TEST(FloatBuffer, AnUncreatableScratchFileIsNamed) {
  testing::TempDir dir;
  try {
    FloatBuffer buffer(100, 0, dir.path() / "missing" / "scratch.f32");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot create the scratch file"));
    EXPECT_THAT(e.what(), HasSubstr("missing/scratch.f32"));
  }
}

}  // namespace
}  // namespace lidarpr
