// The ROS 1 bag reader against bags that ROS's own python3-rosbag wrote (tests/rosbag/
// write_ros1_bag.py), and the chunk codecs against the libraries' own compressors. The
// references are independent of the reader: stamps from KITTI's times.txt, cloud bytes from
// the .bin files, record positions from a small walker written here, and hostile bags made
// by patching fields that walker locates.

#include "rosbag/ros1_bag.h"

#include <bzlib.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "rosbag/decompress.h"
#include "rosbag/kitti_expectation.h"
#include "rosbag/message_walk.h"
#include "rosbag/recording_fixture.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::rosbag {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Bytes = std::vector<std::uint8_t>;

using testing::expect_prefixes_of_read;
using testing::file_bytes;
using testing::kFrames;
using testing::kitti_frames;
using testing::kPoseOffsetNs;

// ---------------------------------------------------------------------------------------
// The references: KITTI's files (kitti_expectation.h), and a record walker that trusts the
// bag (rosbag wrote it).

std::uint32_t get32(const std::string& bytes, std::uint64_t position) {
  if (position + 4 > bytes.size()) throw std::runtime_error("test walker: u32 beyond the bag");
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i) {
    value = value << 8 | static_cast<unsigned char>(bytes[position + static_cast<unsigned>(i)]);
  }
  return value;
}

void put32(std::string& bytes, std::uint64_t position, std::uint32_t value) {
  for (unsigned i = 0; i < 4; ++i) bytes[position + i] = static_cast<char>(value >> (8 * i));
}

void put64(std::string& bytes, std::uint64_t position, std::uint64_t value) {
  for (unsigned i = 0; i < 8; ++i) bytes[position + i] = static_cast<char>(value >> (8 * i));
}

/// One record as the format lays it out, with the positions of its parts.
struct RawRecord {
  std::uint64_t position = 0;                                             ///< of header_len
  std::map<std::string, std::pair<std::uint64_t, std::uint32_t>> fields;  ///< value position, size
  std::uint64_t data_length_position = 0;
  std::uint32_t data_length = 0;
  std::uint64_t data_position = 0;
  std::uint8_t op = 0;

  std::uint64_t end() const { return data_position + data_length; }
  std::uint64_t value_position(const std::string& name) const { return fields.at(name).first; }
};

RawRecord raw_record(const std::string& bytes, std::uint64_t position) {
  RawRecord record;
  record.position = position;
  const std::uint32_t header_length = get32(bytes, position);
  std::uint64_t field = position + 4;
  const std::uint64_t header_end = field + header_length;
  while (field < header_end) {
    const std::uint32_t length = get32(bytes, field);
    const std::string text = bytes.substr(field + 4, length);
    const std::size_t equals = text.find('=');
    record.fields[text.substr(0, equals)] = {field + 4 + equals + 1,
                                             static_cast<std::uint32_t>(length - equals - 1)};
    field += 4 + length;
  }
  record.op = static_cast<std::uint8_t>(bytes.at(record.value_position("op")));
  record.data_length_position = header_end;
  record.data_length = get32(bytes, header_end);
  record.data_position = header_end + 4;
  return record;
}

struct BagLayout {
  RawRecord bag_header;
  std::vector<RawRecord> chunks;                      ///< op 0x05, in file order
  std::vector<std::vector<RawRecord>> chunk_indexes;  ///< the op 0x04 records after each
  std::vector<RawRecord> connections;                 ///< the index section's op 0x07
  std::vector<RawRecord> chunk_infos;                 ///< op 0x06
  std::uint64_t index_position = 0;
};

BagLayout walk_bag(const std::string& bytes) {
  BagLayout layout;
  layout.bag_header = raw_record(bytes, 13);
  const std::uint64_t index = get32(bytes, layout.bag_header.value_position("index_pos"));
  layout.index_position = index;
  for (std::uint64_t position = layout.bag_header.end(); position < index;) {
    const RawRecord record = raw_record(bytes, position);
    if (record.op == 0x05) {
      layout.chunks.push_back(record);
      layout.chunk_indexes.emplace_back();
    } else if (record.op == 0x04) {
      layout.chunk_indexes.back().push_back(record);
    }
    position = record.end();
  }
  for (std::uint64_t position = index; position < bytes.size();) {
    const RawRecord record = raw_record(bytes, position);
    (record.op == 0x07 ? layout.connections : layout.chunk_infos).push_back(record);
    position = record.end();
  }
  return layout;
}

// ---------------------------------------------------------------------------------------
// The bags, written once per test binary.

/// KITTI in a bag of `compression` with the xyzi layout and odometry; `extra` options more.
std::optional<fs::path> kitti_bag(const std::string& compression, std::string& why,
                                  const std::string& extra = "") {
  const std::string name = compression + (extra.empty() ? "" : "_small") + ".bag";
  return testing::written_recording(
      "write_ros1_bag.py", "--compression " + compression + " --layout xyzi --poses odom " + extra,
      name, why);
}

/// Every message of every topic of `bag`, by topic then index.
std::vector<std::vector<Bytes>> read_everything(const Recording& bag) {
  std::vector<std::vector<Bytes>> all(bag.topics().size());
  for (std::uint32_t t = 0; t < bag.topics().size(); ++t) {
    for (const MessageRef& ref : bag.messages(t)) bag.read(ref, all[t].emplace_back());
  }
  return all;
}

// ---------------------------------------------------------------------------------------
// The reader on rosbag's bags.

