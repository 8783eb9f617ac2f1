// The MCAP reader against files that tests/rosbag/write_mcap.py wrote from the MCAP
// specification (not with lidarpr, nor with the mcap library). The references are
// independent of the reader: stamps from KITTI's times.txt, cloud bytes from the .bin
// files (found in each message by the serialisation walker of message_walk.h), record
// positions from a small MCAP walker written here, and hostile files made by patching the
// fields that walker locates.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "rosbag/kitti_expectation.h"
#include "rosbag/mcap_file.h"
#include "rosbag/message_walk.h"
#include "rosbag/recording_fixture.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::rosbag {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using testing::CloudData;
using ::testing::HasSubstr;
using testing::Listing;
using testing::listing;
using testing::point_cloud2_data;
using Bytes = std::vector<std::uint8_t>;

using testing::file_bytes;
using testing::kFrames;
using testing::kPoseOffsetNs;

/// Skips the test unless write_mcap.py can write `name` with `arguments`; else `var` is
/// its path.
#define LIDARPR_WRITTEN_MCAP(var, arguments, name)                                        \
  std::string var##_why;                                                                  \
  const auto var##_written =                                                              \
      ::lidarpr::testing::written_recording("write_mcap.py", arguments, name, var##_why); \
  if (!var##_written) LIDARPR_SKIP() << var##_why;                                        \
  const fs::path var = *var##_written

// ---------------------------------------------------------------------------------------
// The references.

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void put(std::string& bytes, std::uint64_t position, std::uint64_t value, unsigned size) {
  ASSERT_LE(position + size, bytes.size());
  for (unsigned i = 0; i < size; ++i) bytes[position + i] = static_cast<char>(value >> (8 * i));
}

std::uint64_t get(const std::string& bytes, std::uint64_t position, unsigned size) {
  std::uint64_t value = 0;
  for (unsigned i = size; i-- > 0;) {
    value = value << 8 | static_cast<unsigned char>(bytes.at(position + i));
  }
  return value;
}

/// A record of an MCAP file as the specification lays it out: opcode u8, length u64.
struct McapRecord {
  std::uint8_t opcode = 0;
  std::uint64_t position = 0;
  std::uint64_t length = 0;
  std::uint64_t content() const { return position + 9; }
};

/// The file's records between the two magics (data, summary, footer), trusting the file.
std::vector<McapRecord> mcap_records(const std::string& bytes) {
  std::vector<McapRecord> records;
  for (std::uint64_t position = 8; position + 8 < bytes.size();) {
    McapRecord record{static_cast<std::uint8_t>(bytes.at(position)), position,
                      get(bytes, position + 1, 8)};
    records.push_back(record);
    position += 9 + record.length;
  }
  return records;
}

/// The first record of `opcode` at or after byte `from`.
McapRecord first_of(const std::vector<McapRecord>& records, std::uint8_t opcode,
                    std::uint64_t from = 0) {
  for (const auto& record : records) {
    if (record.opcode == opcode && record.position >= from) return record;
  }
  throw std::runtime_error("test walker: no such MCAP record");
}

/// Opens `path` as MCAP and reads every message: the lidarpr::Error's message, or
/// "(no error)".
std::string error_reading(const fs::path& path) {
  return testing::error_reading(open_mcap, path);
}

void expect_prefixes_of_read(const fs::path& path) {
  testing::expect_prefixes_of_read([&] { return open_mcap(path); });
}

// ---------------------------------------------------------------------------------------
// A whole recording: topics, counts, times and the scans' bytes.

TEST(McapTest, TopicsTypesCountsAndTimesAreTheKittiOnes) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN_MCAP(path, "", "kitti.mcap");
  const auto frames = testing::kitti_frames(shared);
  ASSERT_EQ(frames.size(), kFrames);
  const auto recording = open_mcap(path);
  EXPECT_EQ(recording->container(), "MCAP");
  EXPECT_EQ(recording->path(), path);
  ASSERT_EQ(recording->topics().size(), 2u);
  const Topic& points = recording->topics()[recording->topic_index("/points")];
  EXPECT_EQ(points.type, "sensor_msgs/msg/PointCloud2");
  EXPECT_EQ(points.encoding, Encoding::kCdr);
  EXPECT_EQ(points.encoding_text, "cdr");
  EXPECT_EQ(points.message_count, kFrames);
  EXPECT_EQ(points.first_time_ns, frames.front().stamp_ns);
  EXPECT_EQ(points.last_time_ns, frames.back().stamp_ns);
  const Topic& odom = recording->topics()[recording->topic_index("/odom")];
  EXPECT_EQ(odom.type, "nav_msgs/msg/Odometry");
  EXPECT_EQ(odom.message_count, 2 * kFrames);
  EXPECT_EQ(odom.first_time_ns, frames.front().stamp_ns);
  EXPECT_EQ(odom.last_time_ns, frames.back().stamp_ns + kPoseOffsetNs);
  EXPECT_THAT(testing::message_of([&] { recording->topic_index("/velodyne_points"); }),
              AllOf(HasSubstr(path.string()), HasSubstr("/points")));
}

TEST(McapTest, CloudDataIsTheKittiBinBitForBit) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN_MCAP(path, "", "kitti.mcap");
  const auto frames = testing::kitti_frames(shared);
  const auto recording = open_mcap(path);
  const auto messages = recording->messages(recording->topic_index("/points"));
  ASSERT_EQ(messages.size(), frames.size());
  Bytes bytes;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    EXPECT_EQ(messages[i].index, i);
    EXPECT_EQ(messages[i].log_time_ns, frames[i].stamp_ns) << "message " << i;
    recording->read(messages[i], bytes);
    const CloudData data = point_cloud2_data(bytes, Encoding::kCdr);
    const std::size_t expected = frames[i].records.size() * sizeof(float);
    ASSERT_EQ(data.size, expected) << "message " << i;
    ASSERT_LE(data.offset + data.size, bytes.size());
    EXPECT_EQ(std::memcmp(bytes.data() + data.offset, frames[i].records.data(), expected), 0)
        << "message " << i << " (KITTI frame " << frames[i].frame_id << ")";
  }
}

