// The ROS 2 readers (a rosbag2 sqlite3 file, a bag folder of split files) against bags that
// tests/rosbag/write_db3.py wrote with Python's sqlite3 and its own CDR encoder. The
// references are independent of the readers: stamps from KITTI's times.txt, cloud bytes
// from the .bin files (found in each CDR message by the walker of message_walk.h), and damaged
// bags made with Python's sqlite3.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "rosbag/kitti_expectation.h"
#include "rosbag/mcap_file.h"
#include "rosbag/message_walk.h"
#include "rosbag/recording_fixture.h"
#include "rosbag/ros2_db3.h"
#include "rosbag/ros2_folder.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::rosbag {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using testing::error_reading;
using ::testing::HasSubstr;
using testing::Listing;
using testing::listing;
using testing::point_cloud2_data;
using Bytes = std::vector<std::uint8_t>;

using testing::kFrames;
using testing::kPoseOffsetNs;

/// Skips the test unless `writer` can write `name` with `arguments`; else `var` is its path.
#define LIDARPR_WRITTEN(var, writer, arguments, name)                            \
  std::string var##_why;                                                         \
  const auto var##_written =                                                     \
      ::lidarpr::testing::written_recording(writer, arguments, name, var##_why); \
  if (!var##_written) LIDARPR_SKIP() << var##_why;                               \
  const fs::path var = *var##_written

// ---------------------------------------------------------------------------------------
// The references.

/// Runs a Python snippet with sqlite3 imported and the database `path` connected as `db`,
/// committed after.
void run_sql(const testing::TempDir& folder, const fs::path& path, const std::string& code) {
  const fs::path script =
      folder.write("edit.py", "import sqlite3, sys\ndb = sqlite3.connect(sys.argv[1])\n" + code +
                                  "\ndb.commit()\ndb.close()\n");
  const auto result = testing::run_command("'" + testing::python_binary() + "' '" +
                                           script.string() + "' '" + path.string() + "'");
  ASSERT_EQ(result.exit_code, 0) << result.output;
}

void expect_same_topics(const Recording& found, const Recording& expected) {
  ASSERT_EQ(found.topics().size(), expected.topics().size());
  for (const Topic& topic : expected.topics()) {
    SCOPED_TRACE(topic.name);
    const Topic& other = found.topics()[found.topic_index(topic.name)];
    EXPECT_EQ(other.type, topic.type);
    EXPECT_EQ(other.encoding, topic.encoding);
    EXPECT_EQ(other.message_count, topic.message_count);
    EXPECT_EQ(other.first_time_ns, topic.first_time_ns);
    EXPECT_EQ(other.last_time_ns, topic.last_time_ns);
  }
}

using testing::expect_prefixes_of_read;

// ---------------------------------------------------------------------------------------
// One sqlite3 file.

TEST(Ros2Db3Test, TopicsTypesCountsAndTimesAreTheKittiOnes) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN(path, "write_db3.py", "", "kitti.db3");
  const auto frames = testing::kitti_frames(shared);
  ASSERT_EQ(frames.size(), kFrames);
  const auto recording = open_ros2_db3(path);
  EXPECT_EQ(recording->container(), "ROS 2 sqlite3 bag");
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
  const auto odometry = recording->messages(recording->topic_index("/odom"));
  ASSERT_EQ(odometry.size(), 2 * kFrames);
  for (std::size_t i = 0; i < odometry.size(); ++i) {
    EXPECT_EQ(odometry[i].index, i);
    EXPECT_EQ(odometry[i].log_time_ns, frames[i / 2].stamp_ns + (i % 2 == 1 ? kPoseOffsetNs : 0));
  }
}

TEST(Ros2Db3Test, CloudDataIsTheKittiBinBitForBitInEitherByteOrder) {
  LIDARPR_REQUIRE_SHARED(shared);
  LIDARPR_WRITTEN(little, "write_db3.py", "", "kitti.db3");
  LIDARPR_WRITTEN(big, "write_db3.py", "--endian big --limit 4", "big_endian.db3");
  const auto frames = testing::kitti_frames(shared);
  for (const auto& [path, count] : {std::pair{little, kFrames}, std::pair{big, std::size_t{4}}}) {
    SCOPED_TRACE(path.filename().string());
    const auto recording = open_ros2_db3(path);
    const auto messages = recording->messages(recording->topic_index("/points"));
    ASSERT_EQ(messages.size(), count);
    Bytes bytes;
    for (std::size_t i = 0; i < messages.size(); ++i) {
      EXPECT_EQ(messages[i].log_time_ns, frames[i].stamp_ns);
      recording->read(messages[i], bytes);
      EXPECT_EQ(bytes.at(1), path == big ? 0 : 1);  // the encapsulation: CDR_BE or CDR_LE
      const auto [offset, size] = point_cloud2_data(bytes, Encoding::kCdr);
      ASSERT_EQ(size, frames[i].records.size() * sizeof(float)) << "message " << i;
      ASSERT_LE(offset + size, bytes.size());
      EXPECT_EQ(std::memcmp(bytes.data() + offset, frames[i].records.data(), size), 0)
          << "message " << i << " (KITTI frame " << frames[i].frame_id << ")";
    }
  }
}

TEST(Ros2Db3Test, EachPoseKindHasItsTopicAndType) {
  struct Case {
    std::string poses;
    std::map<std::string, std::pair<std::string, std::uint64_t>> topics;  // type, count
  };
  const std::vector<Case> cases{
      {"odom", {{"/odom", {"nav_msgs/msg/Odometry", 4}}}},
      {"pose", {{"/pose", {"geometry_msgs/msg/PoseStamped", 4}}}},
      {"pose_cov", {{"/pose_cov", {"geometry_msgs/msg/PoseWithCovarianceStamped", 4}}}},
      {"tf",
       {{"/tf", {"tf2_msgs/msg/TFMessage", 4}}, {"/tf_static", {"tf2_msgs/msg/TFMessage", 1}}}},
      {"none", {}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.poses);
    LIDARPR_WRITTEN(path, "write_db3.py", "--limit 2 --poses " + c.poses, c.poses + ".db3");
    const auto recording = open_ros2_db3(path);
    ASSERT_EQ(recording->topics().size(), c.topics.size() + 1);
    for (const auto& [name, expected] : c.topics) {
      const Topic& topic = recording->topics()[recording->topic_index(name)];
      EXPECT_EQ(topic.type, expected.first);
      EXPECT_EQ(topic.message_count, expected.second);
    }
  }
}

TEST(Ros2Db3Test, TwoThreadsReadTheSameBytes) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 8", "threads.db3");
  const auto recording = open_ros2_db3(path);
  const Listing reference = listing(*recording);
  Listing first;
  Listing second;
  std::thread one([&] { first = listing(*recording); });
  std::thread other([&] { second = listing(*recording); });
  one.join();
  other.join();
  EXPECT_EQ(first.times, reference.times);
  EXPECT_TRUE(first.bytes == reference.bytes);
  EXPECT_EQ(second.times, reference.times);
  EXPECT_TRUE(second.bytes == reference.bytes);
}