TEST(Ros1BagTest, ListsTopicsWithTypesCountsAndTimes) {
  std::string why;
  const auto path = kitti_bag("lz4", why);
  if (!path) LIDARPR_SKIP() << why;
  const auto frames = kitti_frames(*testing::shared_dir());
  ASSERT_EQ(frames.size(), kFrames);

  const auto bag = open_ros1_bag(*path);
  EXPECT_EQ(bag->container(), "ROS 1 bag");
  ASSERT_EQ(bag->topics().size(), 2u);
  const Topic& points = bag->topics()[bag->topic_index("/points")];
  const Topic& odom = bag->topics()[bag->topic_index("/odom")];
  EXPECT_EQ(points.type, "sensor_msgs/PointCloud2");
  EXPECT_EQ(odom.type, "nav_msgs/Odometry");
  for (const Topic* topic : {&points, &odom}) {
    EXPECT_EQ(topic->encoding, Encoding::kRos1);
    EXPECT_EQ(topic->encoding_text, "ros1");
  }
  EXPECT_EQ(points.message_count, kFrames);
  EXPECT_EQ(odom.message_count, 2 * kFrames);  // at each stamp and 50 ms after
  EXPECT_EQ(points.first_time_ns, frames.front().stamp_ns);
  EXPECT_EQ(points.last_time_ns, frames.back().stamp_ns);
  EXPECT_EQ(odom.first_time_ns, frames.front().stamp_ns);
  EXPECT_EQ(odom.last_time_ns, frames.back().stamp_ns + kPoseOffsetNs);

  const auto refs = bag->messages(bag->topic_index("/points"));
  ASSERT_EQ(refs.size(), kFrames);
  for (std::size_t i = 0; i < refs.size(); ++i) {
    EXPECT_EQ(refs[i].index, i);
    EXPECT_EQ(refs[i].topic, bag->topic_index("/points"));
    EXPECT_EQ(refs[i].log_time_ns, frames[i].stamp_ns) << "cloud " << i;
  }
  const auto poses = bag->messages(bag->topic_index("/odom"));
  ASSERT_EQ(poses.size(), 2 * kFrames);
  for (std::size_t i = 0; i < kFrames; ++i) {
    EXPECT_EQ(poses[2 * i].log_time_ns, frames[i].stamp_ns);
    EXPECT_EQ(poses[2 * i + 1].log_time_ns, frames[i].stamp_ns + kPoseOffsetNs);
  }
  EXPECT_THAT([&] { bag->messages(2); }, testing::ThrowsError(HasSubstr(path->string())));
  EXPECT_THAT([&] { bag->topic_index("/velodyne_points"); },
              testing::ThrowsError(HasSubstr("/points")));
}

TEST(Ros1BagTest, EveryCompressionGivesTheSameBytes) {
  std::string why;
  const auto none = kitti_bag("none", why);
  const auto bz2 = kitti_bag("bz2", why);
  const auto lz4 = kitti_bag("lz4", why);
  if (!none || !bz2 || !lz4) LIDARPR_SKIP() << why;
  const auto reference = read_everything(*open_ros1_bag(*none));
  ASSERT_EQ(reference.size(), 2u);
  for (const fs::path& path : {*bz2, *lz4}) {
    SCOPED_TRACE(path.filename().string());
    const auto bag = open_ros1_bag(path);
    const auto messages = read_everything(*bag);
    ASSERT_EQ(messages.size(), reference.size());
    for (std::size_t t = 0; t < messages.size(); ++t) {
      ASSERT_EQ(messages[t].size(), reference[t].size());
      for (std::size_t i = 0; i < messages[t].size(); ++i) {
        EXPECT_TRUE(messages[t][i] == reference[t][i]) << "topic " << t << " message " << i;
      }
    }
  }
}

TEST(Ros1BagTest, XyziCloudCarriesTheKittiFileVerbatim) {
  std::string why;
  const auto path = kitti_bag("lz4", why);
  if (!path) LIDARPR_SKIP() << why;
  const auto frames = kitti_frames(*testing::shared_dir());
  const auto bag = open_ros1_bag(*path);
  const auto refs = bag->messages(bag->topic_index("/points"));
  ASSERT_EQ(refs.size(), frames.size());
  Bytes message;
  for (std::size_t i = 0; i < refs.size(); ++i) {
    SCOPED_TRACE(frames[i].bin.string());
    bag->read(refs[i], message);
    const std::string bin = file_bytes(frames[i].bin);
    // ROS 1 serialisation ends a PointCloud2 with data (u32 length, bytes) and is_dense (u8).
    ASSERT_GT(message.size(), bin.size() + 5);
    const std::size_t data = message.size() - 1 - bin.size();
    const std::string text(message.begin(), message.end());
    EXPECT_EQ(get32(text, data - 4), bin.size());
    EXPECT_TRUE(
        std::equal(bin.begin(), bin.end(), text.begin() + static_cast<std::ptrdiff_t>(data)));
    EXPECT_EQ(message.back(), 1u);  // is_dense
  }
}