TEST(McapTest, Ros1SerialisedMessagesReadAsRos1) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN_MCAP(path, "--encoding ros1 --limit 4 --compression lz4", "ros1.mcap");
  const auto frames = testing::kitti_frames(shared, 4);
  const auto recording = open_mcap(path);
  const auto topic = recording->topic_index("/points");
  EXPECT_EQ(recording->topics()[topic].type, "sensor_msgs/PointCloud2");
  EXPECT_EQ(recording->topics()[topic].encoding, Encoding::kRos1);
  EXPECT_EQ(recording->topics()[recording->topic_index("/odom")].type, "nav_msgs/Odometry");
  const auto messages = recording->messages(topic);
  ASSERT_EQ(messages.size(), frames.size());
  Bytes bytes;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    recording->read(messages[i], bytes);
    const CloudData data = point_cloud2_data(bytes, Encoding::kRos1);
    ASSERT_EQ(data.size, frames[i].records.size() * sizeof(float));
    ASSERT_EQ(data.offset + data.size + 1, bytes.size());  // then is_dense
    EXPECT_EQ(std::memcmp(bytes.data() + data.offset, frames[i].records.data(), data.size), 0);
  }
}

TEST(McapTest, EveryCompressionAndLayoutGivesTheSameMessages) {
  // Small chunks, so that a chunk holds several messages and there are several chunks.
  const std::string common = "--limit 6 --poses tf --chunk-size 3000000";
  LIDARPR_WRITTEN_MCAP(reference_path, common + " --compression none", "layout_none.mcap");
  const Listing reference = listing(*open_mcap(reference_path));
  ASSERT_EQ(reference.times.at("/points").size(), 6u);
  ASSERT_EQ(reference.times.at("/tf").size(), 12u);
  ASSERT_EQ(reference.times.at("/tf_static").size(), 1u);
  const std::vector<std::pair<std::string, std::string>> variants{
      {"--compression lz4", "layout_lz4.mcap"},
      {"--compression zstd", "layout_zstd.mcap"},
      {"--compression zstd --no-summary", "layout_no_summary.mcap"},
      {"--compression lz4 --no-summary --chunk-size 1", "layout_one_per_chunk.mcap"},
      {"--unchunked", "layout_unchunked.mcap"},
      {"--unchunked --no-summary", "layout_unchunked_no_summary.mcap"},
  };
  for (const auto& [arguments, name] : variants) {
    SCOPED_TRACE(arguments);
    LIDARPR_WRITTEN_MCAP(path, common + " " + arguments, name);
    const Listing found = listing(*open_mcap(path));
    EXPECT_EQ(found.times, reference.times);
    EXPECT_TRUE(found.bytes == reference.bytes);
  }
}