TEST(Ros2Db3Test, APrefixIsTheStartOfTheMessage) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 8", "threads.db3");
  expect_prefixes_of_read([&] { return open_ros2_db3(path); });
}

TEST(Ros2Db3Test, APrefixIsTheStartOfTheMessageWhereIdsAreNotRowids) {
  // Two rebuilt copies of table messages: one WITHOUT ROWID (read_prefix falls back to
  // read()), one whose rows' rowids run the other way from their ids (read_prefix finds
  // each row's rowid); and a row whose data is NULL.
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 3", "rowids.db3");
  const testing::TempDir folder;
  const std::string columns =
      "(id INTEGER NOT NULL PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
      "data BLOB)";
  const std::vector<std::pair<std::string, std::string>> tables{
      {"without_rowid.db3", "CREATE TABLE m2" + columns + " WITHOUT ROWID"},
      {"other_rowids.db3",
       "CREATE TABLE m2(id INTEGER NOT NULL UNIQUE, topic_id INTEGER NOT NULL, "
       "timestamp INTEGER NOT NULL, data BLOB)"},
  };
  for (const auto& [name, create] : tables) {
    SCOPED_TRACE(name);
    const fs::path copy = folder / name;
    fs::copy_file(path, copy);
    run_sql(folder, copy,
            "db.execute('" + create +
                "')\n"
                "db.execute('INSERT INTO m2 SELECT id, topic_id, timestamp, data FROM messages "
                "ORDER BY id DESC')\n"
                "db.execute('DROP TABLE messages')\n"
                "db.execute('ALTER TABLE m2 RENAME TO messages')\n"
                "db.execute('UPDATE messages SET data = NULL WHERE id = (SELECT MAX(id) FROM "
                "messages)')");
    expect_prefixes_of_read([&] { return open_ros2_db3(copy); });
  }
}