TEST(Ros1BagTest, RefsPointAtTheMessageRecordsInTheirChunks) {
  // In an uncompressed bag a chunk's data is the decompressed chunk, so the walker here reads
  // each message's record at block's data + offset on its own.
  std::string why;
  const auto path = kitti_bag("none", why);
  if (!path) LIDARPR_SKIP() << why;
  const std::string bytes = file_bytes(*path);
  const BagLayout layout = walk_bag(bytes);
  std::map<std::uint64_t, const RawRecord*> chunks;
  for (const RawRecord& chunk : layout.chunks) chunks[chunk.position] = &chunk;
  EXPECT_EQ(layout.chunks.size(), layout.chunk_infos.size());

  const auto bag = open_ros1_bag(*path);
  Bytes message;
  std::size_t checked = 0;
  for (std::uint32_t t = 0; t < bag->topics().size(); ++t) {
    for (const MessageRef& ref : bag->messages(t)) {
      ASSERT_EQ(chunks.count(ref.block), 1u) << "block " << ref.block << " is not a chunk record";
      const RawRecord record = raw_record(bytes, chunks[ref.block]->data_position + ref.offset);
      ASSERT_EQ(record.op, 0x02);
      bag->read(ref, message);
      EXPECT_EQ(message.size(), record.data_length);
      EXPECT_EQ(bytes.compare(record.data_position, record.data_length,
                              std::string(message.begin(), message.end())),
                0);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * kFrames);
}

TEST(Ros1BagTest, TwoThreadsReadTheSameBytes) {
  std::string why;
  const auto path = kitti_bag("lz4", why);
  if (!path) LIDARPR_SKIP() << why;
  const auto bag = open_ros1_bag(*path);
  const auto reference = read_everything(*bag);
  std::vector<MessageRef> refs;
  for (std::uint32_t t = 0; t < bag->topics().size(); ++t) {
    for (const MessageRef& ref : bag->messages(t)) refs.push_back(ref);
  }
  std::atomic<int> mismatches{0};
  // One thread forwards, one backwards: their chunks interleave and each keeps its own cache.
  const auto reader = [&](bool backwards) {
    Bytes message;
    for (std::size_t k = 0; k < refs.size(); ++k) {
      const MessageRef& ref = refs[backwards ? refs.size() - 1 - k : k];
      bag->read(ref, message);
      if (message != reference[ref.topic][ref.index]) ++mismatches;
    }
  };
  std::thread forwards(reader, false), backwards(reader, true);
  forwards.join();
  backwards.join();
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Ros1BagTest, APrefixIsTheStartOfTheMessageInEveryCompression) {
  std::string why;
  const auto none = kitti_bag("none", why, "--limit 3");
  const auto bz2 = kitti_bag("bz2", why, "--limit 3");
  const auto lz4 = kitti_bag("lz4", why, "--limit 3");
  if (!none || !bz2 || !lz4) LIDARPR_SKIP() << why;
  for (const fs::path& path : {*none, *bz2, *lz4}) {
    SCOPED_TRACE(path.filename().string());
    expect_prefixes_of_read([&] { return open_ros1_bag(path); });
  }
}

/// A bag with no connection and no chunk: magic, a bag header whose index is empty.
std::string empty_bag() {
  std::string header;
  const auto field = [&](const std::string& name, const std::string& value) {
    std::string length(4, '\0');
    put32(length, 0, static_cast<std::uint32_t>(name.size() + 1 + value.size()));
    header += length + name + "=" + value;
  };
  std::string u64(8, '\0'), u32(4, '\0');
  field("op", std::string(1, '\x03'));
  field("conn_count", u32);
  field("chunk_count", u32);
  // index_pos's field: its length, "index_pos=", 8 bytes; then data_len 0: the record's end
  const std::uint64_t index = 13 + 4 + (header.size() + 4 + 10 + 8) + 4;
  put64(u64, 0, index);
  field("index_pos", u64);
  std::string bag = "#ROSBAG V2.0\n";
  std::string length(4, '\0');
  put32(length, 0, static_cast<std::uint32_t>(header.size()));
  bag += length + header;
  put32(length, 0, 0);
  return bag + length;
}

TEST(Ros1BagTest, EmptyBagHasNoTopics) {
  const testing::TempDir folder;
  const fs::path path = folder.write("empty.bag", empty_bag());
  const auto bag = open_ros1_bag(path);
  EXPECT_TRUE(bag->topics().empty());
  EXPECT_THAT([&] { bag->messages(0); }, testing::ThrowsError(HasSubstr("empty.bag")));
}

TEST(Ros1BagTest, RefusesWhatIsNoBag) {
  const testing::TempDir folder;
  const auto error_of = [&](const fs::path& path) {
    return testing::message_of([&] { open_ros1_bag(path); });
  };
  const fs::path text = folder.write("notes.bag", "hello, not a bag\n");
  EXPECT_THAT(error_of(text), HasSubstr("notes.bag: not a ROS 1 bag: it starts with 'hello"));
  const fs::path empty = folder.write("empty.bag", "");
  EXPECT_THAT(error_of(empty), HasSubstr("empty.bag: not a ROS 1 bag"));
  const fs::path old = folder.write("old.bag", "#ROSRECORD V1.2\n" + std::string(4096, ' '));
  EXPECT_THAT(error_of(old), HasSubstr("only format 2.0 is read"));
  const fs::path fifo = folder / "pipe.bag";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(error_of(fifo), HasSubstr("pipe.bag"));
  EXPECT_THAT(error_of(folder / "missing.bag"), HasSubstr("missing.bag"));
}

// ---------------------------------------------------------------------------------------
// Hostile bags: each a lidarpr::Error naming the file, in a child process that may map at
// most 1 GiB more than the test does, so that a crash or a huge allocation shows.

constexpr std::uint64_t kHeadroomBytes = std::uint64_t{1} << 30;

std::uint64_t mapped_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

/// Opens `path` and reads all it lists; exits 0 when that throws lidarpr::Error naming the
/// file and saying `expected`, else prints what happened and exits non-zero.
[[noreturn]] void open_and_read_within(const fs::path& path, const std::string& expected,
                                       std::uint64_t address_space) {
  const rlimit limit{address_space, address_space};
  ::setrlimit(RLIMIT_AS, &limit);
  int code = 1;
  try {
    read_everything(*open_ros1_bag(path));
    std::fprintf(stderr, "no error\n");
  } catch (const Error& error) {
    const std::string message = error.what();
    if (message.find(path.string()) != std::string::npos &&
        message.find(expected) != std::string::npos) {
      code = 0;
    } else {
      std::fprintf(stderr, "the error lacks the path or '%s': %s\n", expected.c_str(),
                   message.c_str());
    }
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "allocated more than 1 GiB (std::bad_alloc)\n");
    code = 2;
  } catch (const std::exception& other) {
    std::fprintf(stderr, "not a lidarpr::Error: %s\n", other.what());
    code = 3;
  }
  std::fflush(stderr);
  std::_Exit(code);
}

