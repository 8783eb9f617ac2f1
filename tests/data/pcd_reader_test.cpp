// lidarpr's own PCD reader against files written by PCL (the format's reference
// implementation), in all three encodings, and against the hostile headers that crashed or
// exhausted PCL's reader.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/lzf.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "data/lzf.h"
#include "data/scan_readers.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::data {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;

enum class Encoding { kAscii, kBinary, kCompressed };

void write_with_pcl(const std::string& path, const pcl::PCLPointCloud2& cloud, Encoding encoding) {
  pcl::PCDWriter writer;
  int status = 0;
  switch (encoding) {
    case Encoding::kAscii:
      status = writer.writeASCII(path, cloud, Eigen::Vector4f::Zero(),
                                 Eigen::Quaternionf::Identity(), 10);
      break;
    case Encoding::kBinary:
      status = writer.writeBinary(path, cloud);
      break;
    case Encoding::kCompressed:
      status = writer.writeBinaryCompressed(path, cloud);
      break;
  }
  ASSERT_EQ(status, 0) << path;
}

/// A cloud of `n` points with fields of every type a PCD may hold: x y z float32, an int8,
/// a 3-element float64 normal, intensity uint16, ring uint16, time float64, padding uint8.
struct Reference {
  pcl::PCLPointCloud2 cloud;
  std::vector<float> x, y, z, intensity, time;
  std::vector<std::uint16_t> ring;
};

void add_field(pcl::PCLPointCloud2& cloud, const std::string& name, std::uint8_t type,
               std::uint32_t size, std::uint32_t count) {
  pcl::PCLPointField field;
  field.name = name;
  field.offset = cloud.point_step;
  field.datatype = type;
  field.count = count;
  cloud.fields.push_back(field);
  cloud.point_step += size * count;
}

Reference reference_cloud(std::size_t n, std::uint64_t seed) {
  Reference ref;
  auto& c = ref.cloud;
  add_field(c, "x", pcl::PCLPointField::FLOAT32, 4, 1);
  add_field(c, "flag", pcl::PCLPointField::INT8, 1, 1);
  add_field(c, "y", pcl::PCLPointField::FLOAT32, 4, 1);
  add_field(c, "normal", pcl::PCLPointField::FLOAT64, 8, 3);
  add_field(c, "z", pcl::PCLPointField::FLOAT32, 4, 1);
  add_field(c, "intensity", pcl::PCLPointField::UINT16, 2, 1);
  add_field(c, "ring", pcl::PCLPointField::UINT16, 2, 1);
  add_field(c, "time", pcl::PCLPointField::FLOAT64, 8, 1);
  add_field(c, "pad", pcl::PCLPointField::UINT8, 1, 2);
  c.width = static_cast<std::uint32_t>(n);
  c.height = 1;
  c.row_step = c.point_step * c.width;
  c.data.assign(static_cast<std::size_t>(c.row_step), 0);
  Rng rng(seed);
  // Values with few binary digits, so that ascii text round-trips them exactly.
  auto grid = [&](double lo, double hi) { return std::round(rng.uniform(lo, hi) * 64) / 64; };
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* p = c.data.data() + i * c.point_step;
    auto put = [&](const pcl::PCLPointField& f, std::size_t element, auto value) {
      std::memcpy(p + f.offset + element * sizeof(value), &value, sizeof(value));
    };
    const float x = static_cast<float>(grid(-80, 80)), y = static_cast<float>(grid(-80, 80)),
                z = static_cast<float>(grid(-3, 3));
    const auto intensity = static_cast<std::uint16_t>(rng.uniform_index(65536));
    const auto ring = static_cast<std::uint16_t>(rng.uniform_index(128));
    const double time = grid(0, 0.1);
    put(c.fields[0], 0, x);
    put(c.fields[1], 0, static_cast<std::int8_t>(static_cast<int>(rng.uniform_index(256)) - 128));
    put(c.fields[2], 0, y);
    for (std::size_t k = 0; k < 3; ++k) put(c.fields[3], k, grid(-1, 1));
    put(c.fields[4], 0, z);
    put(c.fields[5], 0, intensity);
    put(c.fields[6], 0, ring);
    put(c.fields[7], 0, time);
    ref.x.push_back(x), ref.y.push_back(y), ref.z.push_back(z);
    ref.intensity.push_back(intensity);
    ref.ring.push_back(ring);
    ref.time.push_back(static_cast<float>(time));
  }
  return ref;
}

