#include "core/crc32.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "support/test_support.h"

namespace lidarpr {
namespace {

using lidarpr::testing::TempDir;

TEST(Crc32, CheckValuesOfBothPolynomials) {
  // The "check" value of each CRC catalogue entry is its CRC of "123456789"; RFC 3720 B.4
  // gives CRC-32C of 32 zero bytes.
  const std::string digits = "123456789";
  EXPECT_EQ(crc32(digits.data(), digits.size()), 0xCBF43926u);
  EXPECT_EQ(crc32c(digits.data(), digits.size()), 0xE3069283u);
  const std::string zeros(32, '\0');
  EXPECT_EQ(crc32c(zeros.data(), zeros.size()), 0x8A9136AAu);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Crc32, MatchesZlibOnEveryByteValue) {
  if (!lidarpr::testing::python_has("zlib")) LIDARPR_SKIP() << "no Python zlib";
  std::string bytes;
  for (int i = 0; i < 1000; ++i) bytes.push_back(static_cast<char>((i * 37 + i / 7) & 0xFF));
  TempDir dir;
  const auto data = dir.write("data.bin", bytes);
  const auto result = lidarpr::testing::run_command(
      lidarpr::testing::python_binary() +
      " -c \"import sys, zlib; print(zlib.crc32(open(sys.argv[1], 'rb').read()))\" " +
      data.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(result.output, std::to_string(crc32(bytes.data(), bytes.size())) + "\n");
}

// Eight bytes at a time and the bytes left after them: every length 0..40 and two long
// ones, at four alignments, against zlib.
TEST(Crc32, MatchesZlibAtEveryLengthAndAlignment) {
  if (!lidarpr::testing::python_has("zlib")) LIDARPR_SKIP() << "no Python zlib";
  std::string bytes;
  for (int i = 0; i < 5000; ++i) bytes.push_back(static_cast<char>((i * 131 + i / 3) & 0xFF));
  TempDir dir;
  const auto data = dir.write("data.bin", bytes);
  std::vector<std::size_t> lengths;
  for (std::size_t n = 0; n <= 40; ++n) lengths.push_back(n);
  lengths.push_back(1001);
  lengths.push_back(4093);
  std::string expected;
  std::string python_lengths;
  for (const std::size_t n : lengths) python_lengths += std::to_string(n) + ",";
  const auto result = lidarpr::testing::run_command(
      lidarpr::testing::python_binary() +
      " -c \"import sys, zlib; d = open(sys.argv[1], 'rb').read(); "
      "print(' '.join(str(zlib.crc32(d[o:o + n])) for o in range(4) for n in [" +
      python_lengths + "]))\" " + data.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  std::string computed;
  for (std::size_t offset = 0; offset < 4; ++offset) {
    for (const std::size_t n : lengths) {
      if (!computed.empty()) computed += " ";
      computed += std::to_string(crc32(bytes.data() + offset, n));
    }
  }
  EXPECT_EQ(result.output, computed + "\n");
}

}  // namespace
}  // namespace lidarpr