struct Corruption {
  std::string name;
  std::function<void(std::string& bytes, const BagLayout& layout)> patch;
  std::string expected;  ///< in the error message, besides the path
};

void truncate_at(std::string& bytes, std::uint64_t size) {
  bytes.resize(size);
}

std::vector<Corruption> corruptions() {
  constexpr std::uint32_t kHuge32 = 0xFFFFFFF0u;
  const auto header = [](const BagLayout& l) -> const RawRecord& { return l.bag_header; };
  const auto chunk = [](const BagLayout& l) -> const RawRecord& { return l.chunks.front(); };
  const auto index_data = [](const BagLayout& l) -> const RawRecord& {
    return l.chunk_indexes.front().front();
  };
  const auto connection = [](const BagLayout& l) -> const RawRecord& {
    return l.connections.front();
  };
  const auto chunk_info = [](const BagLayout& l) -> const RawRecord& {
    return l.chunk_infos.front();
  };
  return {
      {"truncated inside the magic", [](std::string& b, const BagLayout&) { truncate_at(b, 7); },
       "not a ROS 1 bag"},
      {"truncated inside the bag header",
       [&](std::string& b, const BagLayout& l) { truncate_at(b, header(l).position + 20); },
       "truncated"},
      {"truncated inside a chunk",
       [&](std::string& b, const BagLayout& l) {
         truncate_at(b, chunk(l).data_position + chunk(l).data_length / 2);
       },
       "index_pos"},
      {"truncated inside the index",
       [](std::string& b, const BagLayout& l) { truncate_at(b, l.index_position + 10); },
       "truncated"},
      {"truncated inside the last chunk info",
       [](std::string& b, const BagLayout&) { truncate_at(b, b.size() - 3); }, "truncated"},
      {"not indexed (index_pos 0)",
       [&](std::string& b, const BagLayout& l) {
         put64(b, header(l).value_position("index_pos"), 0);
       },
       "rosbag reindex"},
      {"index_pos huge",
       [&](std::string& b, const BagLayout& l) {
         put64(b, header(l).value_position("index_pos"), std::uint64_t{1} << 60);
       },
       "index_pos"},
      {"conn_count huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, header(l).value_position("conn_count"), kHuge32);
       },
       "connections"},
      {"chunk_count one more",
       [&](std::string& b, const BagLayout& l) {
         put32(b, header(l).value_position("chunk_count"),
               static_cast<std::uint32_t>(l.chunk_infos.size() + 1));
       },
       "truncated"},
      {"bag header header_len huge",
       [&](std::string& b, const BagLayout& l) { put32(b, header(l).position, kHuge32); },
       "header_len"},
      {"bag header field_len huge",
       [&](std::string& b, const BagLayout& l) { put32(b, header(l).position + 4, kHuge32); },
       "header field"},
      {"bag header without conn_count",
       [&](std::string& b, const BagLayout& l) {
         b.replace(header(l).value_position("conn_count") - 11, 10, "conn_xount");
       },
       "conn_count"},
      {"chunk header_len huge",
       [&](std::string& b, const BagLayout& l) { put32(b, chunk(l).position, kHuge32); },
       "header_len"},
      {"chunk data_len huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, chunk(l).data_length_position, kHuge32);
       },
       "runs past the end of the file"},
      {"chunk size beyond the limit",
       [&](std::string& b, const BagLayout& l) {
         put32(b, chunk(l).value_position("size"), 0xFFFFFFFFu);
       },
       "more than"},
      {"chunk size 2 GiB that its stream does not hold",
       [&](std::string& b, const BagLayout& l) {
         put32(b, chunk(l).value_position("size"), 0x7FFFFFF0u);
       },
       "declared"},
      {"chunk size one byte short",
       [&](std::string& b, const BagLayout& l) {
         const std::uint64_t at = chunk(l).value_position("size");
         put32(b, at, get32(b, at) - 1);
       },
       "declared"},
      {"chunk compression unknown",
       [&](std::string& b, const BagLayout& l) {
         b.replace(chunk(l).value_position("compression"), 3, "lz5");
       },
       "unknown chunk compression 'lz5'"},
      {"chunk stream not lz4",
       [&](std::string& b, const BagLayout& l) { put32(b, chunk(l).data_position, 0x12345678u); },
       "lz4"},
      {"index data count huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, index_data(l).value_position("count"), kHuge32);
       },
       "count"},
      {"index data data_len huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, index_data(l).data_length_position, kHuge32);
       },
       "runs past the end of the file"},
      {"index data offset beyond the chunk",
       [&](std::string& b, const BagLayout& l) {
         put32(b, index_data(l).data_position + 8, kHuge32);
       },
       "beyond"},
      {"index data offset at the chunk's connection record",
       [&](std::string& b, const BagLayout& l) { put32(b, index_data(l).data_position + 8, 0); },
       "expected a message data (op 0x02) record"},
      {"connection data_len huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, connection(l).data_length_position, kHuge32);
       },
       "runs past the end of the file"},
      {"chunk info count huge",
       [&](std::string& b, const BagLayout& l) {
         put32(b, chunk_info(l).value_position("count"), kHuge32);
       },
       "count"},
      {"chunk info pointing outside the file",
       [&](std::string& b, const BagLayout& l) {
         put64(b, chunk_info(l).value_position("chunk_pos"), b.size() + 100);
       },
       "chunk_pos"},
      {"chunk info pointing into a chunk's data",
       [&](std::string& b, const BagLayout& l) {
         put64(b, chunk_info(l).value_position("chunk_pos"), chunk(l).data_position + 1000);
       },
       "listed by the chunk info record at byte"},
  };
}