TEST(McapTest, APrefixIsTheStartOfTheMessageInEveryCompressionAndLayout) {
  const std::string common = "--limit 6 --poses tf --chunk-size 3000000";
  const std::vector<std::pair<std::string, std::string>> variants{
      {"--compression none", "layout_none.mcap"},
      {"--compression lz4", "layout_lz4.mcap"},
      {"--compression zstd", "layout_zstd.mcap"},
      {"--compression zstd --no-summary", "layout_no_summary.mcap"},
      {"--compression lz4 --no-summary --chunk-size 1", "layout_one_per_chunk.mcap"},
      {"--unchunked", "layout_unchunked.mcap"},
  };
  for (const auto& [arguments, name] : variants) {
    SCOPED_TRACE(arguments);
    LIDARPR_WRITTEN_MCAP(path, common + " " + arguments, name);
    expect_prefixes_of_read(path);
  }
  LIDARPR_WRITTEN_MCAP(ros1, "--encoding ros1 --limit 4 --compression lz4", "ros1.mcap");
  expect_prefixes_of_read(ros1);
}

TEST(McapTest, ASummaryWithoutChannelsFallsBackToTheDataSection) {
  LIDARPR_WRITTEN_MCAP(path, "--limit 3 --poses tf --chunk-size 3000000", "no_channels.mcap");
  std::string bytes = file_bytes(path);
  const auto records = mcap_records(bytes);
  const auto data_end = first_of(records, 0x0F);
  for (const auto& record : records) {
    // The summary's Channel records become private ones (0x80), which readers skip.
    if (record.opcode == 0x04 && record.position > data_end.position)
      bytes[record.position] = '\x80';
  }
  put(bytes, records.back().content() + 16, 0, 4);  // the Footer's summary_crc
  const testing::TempDir folder;
  const fs::path patched = folder / "no_channels.mcap";
  write_bytes(patched, bytes);
  const Listing expected = listing(*open_mcap(path));
  const Listing found = listing(*open_mcap(patched));
  EXPECT_EQ(found.times, expected.times);
  EXPECT_TRUE(found.bytes == expected.bytes);
}

TEST(McapTest, MessagesAreInLogTimeOrderAndNumbered) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN_MCAP(path, "--limit 6 --poses tf --chunk-size 3000000", "order.mcap");
  const auto frames = testing::kitti_frames(shared, 6);
  const auto recording = open_mcap(path);
  const auto tf = recording->messages(recording->topic_index("/tf"));
  ASSERT_EQ(tf.size(), 12u);
  for (std::size_t i = 0; i < tf.size(); ++i) {
    EXPECT_EQ(tf[i].index, i);
    EXPECT_EQ(tf[i].log_time_ns, frames[i / 2].stamp_ns + (i % 2 == 1 ? kPoseOffsetNs : 0));
  }
  const auto statics = recording->messages(recording->topic_index("/tf_static"));
  ASSERT_EQ(statics.size(), 1u);
  EXPECT_EQ(statics[0].log_time_ns, frames[0].stamp_ns);
  EXPECT_EQ(recording->topics()[recording->topic_index("/tf")].type, "tf2_msgs/msg/TFMessage");
}