// ---------------------------------------------------------------------------------------
// Bag folders.

TEST(Ros2FolderTest, ASplitFolderGivesTheSameMessagesAsOneFile) {
  LIDARPR_WRITTEN(file, "write_db3.py", "--limit 8 --poses tf", "whole.db3");
  LIDARPR_WRITTEN(folder, "write_db3.py", "--limit 8 --poses tf --folder", "split_bag");
  ASSERT_TRUE(fs::exists(folder / "split_bag_1.db3"));
  const auto whole = open_ros2_db3(file);
  const auto split = open_ros2_folder(folder);
  EXPECT_EQ(split->container(), "ROS 2 bag folder");
  expect_same_topics(*split, *whole);
  const Listing expected = listing(*whole);
  const Listing found = listing(*split);
  EXPECT_EQ(found.times, expected.times);
  EXPECT_TRUE(found.bytes == expected.bytes);
  expect_prefixes_of_read([&] { return open_ros2_folder(folder); });
  // The clouds come from both files (the second lists its topics in the other order).
  const auto clouds = split->messages(split->topic_index("/points"));
  ASSERT_EQ(clouds.size(), 8u);
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    EXPECT_EQ(clouds[i].index, i);
    EXPECT_EQ(clouds[i].file, i < 4 ? 0u : 1u);
  }
}

TEST(Ros2FolderTest, WithoutMetadataTheFilesAreReadInNameOrder) {
  LIDARPR_WRITTEN(folder, "write_db3.py", "--limit 8 --poses tf --folder", "split_bag");
  const testing::TempDir copy;
  for (const auto* name : {"split_bag_0.db3", "split_bag_1.db3"}) {
    fs::copy_file(folder / name, copy / name);
  }
  const auto with_metadata = open_ros2_folder(folder);
  const auto without = open_ros2_folder(copy.path());
  expect_same_topics(*without, *with_metadata);
  EXPECT_EQ(listing(*without).times, listing(*with_metadata).times);
}

TEST(Ros2FolderTest, McapStorageAndAFlowListInMetadata) {
  LIDARPR_WRITTEN(mcap, "write_mcap.py", "--limit 4 --poses tf", "for_folder.mcap");
  const testing::TempDir folder;
  fs::copy_file(mcap, folder / "part 0.mcap");
  folder.write("metadata.yaml",
               "rosbag2_bagfile_information:\n"
               "  version: 8\n"
               "  storage_identifier: mcap\n"
               "  duration:\n"
               "    nanoseconds: 1\n"
               "  relative_file_paths: ['part 0.mcap']\n"
               "  compression_format: \"\"\n"
               "  files:\n"
               "    - path: not_this.mcap\n");
  const auto direct = open_mcap(mcap);
  const auto in_folder = open_ros2_folder(folder.path());
  expect_same_topics(*in_folder, *direct);
  const Listing expected = listing(*direct);
  const Listing found = listing(*in_folder);
  EXPECT_EQ(found.times, expected.times);
  EXPECT_TRUE(found.bytes == expected.bytes);
  expect_prefixes_of_read([&] { return open_ros2_folder(folder.path()); });
}