TEST(Ros1BagHostileTest, EachCorruptionIsAnErrorNamingTheFile) {
  std::string why;
  const auto path = kitti_bag("lz4", why, "--limit 3");
  if (!path) LIDARPR_SKIP() << why;
  const std::string valid = file_bytes(*path);
  const BagLayout layout = walk_bag(valid);
  ASSERT_FALSE(layout.chunks.empty());
  ASSERT_FALSE(layout.chunk_indexes.front().empty());
  ASSERT_EQ(read_everything(*open_ros1_bag(*path)).size(), 2u);  // the bag itself reads

  GTEST_FLAG_SET(death_test_style, "fast");  // a forked child inherits the written bags
  const testing::TempDir folder;
  const std::uint64_t address_space = mapped_bytes() + kHeadroomBytes;
  for (const Corruption& corruption : corruptions()) {
    SCOPED_TRACE(corruption.name);
    std::string bytes = valid;
    corruption.patch(bytes, layout);
    const fs::path hostile = folder.write("hostile.bag", bytes);
    EXPECT_EXIT(open_and_read_within(hostile, corruption.expected, address_space),
                ::testing::ExitedWithCode(0), "");
  }
}

TEST(Ros1BagHostileTest, EncryptedBagIsRefused) {
  // rosbag's AES encryption adds an `encryptor` field to the bag header; added here in
  // place of as many bytes of the header's padding, so that every position stays.
  std::string why;
  const auto path = kitti_bag("lz4", why, "--limit 3");
  if (!path) LIDARPR_SKIP() << why;
  std::string bytes = file_bytes(*path);
  const RawRecord header = walk_bag(bytes).bag_header;
  const std::string field = "encryptor=rosbag/AesCbcEncryptor";
  std::string length(4, '\0');
  put32(length, 0, static_cast<std::uint32_t>(field.size()));
  const std::uint32_t header_length = get32(bytes, header.position);
  const auto added = static_cast<std::uint32_t>(4 + field.size());
  ASSERT_GT(header.data_length, added);
  std::string patched = bytes.substr(0, header.data_length_position) + length + field;
  std::string data_length(4, '\0');
  put32(data_length, 0, header.data_length - added);
  patched += data_length + bytes.substr(header.data_position + added);
  put32(patched, header.position, header_length + added);
  ASSERT_EQ(patched.size(), bytes.size());
  const testing::TempDir folder;
  const fs::path encrypted = folder.write("encrypted.bag", patched);
  EXPECT_THAT([&] { open_ros1_bag(encrypted); },
              testing::ThrowsError(AllOf(HasSubstr("encrypted.bag"), HasSubstr("encrypted"),
                                         HasSubstr("rosbag decrypt"))));
}

TEST(Ros1BagHostileTest, MessageOfAnotherConnectionIsAnError) {
  // Two connections' index data after one chunk: the first's first offset set to the
  // second's, so the record there names the other connection.
  std::string why;
  const auto path = kitti_bag("lz4", why, "--limit 3");
  if (!path) LIDARPR_SKIP() << why;
  std::string bytes = file_bytes(*path);
  const BagLayout layout = walk_bag(bytes);
  const auto shared_chunk =
      std::find_if(layout.chunk_indexes.begin(), layout.chunk_indexes.end(),
                   [](const std::vector<RawRecord>& index) { return index.size() >= 2; });
  ASSERT_NE(shared_chunk, layout.chunk_indexes.end()) << "no chunk holds two connections";
  const RawRecord& first = (*shared_chunk)[0];
  const RawRecord& second = (*shared_chunk)[1];
  put32(bytes, first.data_position + 8, get32(bytes, second.data_position + 8));
  const testing::TempDir folder;
  const fs::path hostile = folder.write("swapped.bag", bytes);
  const auto bag = open_ros1_bag(hostile);
  EXPECT_THAT([&] { read_everything(*bag); },
              testing::ThrowsError(AllOf(HasSubstr("swapped.bag"), HasSubstr("of connection"))));
  const auto fresh = open_ros1_bag(hostile);  // no chunk of it in this thread's cache
  EXPECT_THAT(
      [&] {
        Bytes prefix;
        for (std::uint32_t t = 0; t < fresh->topics().size(); ++t) {
          for (const MessageRef& ref : fresh->messages(t)) fresh->read_prefix(ref, 4096, prefix);
        }
      },
      testing::ThrowsError(AllOf(HasSubstr("swapped.bag"), HasSubstr("of connection"))));
}