TEST(PcdReader, ReadsWhatPclWritesInEveryEncoding) {
  TempDir dir;
  const Reference ref = reference_cloud(2000, 7);
  for (const auto encoding : {Encoding::kAscii, Encoding::kBinary, Encoding::kCompressed}) {
    const std::string path =
        (dir / ("cloud" + std::to_string(static_cast<int>(encoding)) + ".pcd")).string();
    write_with_pcl(path, ref.cloud, encoding);
    ScanReadStats stats;
    const Scan scan = read_pcd_scan(path, &stats);
    ASSERT_EQ(scan.size(), ref.x.size()) << path;
    ASSERT_TRUE(scan.has_ring());
    ASSERT_EQ(scan.time.size(), scan.size());
    EXPECT_EQ(stats.records, ref.x.size());
    for (std::size_t i = 0; i < scan.size(); ++i) {
      ASSERT_EQ(scan.points[i].x, ref.x[i]) << path << " point " << i;
      ASSERT_EQ(scan.points[i].y, ref.y[i]) << path << " point " << i;
      ASSERT_EQ(scan.points[i].z, ref.z[i]) << path << " point " << i;
      ASSERT_EQ(scan.points[i].intensity, ref.intensity[i]) << path << " point " << i;
      ASSERT_EQ(scan.ring[i], ref.ring[i]) << path << " point " << i;
      ASSERT_EQ(scan.time[i], ref.time[i]) << path << " point " << i;
    }
  }
}

TEST(PcdReader, NonFinitePointsOfAPclCloudAreDropped) {
  TempDir dir;
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (int i = 0; i < 10; ++i) {
    pcl::PointXYZI p;
    p.x = static_cast<float>(i), p.y = 1, p.z = 2, p.intensity = 0.5f;
    if (i % 3 == 0) p.x = std::numeric_limits<float>::quiet_NaN();
    cloud.push_back(p);
  }
  cloud.is_dense = false;
  for (const bool binary : {false, true}) {
    const std::string path = (dir / (binary ? "b.pcd" : "a.pcd")).string();
    ASSERT_EQ(pcl::io::savePCDFile(path, cloud, binary), 0);
    ScanReadStats stats;
    const Scan scan = read_pcd_scan(path, &stats);
    EXPECT_EQ(scan.size(), 6u) << path;
    EXPECT_EQ(stats.dropped_non_finite, 4u) << path;
    EXPECT_EQ(scan.points[0].x, 1.0f) << path;
  }
}

TEST(Lzf, DecompressesWhatPclCompresses) {
  Rng rng(3);
  for (const std::size_t size : {1u, 31u, 32u, 1000u, 70000u}) {
    // Half random bytes, half long repeats: literal runs and back references of every length.
    std::vector<std::uint8_t> input(size);
    for (std::size_t i = 0; i < size; ++i) {
      input[i] = (i / 300) % 2 == 0 ? static_cast<std::uint8_t>(rng.uniform_index(256))
                                    : static_cast<std::uint8_t>(i % 7);
    }
    std::vector<std::uint8_t> compressed(size * 2 + 64);
    const unsigned length =
        pcl::lzfCompress(input.data(), static_cast<unsigned>(size), compressed.data(),
                         static_cast<unsigned>(compressed.size()));
    ASSERT_GT(length, 0u) << size;
    EXPECT_EQ(lzf_decompress(compressed.data(), length, size), input) << size;
    // One byte short of its end, or announced one byte longer: errors, never a bad read.
    EXPECT_THROW(lzf_decompress(compressed.data(), length - 1, size), Error) << size;
    EXPECT_THROW(lzf_decompress(compressed.data(), length, size + 1), Error) << size;
  }
  // A back reference before the first byte.
  const std::uint8_t before_start[] = {0x20, 0x05};
  EXPECT_THAT([&] { lzf_decompress(before_start, 2, 3); },
              testing::ThrowsError(HasSubstr("before the start")));
  // More than LZF can expand to: refused before allocating.
  const std::uint8_t tiny[] = {0x00, 0x41};
  EXPECT_THAT([&] { lzf_decompress(tiny, 2, std::size_t{1} << 40); },
              testing::ThrowsError(HasSubstr("cannot expand")));
}

