#include "core/checksum.h"

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

TEST(Checksum, KnownXxh3Values) {
  // Reference values of XXH3_64bits from the xxHash test vectors.
  EXPECT_EQ(checksum64("", 0), 0x2D06800538D394C2ULL);
  EXPECT_EQ(hex64(checksum64("", 0)), "2d06800538d394c2");
}

TEST(Checksum, SensitiveToEveryByte) {
  std::string data(4096, 'a');
  const auto base = checksum64(data);
  for (std::size_t i : {0u, 1000u, 4095u}) {
    std::string changed = data;
    changed[i] = 'b';
    EXPECT_NE(checksum64(changed), base) << "byte " << i;
  }
  EXPECT_NE(checksum64(data.data(), data.size(), 1), base);  // Seed matters.
}

TEST(Checksum, IncrementalEqualsOneShotAndFile) {
  testing::TempDir dir;
  std::string data;
  for (int i = 0; i < 300000; ++i) data.push_back(static_cast<char>(i % 253));
  Checksum64 sum;
  sum.update(data.substr(0, 12345)).update(data.substr(12345));
  EXPECT_EQ(sum.digest(), checksum64(data));
  atomic_write_file(dir / "f.bin", data);
  EXPECT_EQ(checksum_file(dir / "f.bin"), checksum64(data));
}

}  // namespace
}  // namespace lidarpr