TEST(Ros1BagHostileTest, ReadPrefixRefusesWhatReadRefuses) {
  std::string why;
  const auto lz4 = kitti_bag("lz4", why, "--limit 3");
  const auto none = kitti_bag("none", why, "--limit 3");
  if (!lz4 || !none) LIDARPR_SKIP() << why;
  const testing::TempDir folder;
  // Every message of the bag by read_prefix (4096 bytes, and all): the error of the first
  // that throws.
  const auto prefix_error = [](const fs::path& path) {
    return testing::message_of([&] {
      const auto bag = open_ros1_bag(path);
      Bytes bytes;
      for (const std::size_t n : {std::size_t{4096}, std::numeric_limits<std::size_t>::max()}) {
        for (std::uint32_t t = 0; t < bag->topics().size(); ++t) {
          for (const MessageRef& ref : bag->messages(t)) bag->read_prefix(ref, n, bytes);
        }
      }
    });
  };
  {  // the first chunk's lz4 frame without its magic
    std::string bytes = file_bytes(*lz4);
    put32(bytes, walk_bag(bytes).chunks.front().data_position, 0x12345678u);
    const fs::path hostile = folder.write("not_lz4.bag", bytes);
    EXPECT_THAT(prefix_error(hostile), AllOf(HasSubstr("not_lz4.bag"), HasSubstr("lz4"),
                                             HasSubstr("topic '"), HasSubstr("message 0")));
  }
  {  // an index offset at the chunk's connection record, in a compressed and a stored chunk
    for (const fs::path& path : {*lz4, *none}) {
      std::string bytes = file_bytes(path);
      put32(bytes, walk_bag(bytes).chunk_indexes.front().front().data_position + 8, 0);
      const fs::path hostile = folder.write("connection_" + path.filename().string(), bytes);
      EXPECT_THAT(prefix_error(hostile),
                  AllOf(HasSubstr(hostile.string()), HasSubstr("message 0"),
                        HasSubstr("expected a message data (op 0x02) record")));
    }
  }
  {  // a message data record's header_len past its stored chunk's end
    std::string bytes = file_bytes(*none);
    const BagLayout layout = walk_bag(bytes);
    const std::uint64_t offset =
        get32(bytes, layout.chunk_indexes.front().front().data_position + 8);
    put32(bytes, layout.chunks.front().data_position + offset, 0x7FFFFFF0u);
    const fs::path hostile = folder.write("long_header.bag", bytes);
    EXPECT_THAT(prefix_error(hostile), AllOf(HasSubstr("long_header.bag"), HasSubstr("message 0"),
                                             HasSubstr("runs past the chunk's end")));
  }
}

// ---------------------------------------------------------------------------------------
// The codecs against the libraries' own compressors.

/// Compressible bytes with a fixed seed: runs of a few values, as clouds' padding and
/// quantised coordinates give.
Bytes sample_bytes(std::size_t size, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_int_distribution<int> value(0, 7), run(1, 64);
  Bytes bytes;
  while (bytes.size() < size)
    bytes.insert(bytes.end(), static_cast<std::size_t>(run(generator)),
                 static_cast<std::uint8_t>(value(generator)));
  bytes.resize(size);
  return bytes;
}

Bytes bz2_compress(const Bytes& data) {
  Bytes out(data.size() + data.size() / 100 + 600);
  auto size = static_cast<unsigned>(out.size());
  char nothing = 0;  // libbz2 refuses a null source, even of 0 bytes
  char* source =
      data.empty() ? &nothing : const_cast<char*>(reinterpret_cast<const char*>(data.data()));
  // libbz2 takes non-const pointers; it does not write the source.
  EXPECT_EQ(BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(out.data()), &size, source,
                                     static_cast<unsigned>(data.size()), 9, 0, 0),
            BZ_OK);
  out.resize(size);
  return out;
}

Bytes lz4_compress(const Bytes& data) {
  Bytes out(LZ4F_compressFrameBound(data.size(), nullptr));
  const std::size_t size =
      LZ4F_compressFrame(out.data(), out.size(), data.data(), data.size(), nullptr);
  EXPECT_FALSE(LZ4F_isError(size));
  out.resize(size);
  return out;
}

Bytes zstd_compress(const Bytes& data) {
  Bytes out(ZSTD_compressBound(data.size()));
  const std::size_t size = ZSTD_compress(out.data(), out.size(), data.data(), data.size(), 3);
  EXPECT_FALSE(ZSTD_isError(size));
  out.resize(size);
  return out;
}

struct Codec {
  Compression compression;
  Bytes (*compress)(const Bytes&);
};

const std::vector<Codec>& codecs() {
  static const std::vector<Codec> all{{Compression::kBz2, bz2_compress},
                                      {Compression::kLz4, lz4_compress},
                                      {Compression::kZstd, zstd_compress}};
  return all;
}

std::string decompress_error(Compression compression, const Bytes& stream, std::uint64_t size) {
  Bytes out;
  return testing::message_of([&] {
    decompress(compression, stream.data(), stream.size(), size, out, "chunk.bin: chunk 7");
  });
}

TEST(DecompressTest, RoundTripsTheLibrariesOwnStreams) {
  // 3 MiB of runs compress far below the first window, so the output window grows too.
  for (const std::size_t size :
       {std::size_t{0}, std::size_t{1}, std::size_t{4096}, std::size_t{3} << 20}) {
    const Bytes data = sample_bytes(size, 7);
    for (const Codec& codec : codecs()) {
      SCOPED_TRACE(compression_names().name(codec.compression) + " of " + std::to_string(size));
      const Bytes stream = codec.compress(data);
      Bytes out(17, 0xAB);  // stale content must go
      decompress(codec.compression, stream.data(), stream.size(), data.size(), out, "test");
      EXPECT_TRUE(out == data);
    }
    Bytes out;
    decompress(Compression::kNone, data.data(), data.size(), data.size(), out, "test");
    EXPECT_TRUE(out == data);
  }
}