/// Hostile headers that crashed PCL 1.13, made it allocate gigabytes, or were accepted
/// silently: each is an error naming the file.
TEST(PcdReader, HostileHeadersAreClearErrors) {
  TempDir dir;
  const std::string xyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  struct Case {
    const char* name;
    std::string content;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"count_negative.pcd",
       xyz + "COUNT -1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" + std::string(12, '\0'),
       "COUNT '-1' is not a whole number"},
      {"compressed_zero.pcd",
       xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n" + std::string(8, '\0') +
           "abcd",
       "expands to 0 bytes"},
      {"count_huge_ascii.pcd",
       xyz + "COUNT 1000000000 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "COUNT '1000000000' is not a whole number from 0 to 65536"},
      {"count_huge_binary.pcd",
       xyz + "COUNT 4611686018427387904 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" +
           std::string(12, '\0'),
       "COUNT '4611686018427387904' is not a whole number"},
      {"points_huge_compressed.pcd",
       xyz + "WIDTH 1073741824\nHEIGHT 1\nPOINTS 1073741824\nDATA binary_compressed\n" +
           std::string(16, '\x01'),
       "more than the 16 compressed bytes"},
      {"points_4e9.pcd",
       xyz + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n" + std::string(24, '\0'),
       "is truncated"},
      {"points_4e9_ascii.pcd",
       xyz + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA ascii\n1 2 3\n", "is truncated"},
      {"letters.pcd", xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\na b c\n",
       "'a' is not a number"},
      {"width_height.pcd", xyz + "WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n1 2 3\n1 2 3\n1 2 3\n",
       "WIDTH 2 x HEIGHT 2 does not equal POINTS 3"},
      {"grid_overflow.pcd", xyz + "WIDTH 4294967296\nHEIGHT 4294967296\nPOINTS 0\nDATA binary\n",
       "does not equal POINTS"},
      {"size_3.pcd",
       "FIELDS x y z\nSIZE 3 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "has SIZE 3 (expected 4 or 8)"},
      {"type_q.pcd",
       "FIELDS x y z\nSIZE 4 4 4\nTYPE F Q F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "TYPE 'Q' of field 'y'"},
      {"int_xyz.pcd",
       "FIELDS x y z\nSIZE 4 4 4\nTYPE F I F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "expected F"},
      {"twice.pcd", xyz + "WIDTH 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "WIDTH appears twice"},
      {"extra_number.pcd", xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 4\n",
       "more than the 3 numbers"},
      {"few_numbers.pcd", xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n",
       "has 2 numbers, expected 3"},
      {"extra_point.pcd", xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n4 5 6\n",
       "beyond the 1"},
      {"ring_negative.pcd",
       "FIELDS x y z ring\nSIZE 4 4 4 4\nTYPE F F F I\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 "
       "2 3 -4\n",
       "has ring -4"},
      {"no_data.pcd", xyz + "WIDTH 1\nHEIGHT 1\nPOINTS 1\n", "header lacks DATA"},
      {"viewpoint.pcd", xyz + "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "VIEWPOINT has 3 values"},
  };
  for (const auto& c : cases) {
    const auto path = dir.write(c.name, c.content);
    EXPECT_THAT([&] { read_pcd_scan(path); },
                testing::ThrowsError(::testing::AllOf(HasSubstr(c.name), HasSubstr(c.expected))))
        << c.name;
  }
}

}  // namespace
}  // namespace lidarpr::data