TEST(Ros2FolderTest, TopicTypesThatDisagreeAreAnErrorNamingBothFiles) {
  LIDARPR_WRITTEN(folder, "write_db3.py", "--limit 4 --folder", "disagree_bag");
  const testing::TempDir copy;
  for (const auto* name : {"disagree_bag_0.db3", "disagree_bag_1.db3", "metadata.yaml"}) {
    fs::copy_file(folder / name, copy / name);
  }
  run_sql(copy, copy / "disagree_bag_1.db3",
          "db.execute(\"UPDATE topics SET type = 'sensor_msgs/msg/LaserScan' WHERE name = "
          "'/points'\")");
  EXPECT_THAT(testing::message_of([&] { open_ros2_folder(copy.path()); }),
              AllOf(HasSubstr("disagree_bag_0.db3"), HasSubstr("disagree_bag_1.db3"),
                    HasSubstr("LaserScan"), HasSubstr("'/points'")));
}

TEST(Ros2FolderTest, FoldersThatAreNoReadableBagAreRefused) {
  const testing::TempDir empty;
  EXPECT_THAT(testing::message_of([&] { open_ros2_folder(empty.path()); }),
              AllOf(HasSubstr(empty.path().string()), HasSubstr("none")));
  const testing::TempDir compressed;
  compressed.write("metadata.yaml",
                   "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n"
                   "  relative_file_paths:\n    - bag_0.db3.zstd\n"
                   "  compression_format: zstd\n  compression_mode: FILE\n");
  EXPECT_THAT(testing::message_of([&] { open_ros2_folder(compressed.path()); }),
              AllOf(HasSubstr(compressed.path().string()), HasSubstr("compressed")));
  const testing::TempDir missing;
  missing.write("metadata.yaml",
                "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n"
                "  relative_file_paths:\n  - gone_0.db3\n");
  EXPECT_THAT(testing::message_of([&] { open_ros2_folder(missing.path()); }),
              AllOf(HasSubstr(missing.path().string()), HasSubstr("gone_0.db3")));
  EXPECT_THAT(testing::message_of([&] { open_ros2_folder(missing / "metadata.yaml"); }),
              HasSubstr("not a folder"));
}

// ---------------------------------------------------------------------------------------
// Files that are no rosbag2 bag, or a damaged one: each a lidarpr::Error naming the file.

class Ros2Db3HostileTest : public ::testing::Test {
 protected:
  testing::TempDir folder_;
};

TEST_F(Ros2Db3HostileTest, AFileThatIsNoSqliteDatabaseIsRefused) {
  const fs::path text = folder_.write("notes.db3", "rosbag2_bagfile_information: {}\n");
  EXPECT_THAT(error_reading(open_ros2_db3, text),
              AllOf(HasSubstr(text.string()), HasSubstr("not an SQLite 3 database")));
  const fs::path empty = folder_.write("empty.db3", "");
  EXPECT_THAT(error_reading(open_ros2_db3, empty), HasSubstr(empty.string()));
  EXPECT_THAT(error_reading(open_ros2_db3, folder_ / "absent.db3"), HasSubstr("absent.db3"));
}

TEST_F(Ros2Db3HostileTest, ADatabaseWithoutTheTablesOrColumnsIsRefused) {
  LIDARPR_WRITTEN(probe, "write_db3.py", "--limit 1", "probe.db3");  // Python's sqlite3 runs
  const fs::path other = folder_ / "other.db3";
  run_sql(folder_, other, "db.execute('CREATE TABLE readings(id INTEGER PRIMARY KEY, v REAL)')");
  EXPECT_THAT(error_reading(open_ros2_db3, other),
              AllOf(HasSubstr(other.string()), HasSubstr("'topics'")));
  const fs::path old = folder_ / "old.db3";
  run_sql(folder_, old,
          "db.execute('CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT)')\n"
          "db.execute('CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, "
          "timestamp INTEGER, data BLOB)')");
  EXPECT_THAT(error_reading(open_ros2_db3, old),
              AllOf(HasSubstr(old.string()), HasSubstr("serialization_format")));
}