TEST(DecompressTest, ConcatenatedFramesAreOneStream) {
  const Bytes a = sample_bytes(5000, 1), b = sample_bytes(7000, 2);
  Bytes whole = a;
  whole.insert(whole.end(), b.begin(), b.end());
  for (const Codec& codec : codecs()) {
    if (codec.compression == Compression::kBz2) continue;  // one bzip2 stream per chunk
    Bytes stream = codec.compress(a);
    const Bytes second = codec.compress(b);
    stream.insert(stream.end(), second.begin(), second.end());
    Bytes out;
    decompress(codec.compression, stream.data(), stream.size(), whole.size(), out, "test");
    EXPECT_TRUE(out == whole) << compression_names().name(codec.compression);
  }
}

TEST(DecompressTest, RefusesADeclaredSizeAboveTheLimitBeforeAllocating) {
  const Bytes data = sample_bytes(100, 3);
  for (const Compression compression :
       {Compression::kNone, Compression::kBz2, Compression::kLz4, Compression::kZstd}) {
    Bytes out;
    EXPECT_THAT(testing::message_of([&] {
                  decompress(compression, data.data(), data.size(), kMaxChunkBytes + 1, out,
                             "chunk.bin: chunk 7");
                }),
                AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("more than")));
    EXPECT_EQ(out.capacity(), 0u);
  }
}

TEST(DecompressTest, ADeclaredSizeTheStreamDoesNotHoldAllocatesLittle) {
  const Bytes data = sample_bytes(1000, 4);
  for (const Codec& codec : codecs()) {
    SCOPED_TRACE(compression_names().name(codec.compression));
    const Bytes stream = codec.compress(data);
    Bytes out;
    EXPECT_THAT(testing::message_of([&] {
                  decompress(codec.compression, stream.data(), stream.size(), kMaxChunkBytes, out,
                             "chunk.bin: chunk 7");
                }),
                AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("1000 bytes")));
    EXPECT_LT(out.capacity(), std::size_t{64} << 20);
  }
}

TEST(DecompressTest, AnotherSizeIsAnError) {
  const Bytes data = sample_bytes(10000, 5);
  for (const Codec& codec : codecs()) {
    SCOPED_TRACE(compression_names().name(codec.compression));
    const Bytes stream = codec.compress(data);
    EXPECT_THAT(
        decompress_error(codec.compression, stream, data.size() - 1),
        AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("9999"), HasSubstr("declared")));
    EXPECT_THAT(
        decompress_error(codec.compression, stream, data.size() + 1),
        AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("10000 bytes, 10001 declared")));
  }
  EXPECT_THAT(decompress_error(Compression::kNone, data, data.size() + 1),
              StartsWith("chunk.bin: chunk 7: 10000 bytes stored uncompressed, 10001 declared"));
}

TEST(DecompressTest, CorruptTruncatedOrTrailedStreamsAreErrors) {
  const Bytes data = sample_bytes(200000, 6);
  for (const Codec& codec : codecs()) {
    SCOPED_TRACE(compression_names().name(codec.compression));
    const Bytes stream = codec.compress(data);
    Bytes corrupt = stream;
    for (std::size_t i = 0; i < 4; ++i) corrupt[i] ^= 0x5A;  // the magic
    EXPECT_THAT(decompress_error(codec.compression, corrupt, data.size()),
                StartsWith("chunk.bin: chunk 7: "));
    Bytes scrambled = stream;  // inside the blocks: a checksum or the structure breaks
    for (std::size_t i = scrambled.size() / 3; i < scrambled.size() * 2 / 3; ++i)
      scrambled[i] = 0xFF;
    EXPECT_THAT(decompress_error(codec.compression, scrambled, data.size()),
                StartsWith("chunk.bin: chunk 7: "));
    for (const std::size_t keep :
         {std::size_t{0}, std::size_t{3}, stream.size() / 2, stream.size() - 1}) {
      const Bytes truncated(stream.begin(), stream.begin() + static_cast<std::ptrdiff_t>(keep));
      EXPECT_THAT(decompress_error(codec.compression, truncated, data.size()),
                  StartsWith("chunk.bin: chunk 7: "))
          << "kept " << keep << " of " << stream.size();
    }
    Bytes trailed = stream;
    trailed.insert(trailed.end(), {'j', 'u', 'n', 'k', '!'});
    EXPECT_THAT(decompress_error(codec.compression, trailed, data.size()),
                StartsWith("chunk.bin: chunk 7: "));
  }
}

std::string prefix_error(Compression compression, const Bytes& stream, std::uint64_t size,
                         std::uint64_t prefix) {
  Bytes out;
  return testing::message_of([&] {
    decompress_prefix(compression, stream.data(), stream.size(), size, prefix, out,
                      "chunk.bin: chunk 7");
  });
}

