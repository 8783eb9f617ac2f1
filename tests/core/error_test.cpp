#include "core/error.h"

#include <gtest/gtest.h>

#include "core/build_features.h"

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

TEST(Error, RawBytesOfAHostileFileArePrintedEscaped) {
  // What a JSON parser quotes of a garbage file ("last read: ..."): control bytes and
  // invalid UTF-8 become \xNN; text, newlines and valid UTF-8 (a degree sign) stay.
  const std::string garbage = std::string("last read: '\x01\x1b[2J\xff\xfe'") + "\n30\xc2\xb0";
  const Error error("state.json: " + garbage);
  EXPECT_STREQ(error.what(), "state.json: last read: '\\x01\\x1b[2J\\xff\\xfe'\n30\xc2\xb0");
  EXPECT_EQ(printable_text("\xe2\x82"), "\\xe2\\x82");  // a truncated 3-byte sequence
  EXPECT_EQ(printable_text("tab\tok"), "tab\tok");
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

// The stand-ins of a build without PCL / OpenCV fail through this: a user error (exit 1)
// naming the feature, the library, the CMake option and what to do instead.
TEST(BuildFeatures, FailWithoutNamesTheFeatureTheOptionAndTheWayOut) {
  try {
    build::fail_without("OpenCV", "the preview p.png", "build with OpenCV");
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(),
                 "the preview p.png needs OpenCV, and this lidarpr was built without it "
                 "(LIDARPR_WITH_OPENCV=OFF); build with OpenCV");
  }
}

}  // namespace
}  // namespace lidarpr