TEST(McapTest, TwoThreadsReadTheSameBytes) {
  LIDARPR_WRITTEN_MCAP(path, "", "kitti.mcap");
  const auto recording = open_mcap(path);
  const auto topic = recording->topic_index("/points");
  const auto messages = recording->messages(topic);
  std::vector<Bytes> reference(messages.size());
  for (std::size_t i = 0; i < messages.size(); ++i) recording->read(messages[i], reference[i]);
  // One thread forwards, one backwards: each evicts the chunk the other would reuse.
  std::vector<Bytes> forwards(messages.size());
  std::vector<Bytes> backwards(messages.size());
  std::thread first([&] {
    for (std::size_t i = 0; i < messages.size(); ++i) recording->read(messages[i], forwards[i]);
  });
  std::thread second([&] {
    for (std::size_t i = messages.size(); i-- > 0;) recording->read(messages[i], backwards[i]);
  });
  first.join();
  second.join();
  EXPECT_TRUE(forwards == reference);
  EXPECT_TRUE(backwards == reference);
}

TEST(McapTest, ARecordingOpenedAfterAnotherDoesNotReadItsCachedChunk) {
  LIDARPR_WRITTEN_MCAP(first_path, "--limit 2 --compression none", "cache_a.mcap");
  LIDARPR_WRITTEN_MCAP(second_path, "--limit 2 --layout velodyne --compression none",
                       "cache_b.mcap");
  Bytes first_bytes;
  Bytes second_bytes;
  {
    const auto first = open_mcap(first_path);
    first->read(first->messages(first->topic_index("/points"))[0], first_bytes);
  }
  const auto second = open_mcap(second_path);  // may live where the first one did
  second->read(second->messages(second->topic_index("/points"))[0], second_bytes);
  EXPECT_NE(first_bytes, second_bytes);
  EXPECT_EQ(point_cloud2_data(second_bytes, Encoding::kCdr).size % 32,
            0u);  // the velodyne layout's 32-byte points
}

// ---------------------------------------------------------------------------------------
// Hostile files: each is a lidarpr::Error naming the file, never a crash or a huge
// allocation.

class McapHostileTest : public ::testing::Test {
 protected:
  /// The file `arguments` give (3 frames, uncompressed so that fields can be patched).
  std::string original(const std::string& arguments, const std::string& name) {
    std::string why;
    const auto path = testing::written_recording(
        "write_mcap.py", "--limit 3 --compression none " + arguments, name, why);
    if (!path) return {};
    return file_bytes(*path);
  }

  fs::path patched(const std::string& bytes, const std::string& name) const {
    const fs::path path = folder_ / name;
    write_bytes(path, bytes);
    return path;
  }

  testing::TempDir folder_;
};

/// Skips the test when write_mcap.py cannot run here.
#define LIDARPR_REQUIRE_WRITER()                                                      \
  do {                                                                                \
    std::string why;                                                                  \
    if (!testing::written_recording("write_mcap.py", "--limit 1", "probe.mcap", why)) \
      LIDARPR_SKIP() << why;                                                          \
  } while (false)

TEST_F(McapHostileTest, TruncatedFilesAreRefused) {
  LIDARPR_REQUIRE_WRITER();
  for (const std::string arguments : {"", "--no-summary", "--unchunked --no-summary"}) {
    const std::string bytes = original(arguments, "truncate" + arguments + ".mcap");
    const std::uint64_t size = bytes.size();
    for (const std::uint64_t keep :
         {std::uint64_t{0}, std::uint64_t{7}, std::uint64_t{13}, std::uint64_t{100}, size / 3,
          size / 2, size - 40, size - 9, size - 1}) {
      SCOPED_TRACE(arguments + " keeping " + std::to_string(keep) + " bytes");
      const fs::path path = patched(bytes.substr(0, keep), "truncated.mcap");
      EXPECT_THAT(error_reading(path), HasSubstr(path.string()));
    }
  }
}

