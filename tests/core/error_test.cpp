#include "core/error.h"

#include <gtest/gtest.h>

namespace lidarpr {
namespace {

TEST(Error, ContextIsPrependedOutermostFirst) {
  try {
    with_context("reading dataset 'kitti/00'", [] {
      with_context("frame 12", [] { fail("file '{}' has {} bytes", "a.bin", 17); });
    });
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(), "reading dataset 'kitti/00': frame 12: file 'a.bin' has 17 bytes");
    EXPECT_EQ(error.message(), "file 'a.bin' has 17 bytes");
    ASSERT_EQ(error.context().size(), 2u);
    EXPECT_EQ(error.context()[0], "frame 12");
  }
}

TEST(Error, WithContextReturnsTheBodyValue) {
  EXPECT_EQ(with_context("ctx", [] { return 42; }), 42);
}

TEST(Error, CheckThrowsInternalErrorNotUserError) {
  auto broken = [] { LIDARPR_CHECK(1 + 1 == 3, "arithmetic is {}", "broken"); };
  EXPECT_THROW(broken(), InternalError);
  try {
    broken();
  } catch (const InternalError& error) {
    EXPECT_NE(std::string(error.what()).find("arithmetic is broken"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("1 + 1 == 3"), std::string::npos);
  }
  static_assert(!std::is_base_of_v<Error, InternalError>, "bugs must not look like user errors");
}

}  // namespace
}  // namespace lidarpr