TEST_F(Ros2Db3HostileTest, ATruncatedDatabaseIsRefused) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 2", "truncate.db3");
  std::ifstream in(path, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  for (const std::size_t keep : {std::size_t{10}, std::size_t{100}, std::size_t{4096},
                                 bytes.size() / 2, bytes.size() - 4096}) {
    SCOPED_TRACE("keeping " + std::to_string(keep) + " bytes");
    const fs::path truncated = folder_.write("truncated.db3", bytes.substr(0, keep));
    EXPECT_THAT(error_reading(open_ros2_db3, truncated), HasSubstr(truncated.string()));
  }
}

TEST_F(Ros2Db3HostileTest, AMessageOfAnUnlistedTopicIsRefused) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 2", "unlisted.db3");
  const fs::path copy = folder_ / "unlisted.db3";
  fs::copy_file(path, copy);
  run_sql(folder_, copy, "db.execute('UPDATE messages SET topic_id = 99 WHERE id = 1')");
  EXPECT_THAT(error_reading(open_ros2_db3, copy),
              AllOf(HasSubstr(copy.string()), HasSubstr("topic id 99")));
}

TEST_F(Ros2Db3HostileTest, ARowThatVanishedIsAnErrorNamingTheMessage) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 2", "vanish.db3");
  const fs::path copy = folder_ / "vanish.db3";
  fs::copy_file(path, copy);
  const auto recording = open_ros2_db3(copy);
  const auto clouds = recording->messages(recording->topic_index("/points"));
  ASSERT_EQ(clouds.size(), 2u);
  run_sql(folder_, copy,
          "db.execute('DELETE FROM messages WHERE id = ?', (" + std::to_string(clouds[1].block) +
              ",))");
  Bytes bytes;
  EXPECT_THAT(testing::message_of([&] { recording->read(clouds[1], bytes); }),
              AllOf(HasSubstr(copy.string()), HasSubstr("'/points'"), HasSubstr("message 1"),
                    HasSubstr("vanished")));
  EXPECT_THAT(testing::message_of([&] { recording->read_prefix(clouds[1], 4096, bytes); }),
              AllOf(HasSubstr(copy.string()), HasSubstr("'/points'"), HasSubstr("message 1"),
                    HasSubstr("vanished")));
}

TEST_F(Ros2Db3HostileTest, ARowOfAnotherTopicIsAnErrorNamingTheMessage) {
  LIDARPR_WRITTEN(path, "write_db3.py", "--limit 2", "moved.db3");
  const fs::path copy = folder_ / "moved.db3";
  fs::copy_file(path, copy);
  const auto recording = open_ros2_db3(copy);
  const auto points = recording->topic_index("/points");
  const auto clouds = recording->messages(points);
  ASSERT_EQ(clouds.size(), 2u);
  run_sql(folder_, copy,
          "db.execute('UPDATE messages SET topic_id = (SELECT id FROM topics WHERE name = "
          "\\'/odom\\') WHERE id = ?', (" +
              std::to_string(clouds[0].block) + ",))");
  Bytes bytes;
  for (const bool prefix : {false, true}) {
    EXPECT_THAT(testing::message_of([&] {
                  if (prefix) {
                    recording->read_prefix(clouds[0], 4096, bytes);
                  } else {
                    recording->read(clouds[0], bytes);
                  }
                }),
                AllOf(HasSubstr(copy.string()), HasSubstr("'/points'"), HasSubstr("message 0"),
                      HasSubstr("of topic id")))
        << (prefix ? "read_prefix" : "read");
  }
}

}  // namespace
}  // namespace lidarpr::rosbag