TEST_F(McapHostileTest, BadMagicIsRefused) {
  LIDARPR_REQUIRE_WRITER();
  std::string bytes = original("", "magic.mcap");
  std::string start = bytes;
  start[1] = 'X';
  const fs::path bad_start = patched(start, "bad_start.mcap");
  EXPECT_THAT(error_reading(bad_start), AllOf(HasSubstr(bad_start.string()), HasSubstr("magic")));
  std::string end = bytes;
  end[end.size() - 3] = 'X';
  const fs::path bad_end = patched(end, "bad_end.mcap");
  EXPECT_THAT(error_reading(bad_end), AllOf(HasSubstr(bad_end.string()), HasSubstr("magic")));
  std::string version = bytes;
  version[5] = '1';
  const fs::path bad_version = patched(version, "bad_version.mcap");
  EXPECT_THAT(error_reading(bad_version),
              AllOf(HasSubstr(bad_version.string()), HasSubstr("major version")));
}

TEST_F(McapHostileTest, AHugeRecordLengthIsRefused) {
  LIDARPR_REQUIRE_WRITER();
  for (const std::string arguments : {"", "--no-summary"}) {
    SCOPED_TRACE(arguments);
    std::string bytes = original(arguments, "length" + arguments + ".mcap");
    const auto chunk = first_of(mcap_records(bytes), 0x06);
    put(bytes, chunk.position + 1, std::uint64_t{1} << 62, 8);
    const fs::path path = patched(bytes, "huge_length.mcap");
    EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("runs past"),
                                           HasSubstr(std::to_string(chunk.position))));
  }
}

TEST_F(McapHostileTest, AStringLongerThanItsRecordIsRefused) {
  LIDARPR_REQUIRE_WRITER();
  {  // a Channel of the summary (its CRC cleared, as a writer may leave it)
    std::string bytes = original("", "string.mcap");
    const auto records = mcap_records(bytes);
    const auto data_end = first_of(records, 0x0F);
    const auto channel = first_of(records, 0x04, data_end.position);
    put(bytes, channel.content() + 4, 0x7fffffff, 4);  // after id u16, schema_id u16: topic
    put(bytes, records.back().content() + 16, 0, 4);   // the Footer's summary_crc
    const fs::path path = patched(bytes, "long_string.mcap");
    EXPECT_THAT(error_reading(path),
                AllOf(HasSubstr(path.string()),
                      HasSubstr("Channel record at byte " + std::to_string(channel.position)),
                      HasSubstr("'topic'")));
  }
  {  // a Channel of the data section
    std::string bytes = original("--unchunked --no-summary", "string_unchunked.mcap");
    const auto channel = first_of(mcap_records(bytes), 0x04);
    put(bytes, channel.content() + 4, 0x7fffffff, 4);
    const fs::path path = patched(bytes, "long_string_unchunked.mcap");
    EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("'topic'"),
                                           HasSubstr("byte " + std::to_string(channel.position))));
  }
}

TEST_F(McapHostileTest, TheSummaryCrcIsChecked) {
  LIDARPR_REQUIRE_WRITER();
  std::string bytes = original("", "crc.mcap");
  const auto records = mcap_records(bytes);
  const auto statistics = first_of(records, 0x0B);
  put(bytes, statistics.content(), 1000, 8);  // message_count
  const fs::path path = patched(bytes, "summary_crc.mcap");
  EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("CRC-32")));
}

TEST_F(McapHostileTest, AChunkTooLargeToDecompressIsRefused) {
  LIDARPR_REQUIRE_WRITER();
  {  // the Chunk record, read by the scan of a file without summary
    std::string bytes = original("--no-summary", "big_chunk.mcap");
    const auto chunk = first_of(mcap_records(bytes), 0x06);
    put(bytes, chunk.content() + 16, std::uint64_t{1} << 40, 8);  // uncompressed_size
    const fs::path path = patched(bytes, "big_chunk_scan.mcap");
    EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("more than"),
                                           HasSubstr("byte " + std::to_string(chunk.position))));
  }
  {  // the Chunk Index of the summary: its last field
    std::string bytes = original("", "big_chunk_index.mcap");
    const auto records = mcap_records(bytes);
    const auto index = first_of(records, 0x08);
    put(bytes, index.content() + index.length - 8, std::uint64_t{1} << 40, 8);
    put(bytes, records.back().content() + 16, 0, 4);
    const fs::path path = patched(bytes, "big_chunk_summary.mcap");
    EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("more than")));
  }
}

