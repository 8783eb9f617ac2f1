#include "rosbag/ros2_db3.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lidarpr::rosbag {
namespace {

constexpr char kSqliteHeader[] = "SQLite format 3";  // 16 bytes with its NUL

/// A prepared statement, finalised on destruction.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql, const std::string& file) : db_(db), file_(file) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement_, nullptr) != SQLITE_OK) {
      fail("{}: ROS 2 sqlite3 bag: cannot run '{}': {}", file, sql, sqlite3_errmsg(db));
    }
  }
  ~Statement() { sqlite3_finalize(statement_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void bind(int index, std::int64_t value) {
    sqlite3_reset(statement_);
    if (sqlite3_bind_int64(statement_, index, value) != SQLITE_OK) {
      fail("{}: ROS 2 sqlite3 bag: cannot bind a query's parameter: {}", file_,
           sqlite3_errmsg(db_));
    }
  }

  /// Steps to the next row: false when there is none; throws for an error (a damaged file).
  bool next() {
    const int result = sqlite3_step(statement_);
    if (result == SQLITE_ROW) return true;
    if (result == SQLITE_DONE) return false;
    fail("{}: ROS 2 sqlite3 bag: reading '{}' failed: {}", file_, sqlite3_sql(statement_),
         sqlite3_errmsg(db_));
  }

  void reset() { sqlite3_reset(statement_); }

  std::int64_t integer(int column) const { return sqlite3_column_int64(statement_, column); }
  bool is_null(int column) const { return sqlite3_column_type(statement_, column) == SQLITE_NULL; }
  std::string text(int column) const {
    const auto* bytes = sqlite3_column_text(statement_, column);
    const int size = sqlite3_column_bytes(statement_, column);
    return bytes == nullptr
               ? std::string()
               : std::string(reinterpret_cast<const char*>(bytes), static_cast<std::size_t>(size));
  }
  /// The blob of `column` (valid until the next step or reset) and its size.
  std::pair<const std::uint8_t*, std::size_t> blob(int column) const {
    const void* bytes = sqlite3_column_blob(statement_, column);
    const int size = sqlite3_column_bytes(statement_, column);
    return {static_cast<const std::uint8_t*>(bytes), static_cast<std::size_t>(size)};
  }

 private:
  sqlite3* db_;
  const std::string& file_;
  sqlite3_stmt* statement_ = nullptr;
};

Encoding serialization_encoding(const std::string& format) {
  if (format == "cdr") return Encoding::kCdr;
  if (format == "ros1") return Encoding::kRos1;
  return Encoding::kOther;
}

class Db3Recording final : public Recording {
 public:
  explicit Db3Recording(const std::filesystem::path& path) : Recording(path), name_(path.string()) {
    check_header();
    if (sqlite3_open_v2(name_.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_FULLMUTEX,
                        nullptr) != SQLITE_OK) {
      const std::string reason = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      fail("{}: cannot open the ROS 2 sqlite3 bag: {}", name_, reason);
    }
    try {
      sqlite3_busy_timeout(db_, 2000);  // a recorder may hold a lock for a moment
      check_tables();
      read_topics();
      count_messages();
      read_row_ = std::make_unique<Statement>(
          db_, "SELECT topic_id, data FROM messages WHERE id = ?", name_);
      if (has_rowid()) {
        // typeof() reads a value's type from the row's header, not the blob itself.
        locate_row_ = std::make_unique<Statement>(
            db_, "SELECT topic_id, rowid, typeof(data) FROM messages WHERE id = ?", name_);
      }
      list_ = std::make_unique<Statement>(
          db_, "SELECT id, timestamp FROM messages WHERE topic_id = ? ORDER BY timestamp, id",
          name_);
    } catch (...) {
      read_row_.reset();
      locate_row_.reset();
      list_.reset();
      sqlite3_close(db_);
      throw;
    }
  }

  ~Db3Recording() override {
    read_row_.reset();
    locate_row_.reset();
    list_.reset();
    sqlite3_close(db_);
  }

  std::string_view container() const override { return "ROS 2 sqlite3 bag"; }

  std::vector<MessageRef> messages(std::uint32_t topic) const override {
    check_topic(topic);
    const std::lock_guard lock(mutex_);
    std::vector<MessageRef> list;
    list.reserve(static_cast<std::size_t>(topics_[topic].message_count));
    list_->bind(1, topic_ids_[topic]);
    while (list_->next()) {
      MessageRef message;
      message.topic = topic;
      message.index = list.size();
      message.block = static_cast<std::uint64_t>(list_->integer(0));
      message.log_time_ns = list_->integer(1);
      list.push_back(message);
    }
    list_->reset();
    return list;
  }

  void read(const MessageRef& message, std::vector<std::uint8_t>& out) const override {
    check_topic(message.topic);
    const std::lock_guard lock(mutex_);
    const auto row = static_cast<std::int64_t>(message.block);
    reading(message, *read_row_, [&] {
      read_row_->bind(1, row);
      if (!read_row_->next()) fail("{}: no message has row id {} (it vanished?)", name_, row);
      check_row_topic(row, read_row_->integer(0), message);
      const auto [data, size] = read_row_->blob(1);
      out.assign(data, data + size);
    });
  }

  /// Reads only the prefix, with SQLite's incremental blob I/O: a cloud's data spans
  /// overflow pages that a query of the column would all read.
  void read_prefix(const MessageRef& message, std::size_t max_bytes,
                   std::vector<std::uint8_t>& out) const override {
    if (!locate_row_) return Recording::read_prefix(message, max_bytes, out);
    check_topic(message.topic);
    std::unique_lock lock(mutex_);
    const auto row = static_cast<std::int64_t>(message.block);
    bool blob = false;
    reading(message, *locate_row_, [&] {
      locate_row_->bind(1, row);
      if (!locate_row_->next()) fail("{}: no message has row id {} (it vanished?)", name_, row);
      check_row_topic(row, locate_row_->integer(0), message);
      const std::string type = locate_row_->text(2);
      blob = type == "blob" || type == "text";
      const std::int64_t rowid = locate_row_->integer(1);
      locate_row_->reset();
      if (blob) read_blob_prefix(rowid, max_bytes, out);
    });
    if (!blob) {  // NULL or a number: as read() gives it
      lock.unlock();
      Recording::read_prefix(message, max_bytes, out);
    }
  }

 private:
  /// A clear message for a file that is not SQLite's, before sqlite3 says "file is not a
  /// database" at the first query.
  void check_header() const {
    const RegularFile file(path(), "ROS 2 bag file");
    char header[sizeof(kSqliteHeader)] = {};
    if (file.size() >= sizeof(header)) file.read_at(0, header, sizeof(header));
    if (file.size() < sizeof(header) || std::memcmp(header, kSqliteHeader, sizeof(header)) != 0) {
      fail(
          "{}: not an SQLite 3 database (it does not start with \"SQLite format 3\\0\"), which "
          "a ROS 2 bag's .db3 file is",
          name_);
    }
  }

  std::set<std::string> columns(const std::string& table) const {
    Statement info(db_, fmt::format("PRAGMA table_info({})", table), name_);
    std::set<std::string> names;
    while (info.next()) names.insert(info.text(1));
    return names;
  }

  void check_tables() const {
    const std::map<std::string, std::vector<std::string>> expected{
        {"topics", {"id", "name", "type", "serialization_format"}},
        {"messages", {"id", "topic_id", "timestamp", "data"}}};
    for (const auto& [table, wanted] : expected) {
      const auto found = columns(table);
      if (found.empty()) {
        fail(
            "{}: an SQLite database without a '{}' table, so not a ROS 2 bag (rosbag2 writes "
            "tables 'topics' and 'messages')",
            name_, table);
      }
      for (const auto& column : wanted) {
        if (found.count(column) == 0) {
          fail("{}: ROS 2 sqlite3 bag: table '{}' has no column '{}' (it has: {})", name_, table,
               column, fmt::join(found, ", "));
        }
      }
    }
  }

  void read_topics() {
    Statement statement(db_, "SELECT id, name, type, serialization_format FROM topics ORDER BY id",
                        name_);
    std::map<std::string, std::int64_t> by_name;
    while (statement.next()) {
      Topic topic;
      const std::int64_t id = statement.integer(0);
      topic.name = statement.text(1);
      topic.type = statement.text(2);
      topic.encoding_text = statement.text(3);
      topic.encoding = serialization_encoding(topic.encoding_text);
      if (const auto [found, added] = by_name.emplace(topic.name, id); !added) {
        fail("{}: ROS 2 sqlite3 bag: topic '{}' is listed twice (ids {} and {})", name_,
             printable_text(topic.name), found->second, id);
      }
      topics_.push_back(std::move(topic));
      topic_ids_.push_back(id);
    }
  }

  void count_messages() {
    std::map<std::int64_t, std::size_t> index_of;
    for (std::size_t i = 0; i < topic_ids_.size(); ++i) index_of[topic_ids_[i]] = i;
    Statement statement(db_,
                        "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages "
                        "GROUP BY topic_id",
                        name_);
    while (statement.next()) {
      const auto found = index_of.find(statement.integer(0));
      if (found == index_of.end()) {
        fail(
            "{}: ROS 2 sqlite3 bag: {} messages of topic id {}, which table 'topics' does not "
            "list",
            name_, statement.integer(1), statement.integer(0));
      }
      Topic& topic = topics_[found->second];
      topic.message_count = static_cast<std::uint64_t>(statement.integer(1));
      topic.first_time_ns = statement.integer(2);
      topic.last_time_ns = statement.integer(3);
    }
  }

  /// Whether table messages is a rowid table (not WITHOUT ROWID) with no column that hides
  /// the rowid's name: then `SELECT rowid` gives the key sqlite3_blob_open() takes. rosbag2's
  /// `id INTEGER PRIMARY KEY` is the rowid itself; asking each row for its rowid does not
  /// rely on that.
  bool has_rowid() const {
    const auto names = columns("messages");
    for (const char* alias : {"rowid", "_rowid_", "oid"}) {
      for (const auto& name : names) {
        if (sqlite3_stricmp(name.c_str(), alias) == 0) return false;
      }
    }
    sqlite3_stmt* probe = nullptr;
    const bool found =
        sqlite3_prepare_v2(db_, "SELECT rowid FROM messages", -1, &probe, nullptr) == SQLITE_OK;
    sqlite3_finalize(probe);
    return found;
  }

  /// Runs `read` with `statement`, reset after; errors carry the message's index, topic and
  /// file.
  template <typename Read>
  void reading(const MessageRef& message, Statement& statement, Read&& read) const {
    try {
      read();
      statement.reset();
    } catch (Error& error) {
      statement.reset();
      error.add_context(fmt::format("reading message {} of topic '{}' from {}", message.index,
                                    printable_text(topics_[message.topic].name), name_));
      throw;
    }
  }

  void check_row_topic(std::int64_t row, std::int64_t topic_id, const MessageRef& message) const {
    if (topic_id != topic_ids_[message.topic]) {
      fail("{}: the message of row id {} is of topic id {}, not of topic id {}", name_, row,
           topic_id, topic_ids_[message.topic]);
    }
  }

  /// The first `max_bytes` of column data of the row whose rowid is `rowid`.
  void read_blob_prefix(std::int64_t rowid, std::size_t max_bytes,
                        std::vector<std::uint8_t>& out) const {
    sqlite3_blob* raw = nullptr;
    if (sqlite3_blob_open(db_, "main", "messages", "data", rowid, 0, &raw) != SQLITE_OK) {
      const std::string reason = sqlite3_errmsg(db_);
      sqlite3_blob_close(raw);
      fail("{}: ROS 2 sqlite3 bag: cannot read the data of rowid {}: {}", name_, rowid, reason);
    }
    const std::unique_ptr<sqlite3_blob, int (*)(sqlite3_blob*)> blob(raw, sqlite3_blob_close);
    const int size = sqlite3_blob_bytes(blob.get());
    out.resize(std::min(max_bytes, static_cast<std::size_t>(size)));
    if (!out.empty() &&
        sqlite3_blob_read(blob.get(), out.data(), static_cast<int>(out.size()), 0) != SQLITE_OK) {
      fail("{}: ROS 2 sqlite3 bag: reading the data of rowid {} failed: {}", name_, rowid,
           sqlite3_errmsg(db_));
    }
  }

  void check_topic(std::uint32_t topic) const {
    if (topic >= topics_.size()) {
      fail("{}: topic index {} out of range: the bag has {} topics", name_, topic, topics_.size());
    }
  }

  std::string name_;  ///< the path, for errors
  sqlite3* db_ = nullptr;
  std::vector<std::int64_t> topic_ids_;  ///< topics.id of each of topics_
  mutable std::mutex mutex_;             ///< one query at a time on the connection
  std::unique_ptr<Statement> read_row_;
  std::unique_ptr<Statement> locate_row_;  ///< null: read_prefix() reads the whole row
  std::unique_ptr<Statement> list_;
};

}  // namespace

std::unique_ptr<Recording> open_ros2_db3(const std::filesystem::path& path) {
  return std::make_unique<Db3Recording>(path);
}

}  // namespace lidarpr::rosbag
