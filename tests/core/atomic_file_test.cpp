#include "core/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using ::testing::HasSubstr;

std::size_t files_in(const std::filesystem::path& dir) {
  std::size_t count = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++count;
  return count;
}

TEST(AtomicFile, WritesAndReplacesContent) {
  testing::TempDir dir;
  const auto target = dir / "a.txt";
  atomic_write_file(target, "first");
  EXPECT_EQ(read_file(target), "first");
  atomic_write_file(target, "second, longer");
  EXPECT_EQ(read_file(target), "second, longer");
  EXPECT_EQ(files_in(dir.path()), 1u);  // No temporary file left behind.
}

TEST(AtomicFile, WriterThatFailsMidwayLeavesOldFileIntact) {
  testing::TempDir dir;
  const auto target = dir / "results.csv";
  atomic_write_file(target, "old content\n");
  EXPECT_THROW(atomic_write_file(target,
                                 [](AtomicFileWriter& out) {
                                   out.write("new half ");
                                   throw Error("disk on fire");
                                 }),
               Error);
  EXPECT_EQ(read_file(target), "old content\n");
  EXPECT_EQ(files_in(dir.path()), 1u);
}

TEST(AtomicFile, LargeWritesSpanningTheBufferAreExact) {
  testing::TempDir dir;
  std::string big(3 * (1 << 20) + 17, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 31 % 251);
  atomic_write_file(dir / "big.bin", [&](AtomicFileWriter& out) {
    out.write(big.substr(0, 100));
    out.write(big.data() + 100, big.size() - 100);
  });
  EXPECT_EQ(read_file(dir / "big.bin"), big);
}

TEST(AtomicFile, MissingFolderIsAClearError) {
  testing::TempDir dir;
  try {
    atomic_write_file(dir / "no" / "such" / "x.txt", "x");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("x.txt"));
    EXPECT_THAT(error.what(), HasSubstr("No such file or directory"));
  }
}

TEST(AtomicFile, ReadFileNamesAMissingFile) {
  try {
    read_file("/nonexistent/lidarpr.yaml");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("/nonexistent/lidarpr.yaml"));
  }
}

}  // namespace
}  // namespace lidarpr