TEST_F(McapHostileTest, MessageIndexOffsetsBeyondTheFileAreRefused) {
  LIDARPR_REQUIRE_WRITER();
  {  // the Chunk Index's offset of a Message Index record
    std::string bytes = original("", "index_offset.mcap");
    const auto records = mcap_records(bytes);
    const auto index = first_of(records, 0x08);
    // message_start/end_time, chunk_start_offset, chunk_length, the map's length, a channel
    put(bytes, index.content() + 8 * 4 + 4 + 2, bytes.size() + 1000, 8);
    put(bytes, records.back().content() + 16, 0, 4);
    const fs::path path = patched(bytes, "index_offset_beyond.mcap");
    EXPECT_THAT(error_reading(path),
                AllOf(HasSubstr(path.string()), HasSubstr("outside the data section")));
  }
  {  // a Message Index entry's offset into its chunk
    std::string bytes = original("", "entry_offset.mcap");
    const auto message_index = first_of(mcap_records(bytes), 0x07);
    put(bytes, message_index.content() + 2 + 4 + 8, std::uint64_t{1} << 40, 8);
    const fs::path path = patched(bytes, "entry_offset_beyond.mcap");
    EXPECT_THAT(error_reading(path),
                AllOf(HasSubstr(path.string()), HasSubstr("decompresses to"),
                      HasSubstr("byte " + std::to_string(message_index.position))));
  }
}

TEST_F(McapHostileTest, UnknownSchemasAndChannelsAreRefused) {
  LIDARPR_REQUIRE_WRITER();
  const std::string bytes = original("--unchunked --no-summary", "unknown.mcap");
  const auto records = mcap_records(bytes);
  {
    std::string schema = bytes;
    put(schema, first_of(records, 0x04).content() + 2, 999, 2);  // the channel's schema_id
    const fs::path path = patched(schema, "unknown_schema.mcap");
    EXPECT_THAT(error_reading(path),
                AllOf(HasSubstr(path.string()), HasSubstr("schema 999"), HasSubstr("/points")));
  }
  {
    std::string channel = bytes;
    const auto message = first_of(records, 0x05);
    put(channel, message.content(), 999, 2);  // the message's channel_id
    const fs::path path = patched(channel, "unknown_channel.mcap");
    EXPECT_THAT(error_reading(path), AllOf(HasSubstr(path.string()), HasSubstr("channel 999"),
                                           HasSubstr("byte " + std::to_string(message.position))));
  }
}

TEST_F(McapHostileTest, ADamagedChunkIsAnErrorNamingTheMessage) {
  LIDARPR_REQUIRE_WRITER();
  std::string bytes = original("", "damaged.mcap");
  const auto chunk = first_of(mcap_records(bytes), 0x06);
  const std::uint64_t middle = chunk.position + chunk.length / 2;  // inside a cloud's data
  bytes[middle] = static_cast<char>(bytes[middle] ^ 0x40);
  const fs::path path = patched(bytes, "damaged_chunk.mcap");
  const auto recording = open_mcap(path);  // the summary's indexes list it undecompressed
  Bytes out;
  EXPECT_THAT(testing::message_of([&] {
                recording->read(recording->messages(recording->topic_index("/points"))[0], out);
              }),
              AllOf(HasSubstr(path.string()), HasSubstr("CRC-32"), HasSubstr("'/points'"),
                    HasSubstr("message 0")));
}

