#include "core/npz.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/npy.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using lidarpr::testing::TempDir;

std::vector<NpzEntry> sample_entries() {
  const std::vector<std::int64_t> ids = {3, -1, 1LL << 40};
  const std::vector<double> metres = {0.25, 1.5, 4.75};
  const std::vector<float> matrix = {1, 2, 3, 4, 5, 6};
  return {{"ids", encode_npy(DType::kInt64, ids.data(), {3})},
          {"metres", encode_npy(DType::kFloat64, metres.data(), {3})},
          {"matrix", encode_npy(DType::kFloat32, matrix.data(), {2, 3})},
          {"empty", encode_npy(DType::kInt64, nullptr, {0})}};
}

TEST(Npz, SameContentGivesTheSameBytes) {
  EXPECT_EQ(encode_npz(sample_entries()), encode_npz(sample_entries()));
  // End of central directory: 4 entries, no comment.
  const std::string archive = encode_npz(sample_entries());
  ASSERT_GE(archive.size(), 22u);
  EXPECT_EQ(archive.substr(archive.size() - 22, 4), std::string("PK\x05\x06", 4));
  EXPECT_EQ(static_cast<unsigned char>(archive[archive.size() - 12]), 4u);
}

// numpy and Python's zipfile read the archive, and zipfile verifies every CRC.
TEST(Npz, NumpyLoadsEveryArray) {
  if (!lidarpr::testing::python_has("numpy zipfile")) LIDARPR_SKIP() << "no Python numpy";
  TempDir dir;
  const auto path = dir / "arrays.npz";
  write_npz(path, sample_entries());
  const auto script = dir.write("read.py", R"PY(
import sys, zipfile, numpy
assert zipfile.ZipFile(sys.argv[1]).testzip() is None
data = numpy.load(sys.argv[1])
print(sorted(data.files))
print(data["ids"].dtype, data["ids"].tolist())
print(data["metres"].dtype, data["metres"].tolist())
print(data["matrix"].dtype, data["matrix"].shape, data["matrix"].tolist())
print(data["empty"].dtype, data["empty"].shape)
)PY");
  const auto result = lidarpr::testing::run_command(lidarpr::testing::python_binary() + " " +
                                                    script.string() + " " + path.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(result.output,
            "['empty', 'ids', 'matrix', 'metres']\n"
            "int64 [3, -1, 1099511627776]\n"
            "float64 [0.25, 1.5, 4.75]\n"
            "float32 (2, 3) [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]\n"
            "int64 (0,)\n");
}

}  // namespace
}  // namespace lidarpr