TEST(DecompressTest, APrefixIsTheFirstBytesOfTheWholeDecompression) {
  for (const std::size_t size :
       {std::size_t{0}, std::size_t{1}, std::size_t{4096}, std::size_t{3} << 20}) {
    const Bytes data = sample_bytes(size, 8);
    std::vector<std::pair<Compression, Bytes>> streams{{Compression::kNone, data}};
    for (const Codec& codec : codecs())
      streams.emplace_back(codec.compression, codec.compress(data));
    for (const auto& [compression, stream] : streams) {
      Bytes whole;
      decompress(compression, stream.data(), stream.size(), size, whole, "test");
      ASSERT_TRUE(whole == data);
      for (const std::size_t prefix :
           {std::size_t{0}, std::size_t{1}, std::size_t{100}, std::size_t{4096}, std::size_t{65537},
            size / 2, size > 0 ? size - 1 : 0, size, size + 1, size + 10}) {
        SCOPED_TRACE(compression_names().name(compression) + " of " + std::to_string(size) +
                     ", prefix " + std::to_string(prefix));
        Bytes out(17, 0xAB);  // stale content must go
        decompress_prefix(compression, stream.data(), stream.size(), size, prefix, out, "test");
        ASSERT_EQ(out.size(), std::min(prefix, size));
        EXPECT_TRUE(std::equal(out.begin(), out.end(), whole.begin()));
      }
    }
  }
}

TEST(DecompressTest, APrefixSpansConcatenatedFrames) {
  const Bytes a = sample_bytes(5000, 1), b = sample_bytes(7000, 2);
  Bytes whole = a;
  whole.insert(whole.end(), b.begin(), b.end());
  for (const Codec& codec : codecs()) {
    if (codec.compression == Compression::kBz2) continue;  // one bzip2 stream per chunk
    SCOPED_TRACE(compression_names().name(codec.compression));
    Bytes stream = codec.compress(a);
    const Bytes second = codec.compress(b);
    stream.insert(stream.end(), second.begin(), second.end());
    for (const std::size_t prefix :
         {std::size_t{4999}, std::size_t{5000}, std::size_t{5001}, std::size_t{9000}}) {
      Bytes out;
      decompress_prefix(codec.compression, stream.data(), stream.size(), whole.size(), prefix, out,
                        "test");
      EXPECT_TRUE(out == Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(prefix)))
          << "prefix " << prefix;
    }
  }
}

TEST(DecompressTest, APrefixRefusesADeclaredSizeAboveTheLimitBeforeAllocating) {
  const Bytes data = sample_bytes(100, 3);
  for (const Compression compression :
       {Compression::kNone, Compression::kBz2, Compression::kLz4, Compression::kZstd}) {
    Bytes out;
    EXPECT_THAT(testing::message_of([&] {
                  decompress_prefix(compression, data.data(), data.size(), kMaxChunkBytes + 1, 10,
                                    out, "chunk.bin: chunk 7");
                }),
                AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("more than")));
    EXPECT_EQ(out.capacity(), 0u);
  }
}

TEST(DecompressTest, APrefixOfAStreamThatHoldsLessThanDeclaredAllocatesLittle) {
  // Decoded as far as the prefix needs: a stream that holds it reads; one that ends before
  // it is an error, and neither allocates the declared size.
  const Bytes data = sample_bytes(1000, 4);
  for (const Codec& codec : codecs()) {
    SCOPED_TRACE(compression_names().name(codec.compression));
    const Bytes stream = codec.compress(data);
    Bytes out;
    if (codec.compression == Compression::kZstd) {
      // Its frame states its size, checked against the declared one before decoding.
      EXPECT_THAT(prefix_error(codec.compression, stream, kMaxChunkBytes, 600),
                  HasSubstr("the zstd frame says it holds 1000 bytes"));
      continue;
    }
    decompress_prefix(codec.compression, stream.data(), stream.size(), kMaxChunkBytes, 600, out,
                      "chunk.bin: chunk 7");
    EXPECT_TRUE(out == Bytes(data.begin(), data.begin() + 600));
    EXPECT_LT(out.capacity(), std::size_t{64} << 20);
    EXPECT_THAT(prefix_error(codec.compression, stream, kMaxChunkBytes, 2000),
                AllOf(StartsWith("chunk.bin: chunk 7: "), HasSubstr("1000 bytes")));
  }
  EXPECT_THAT(prefix_error(Compression::kNone, data, data.size() + 1, 10),
              StartsWith("chunk.bin: chunk 7: 1000 bytes stored uncompressed, 1001 declared"));
}

TEST(DecompressTest, APrefixOfACorruptOrTruncatedStreamIsAnError) {
  const Bytes data = sample_bytes(200000, 6);
  for (const Codec& codec : codecs()) {
    SCOPED_TRACE(compression_names().name(codec.compression));
    const Bytes stream = codec.compress(data);
    Bytes corrupt = stream;
    for (std::size_t i = 0; i < 4; ++i) corrupt[i] ^= 0x5A;  // the magic
    EXPECT_THAT(prefix_error(codec.compression, corrupt, data.size(), 1),
                StartsWith("chunk.bin: chunk 7: "));
    for (const std::size_t keep : {std::size_t{0}, std::size_t{3}, stream.size() / 2}) {
      const Bytes truncated(stream.begin(), stream.begin() + static_cast<std::ptrdiff_t>(keep));
      EXPECT_THAT(prefix_error(codec.compression, truncated, data.size(), data.size() - 1),
                  StartsWith("chunk.bin: chunk 7: "))
          << "kept " << keep << " of " << stream.size();
    }
    // Trailing garbage lies after every prefix but the whole chunk, which decompress() reads.
    Bytes trailed = stream;
    trailed.insert(trailed.end(), {'j', 'u', 'n', 'k', '!'});
    Bytes out;
    decompress_prefix(codec.compression, trailed.data(), trailed.size(), data.size(), 4096, out,
                      "test");
    EXPECT_TRUE(out == Bytes(data.begin(), data.begin() + 4096));
    EXPECT_THAT(prefix_error(codec.compression, trailed, data.size(), data.size()),
                StartsWith("chunk.bin: chunk 7: "));
  }
}

}  // namespace
}  // namespace lidarpr::rosbag