TEST_F(McapHostileTest, ReadPrefixRefusesWhatReadRefuses) {
  LIDARPR_REQUIRE_WRITER();
  // read_prefix(ref, n) of every message, on a recording opened anew: the error of the first
  // that throws.
  const auto prefix_error = [](const fs::path& path, std::size_t n = 4096) {
    return testing::message_of([&] {
      const auto recording = open_mcap(path);
      Bytes out;
      for (std::uint32_t t = 0; t < recording->topics().size(); ++t) {
        for (const MessageRef& ref : recording->messages(t)) recording->read_prefix(ref, n, out);
      }
    });
  };
  for (const std::string compression : {"none", "zstd"}) {
    SCOPED_TRACE(compression);
    std::string why;
    const auto written =
        testing::written_recording("write_mcap.py", "--limit 3 --compression " + compression,
                                   "prefix_" + compression + ".mcap", why);
    ASSERT_TRUE(written) << why;
    const std::string bytes = file_bytes(*written);
    const auto records = mcap_records(bytes);
    {  // a Message Index entry's offset at the chunk's first record, a Schema
      std::string patched_bytes = bytes;
      const auto message_index = first_of(records, 0x07);
      put(patched_bytes, message_index.content() + 2 + 4 + 8, 0, 8);
      const fs::path path = patched(patched_bytes, "prefix_at_schema.mcap");
      EXPECT_THAT(prefix_error(path), AllOf(HasSubstr(path.string()), HasSubstr("not a Message"),
                                            HasSubstr("message 0")));
    }
    {  // a Message record whose length runs past its chunk's records
      std::string patched_bytes = bytes;
      const auto chunk = first_of(records, 0x06);
      // message_start_time, message_end_time, uncompressed_size, uncompressed_crc, the
      // compression's length and name, the records' length
      const std::uint64_t records_start =
          chunk.content() + 32 + get(bytes, chunk.content() + 28, 4) + 8;
      if (compression == "none") {
        const auto message_index = first_of(records, 0x07);
        const std::uint64_t offset = get(bytes, message_index.content() + 2 + 4 + 8, 8);
        put(patched_bytes, records_start + offset + 1, std::uint64_t{1} << 40, 8);
        const fs::path path = patched(patched_bytes, "prefix_long_message.mcap");
        EXPECT_THAT(prefix_error(path), AllOf(HasSubstr(path.string()), HasSubstr("runs past"),
                                              HasSubstr("message 0")));
      } else {  // the zstd frame's magic
        put(patched_bytes, records_start, 0x12345678u, 4);
        const fs::path path = patched(patched_bytes, "prefix_not_zstd.mcap");
        EXPECT_THAT(prefix_error(path),
                    AllOf(HasSubstr(path.string()), HasSubstr("zstd"), HasSubstr("message 0")));
      }
    }
    if (compression == "zstd") {
      // A chunk CRC its records do not have: prefixes do not see it, but the read of the
      // message that ends the chunk decompresses it whole and does.
      std::string patched_bytes = bytes;
      put(patched_bytes, first_of(records, 0x06).content() + 24, 0x12345678u, 4);
      const fs::path path = patched(patched_bytes, "prefix_crc.mcap");
      EXPECT_EQ(prefix_error(path, 0), "(no error)");
      EXPECT_THAT(prefix_error(path, std::numeric_limits<std::size_t>::max()),
                  AllOf(HasSubstr(path.string()), HasSubstr("CRC-32")));
    }
  }
}

TEST_F(McapHostileTest, AMessageRefOfAnotherRecordIsRefused) {
  LIDARPR_REQUIRE_WRITER();
  const std::string bytes = original("--unchunked", "ref.mcap");
  const fs::path path = patched(bytes, "ref.mcap");
  const auto recording = open_mcap(path);
  MessageRef message = recording->messages(recording->topic_index("/points"))[0];
  Bytes out;
  message.block = first_of(mcap_records(bytes), 0x0C).position;  // the Metadata record
  EXPECT_THAT(testing::message_of([&] { recording->read(message, out); }),
              AllOf(HasSubstr(path.string()), HasSubstr("not a Message")));
  EXPECT_THAT(testing::message_of([&] { recording->read_prefix(message, 4096, out); }),
              AllOf(HasSubstr(path.string()), HasSubstr("not a Message"), HasSubstr("message 0")));
  message.topic = 7;
  EXPECT_THAT(testing::message_of([&] { recording->read(message, out); }),
              HasSubstr("out of range"));
  EXPECT_THAT(testing::message_of([&] { recording->read_prefix(message, 4096, out); }),
              HasSubstr("out of range"));
}

}  // namespace
}  // namespace lidarpr::rosbag
