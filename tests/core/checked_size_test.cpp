#include "core/checked_size.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

namespace lidarpr {
namespace {

TEST(CheckedSize, ParsesOnlyPlainDecimalDigitsThatFit) {
  EXPECT_EQ(parse_unsigned("0"), 0u);
  EXPECT_EQ(parse_unsigned("000123"), 123u);
  EXPECT_EQ(parse_unsigned("18446744073709551615"), std::numeric_limits<std::uint64_t>::max());
  for (const char* bad : {"", "-1", "+1", " 1", "1 ", "1e3", "0x10", "12x", "18446744073709551616",
                          "99999999999999999999999"}) {
    EXPECT_FALSE(parse_unsigned(bad).has_value()) << bad;
  }
}

TEST(CheckedSize, ArithmeticReportsOverflowInsteadOfWrapping) {
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  EXPECT_EQ(checked_multiply(1u << 20, 1u << 20), std::uint64_t{1} << 40);
  EXPECT_FALSE(checked_multiply(std::uint64_t{1} << 61, 8).has_value());
  EXPECT_EQ(checked_multiply(max, 1), max);
  EXPECT_EQ(checked_multiply(max, 0), 0u);
  EXPECT_EQ(checked_add(max - 1, 1), max);
  EXPECT_FALSE(checked_add(max, 1).has_value());
}

}  // namespace
}  // namespace lidarpr
