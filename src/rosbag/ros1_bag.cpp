#include "rosbag/ros1_bag.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/atomic_file.h"
#include "core/checked_size.h"
#include "core/error.h"
#include "rosbag/decompress.h"

namespace lidarpr::rosbag {
namespace {

// http://wiki.ros.org/Bags/Format/2.0: the version line, then records.
constexpr std::string_view kMagic = "#ROSBAG V2.0\n";

enum Op : std::uint8_t {
  kMessageData = 0x02,
  kBagHeader = 0x03,
  kIndexData = 0x04,
  kChunk = 0x05,
  kChunkInfo = 0x06,
  kConnection = 0x07,
};

constexpr std::uint32_t kIndexDataVersion = 1;
constexpr std::uint32_t kChunkInfoVersion = 1;
/// Index data entry: time (sec u32, nsec u32), offset u32.
constexpr std::uint64_t kIndexEntryBytes = 12;
/// Chunk info entry: conn u32, count u32.
constexpr std::uint64_t kChunkInfoEntryBytes = 8;
/// The smallest record: header_len, one field "op=X" with its length, data_len.
constexpr std::uint64_t kMinRecordBytes = 4 + 4 + 4 + 4;
/// Record headers hold a handful of short fields; more is a corrupt length, refused before
/// it is allocated even in a bag of many gigabytes.
constexpr std::uint32_t kMaxRecordHeaderBytes = std::uint32_t{1} << 20;
/// A connection header carries the full message definition text (a few KiB, a hundred for
/// the largest message types).
constexpr std::uint32_t kMaxConnectionHeaderBytes = std::uint32_t{16} << 20;

std::uint32_t le32(const void* bytes) {
  unsigned char b[4];
  std::memcpy(b, bytes, 4);
  return std::uint32_t{b[0]} | std::uint32_t{b[1]} << 8 | std::uint32_t{b[2]} << 16 |
         std::uint32_t{b[3]} << 24;
}

std::uint64_t le64(const void* bytes) {
  const auto* b = static_cast<const unsigned char*>(bytes);
  return std::uint64_t{le32(b)} | std::uint64_t{le32(b + 4)} << 32;
}

/// A ROS time (sec u32, nsec u32) as ns since the epoch; fits in int64 for every u32 sec.
std::int64_t time_ns(const void* bytes) {
  const auto* b = static_cast<const unsigned char*>(bytes);
  return std::int64_t{le32(b)} * 1'000'000'000 + std::int64_t{le32(b + 4)};
}

std::string op_name(std::uint8_t op) {
  switch (op) {
    case kMessageData:
      return "message data (op 0x02)";
    case kBagHeader:
      return "bag header (op 0x03)";
    case kIndexData:
      return "index data (op 0x04)";
    case kChunk:
      return "chunk (op 0x05)";
    case kChunkInfo:
      return "chunk info (op 0x06)";
    case kConnection:
      return "connection (op 0x07)";
    default:
      return fmt::format("op 0x{:02x}", op);
  }
}

/// The "name=value" fields of a record header (or of a connection header, which has the
/// same layout), as views into bytes the caller keeps alive. `where` ("bag.bag: record at
/// byte 4096") begins every error.
class Fields {
 public:
  Fields(std::string_view bytes, std::string where) : where_(std::move(where)) {
    std::size_t pos = 0;
    while (pos < bytes.size()) {
      if (bytes.size() - pos < 4) {
        fail("{}: header ends inside a field length ({} bytes left, 4 expected)", where_,
             bytes.size() - pos);
      }
      const std::uint32_t length = le32(bytes.data() + pos);
      pos += 4;
      if (length > bytes.size() - pos) {
        fail("{}: header field of {} bytes runs past the header's end ({} bytes left)", where_,
             length, bytes.size() - pos);
      }
      const std::string_view field = bytes.substr(pos, length);
      pos += length;
      const std::size_t equals = field.find('=');
      if (equals == std::string_view::npos) {
        fail("{}: header field '{}' has no '=' (expected name=value)", where_,
             printable_text(field.substr(0, 40)));
      }
      fields_.emplace_back(field.substr(0, equals), field.substr(equals + 1));
    }
  }

  const std::string& where() const { return where_; }

  std::optional<std::string_view> find(std::string_view name) const {
    for (const auto& [key, value] : fields_) {
      if (key == name) return value;
    }
    return std::nullopt;
  }

  std::string_view text(std::string_view name) const {
    if (const auto value = find(name)) return *value;
    fail("{}: header has no '{}' field", where_, name);
  }
  std::uint8_t op() const { return static_cast<std::uint8_t>(sized(kOp, 1, "u8")[0]); }
  std::uint32_t u32(std::string_view name) const { return le32(sized(name, 4, "u32").data()); }
  std::uint64_t u64(std::string_view name) const { return le64(sized(name, 8, "u64").data()); }
  std::int64_t time(std::string_view name) const {
    return time_ns(sized(name, 8, "time: sec u32, nsec u32").data());
  }

  /// Throws unless the record is `expected`.
  void require_op(std::uint8_t expected) const {
    if (const std::uint8_t found = op(); found != expected) {
      fail("{}: expected a {} record, found a {} record", where_, op_name(expected),
           op_name(found));
    }
  }

 private:
  static constexpr std::string_view kOp = "op";

  std::string_view sized(std::string_view name, std::size_t size, std::string_view kind) const {
    const auto value = find(name);
    if (!value)
      fail("{}: header has no '{}' field (expected {} bytes, {})", where_, name, size, kind);
    if (value->size() != size) {
      fail("{}: header field '{}' has {} bytes, expected {} ({})", where_, name, value->size(),
           size, kind);
    }
    return *value;
  }

  std::vector<std::pair<std::string_view, std::string_view>> fields_;
  std::string where_;
};

/// A record read from the file: its header (fields parsed) and where its data lies, unread.
struct FileRecord {
  std::uint64_t position = 0;
  std::vector<char> header;  // a vector: the fields' views stay valid when it moves
  Fields fields{{}, {}};
  std::uint64_t data_position = 0;
  std::uint32_t data_length = 0;

  std::uint64_t end() const { return data_position + data_length; }
};

/// The record at `position`, its header read and its data's extent checked against the
/// file's size; errors begin "<path_text>: <kind> record at byte <position>", then
/// `source` (who points to it) when given.
FileRecord read_record(const RegularFile& file, std::uint64_t position,
                       const std::string& path_text, std::string_view kind,
                       std::string_view source = {}) {
  const std::uint64_t size = file.size();
  const std::string where =
      source.empty()
          ? fmt::format("{}: {} record at byte {}", path_text, kind, position)
          : fmt::format("{}: {} record at byte {} ({})", path_text, kind, position, source);
  if (position > size || size - position < 8) {
    fail("{}: the file ends at byte {}, before the record's lengths (8 bytes; truncated?)", where,
         size);
  }
  unsigned char length_bytes[4];
  file.read_at(position, length_bytes, 4);
  const std::uint32_t header_length = le32(length_bytes);
  if (header_length > kMaxRecordHeaderBytes) {
    fail("{}: header_len {} is more than a record header may have ({}; corrupt?)", where,
         header_length, kMaxRecordHeaderBytes);
  }
  if (header_length > size - position - 8) {
    fail(
        "{}: header of {} bytes and data_len run past the end of the file ({} bytes; "
        "truncated?)",
        where, header_length, size);
  }
  FileRecord record;
  record.position = position;
  record.header.resize(header_length);
  file.read_at(position + 4, record.header.data(), header_length);
  file.read_at(position + 4 + header_length, length_bytes, 4);
  record.data_length = le32(length_bytes);
  record.data_position = position + 8 + header_length;
  if (record.data_length > size - record.data_position) {
    fail(
        "{}: data of {} bytes runs past the end of the file at byte {} ({} bytes; "
        "truncated?)",
        where, record.data_length, record.data_position, size);
  }
  record.fields = Fields({record.header.data(), record.header.size()}, where);
  return record;
}

/// `count` entries of `entry_bytes` must be exactly the record's data.
void check_entry_count(const FileRecord& record, std::uint64_t count, std::uint64_t entry_bytes,
                       std::string_view entry) {
  const auto needed = checked_multiply(count, entry_bytes);
  if (!needed || *needed != record.data_length) {
    fail("{}: count {} needs {} bytes of data ({} bytes per {}), the record has {}",
         record.fields.where(), count, needed ? fmt::format("{}", *needed) : "too many",
         entry_bytes, entry, record.data_length);
  }
}

std::vector<unsigned char> read_data(const RegularFile& file, const FileRecord& record) {
  std::vector<unsigned char> data(record.data_length);
  file.read_at(record.data_position, data.data(), data.size());
  return data;
}

struct BagHeader {
  std::uint64_t index_position = 0;
  std::uint32_t connection_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t first_record = 0;  ///< where the records after the bag header begin
};

BagHeader read_bag_header(const RegularFile& file, const std::string& path_text) {
  char magic[kMagic.size()] = {};
  const std::size_t have =
      static_cast<std::size_t>(std::min<std::uint64_t>(file.size(), kMagic.size()));
  file.read_at(0, magic, have);
  const std::string_view start(magic, have);
  if (start != kMagic) {
    if (start.substr(0, 9) == "#ROSBAG V" || start.substr(0, 10) == "#ROSRECORD") {
      fail(
          "{}: a ROS bag of another format version ('{}'): only format 2.0 is read (ROS 1's "
          "`rosbag filter in.bag out.bag True` rewrites it as 2.0)",
          path_text, printable_text(start.substr(0, start.find('\n'))));
    }
    fail("{}: not a ROS 1 bag: it starts with '{}', expected '#ROSBAG V2.0\\n'", path_text,
         printable_text(start));
  }
  const FileRecord record = read_record(file, kMagic.size(), path_text, "bag header");
  record.fields.require_op(kBagHeader);
  if (const auto encryptor = record.fields.find("encryptor"); encryptor && !encryptor->empty()) {
    fail(
        "{}: the bag is encrypted ({}); lidarpr reads plain bags only: `rosbag decrypt` writes "
        "one",
        path_text, printable_text(*encryptor));
  }
  BagHeader header;
  header.index_position = record.fields.u64("index_pos");
  header.connection_count = record.fields.u32("conn_count");
  header.chunk_count = record.fields.u32("chunk_count");
  header.first_record = record.end();
  if (header.index_position == 0) {
    fail(
        "{}: the bag is not indexed (index_pos 0: its recording was interrupted before the "
        "index was written); `rosbag reindex {}` writes the index",
        path_text, path_text);
  }
  if (header.index_position < header.first_record || header.index_position > file.size()) {
    fail(
        "{}: index_pos {} lies outside the records (bytes {} to {}); truncated or corrupt? "
        "`rosbag reindex` rewrites the index",
        path_text, header.index_position, header.first_record, file.size());
  }
  const std::uint64_t records = std::uint64_t{header.connection_count} + header.chunk_count;
  if (records * kMinRecordBytes > file.size() - header.index_position) {
    fail(
        "{}: the bag header lists {} connections and {} chunks, more index records than the "
        "{} bytes from index_pos {} to the end can hold (at least {} bytes each; truncated or "
        "corrupt?)",
        path_text, header.connection_count, header.chunk_count, file.size() - header.index_position,
        header.index_position, kMinRecordBytes);
  }
  return header;
}

struct Connection {
  std::string topic;
  std::string type;
};

struct ChunkInfo {
  std::uint64_t record_position = 0;  ///< of the chunk info record, for errors
  std::uint64_t chunk_position = 0;
  std::map<std::uint32_t, std::uint32_t> counts;  ///< connection -> messages in the chunk
};

struct Index {
  std::map<std::uint32_t, Connection> connections;
  std::vector<ChunkInfo> chunks;
};

Connection read_connection(const RegularFile& file, const FileRecord& record) {
  if (record.data_length > kMaxConnectionHeaderBytes) {
    fail("{}: connection header of {} bytes, more than the {} one may have (corrupt?)",
         record.fields.where(), record.data_length, kMaxConnectionHeaderBytes);
  }
  const std::vector<unsigned char> data = read_data(file, record);
  const Fields header({reinterpret_cast<const char*>(data.data()), data.size()},
                      fmt::format("{} (the connection header at byte {})", record.fields.where(),
                                  record.data_position));
  return {std::string(record.fields.text("topic")), std::string(header.text("type"))};
}

ChunkInfo read_chunk_info(const RegularFile& file, const FileRecord& record, const BagHeader& bag) {
  const Fields& fields = record.fields;
  if (const std::uint32_t version = fields.u32("ver"); version != kChunkInfoVersion) {
    fail("{}: chunk info version {}, expected {}", fields.where(), version, kChunkInfoVersion);
  }
  ChunkInfo info;
  info.record_position = record.position;
  info.chunk_position = fields.u64("chunk_pos");
  if (info.chunk_position < bag.first_record || info.chunk_position >= bag.index_position) {
    fail("{}: chunk_pos {} lies outside the chunks, which fill bytes {} to {} (index_pos)",
         fields.where(), info.chunk_position, bag.first_record, bag.index_position);
  }
  const std::uint32_t count = fields.u32("count");
  check_entry_count(record, count, kChunkInfoEntryBytes, "connection");
  const std::vector<unsigned char> data = read_data(file, record);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t connection = le32(&data[i * kChunkInfoEntryBytes]);
    const std::uint32_t messages = le32(&data[i * kChunkInfoEntryBytes + 4]);
    if (!info.counts.emplace(connection, messages).second) {
      fail("{}: connection {} is listed twice", fields.where(), connection);
    }
  }
  return info;
}

/// The index section at index_pos: the connection and chunk info records the bag header
/// counts (in any order).
Index read_index(const RegularFile& file, const BagHeader& bag, const std::string& path_text) {
  Index index;
  std::uint64_t position = bag.index_position;
  const std::uint64_t records = std::uint64_t{bag.connection_count} + bag.chunk_count;
  for (std::uint64_t i = 0; i < records; ++i) {
    const FileRecord record = read_record(file, position, path_text, "index section");
    const std::uint8_t op = record.fields.op();
    if (op == kConnection) {
      const std::uint32_t id = record.fields.u32("conn");
      if (!index.connections.emplace(id, read_connection(file, record)).second) {
        fail("{}: connection {} is defined twice in the index", record.fields.where(), id);
      }
    } else if (op == kChunkInfo) {
      index.chunks.push_back(read_chunk_info(file, record, bag));
    } else {
      fail(
          "{}: expected a connection (op 0x07) or chunk info (op 0x06) record in the index "
          "section, found a {} record",
          record.fields.where(), op_name(op));
    }
    position = record.end();
  }
  if (index.connections.size() != bag.connection_count || index.chunks.size() != bag.chunk_count) {
    fail(
        "{}: the index section holds {} connection and {} chunk info records, the bag header "
        "says {} and {}",
        path_text, index.connections.size(), index.chunks.size(), bag.connection_count,
        bag.chunk_count);
  }
  for (const ChunkInfo& chunk : index.chunks) {
    for (const auto& [connection, count] : chunk.counts) {
      if (index.connections.count(connection) == 0) {
        fail(
            "{}: chunk info record at byte {} lists connection {}, which the index does not "
            "define",
            path_text, chunk.record_position, connection);
      }
    }
  }
  return index;
}

/// Where a chunk's data lies and how to decompress it.
struct Chunk {
  std::uint64_t position = 0;  ///< of the chunk record: MessageRef::block
  std::uint64_t data_position = 0;
  std::uint32_t data_length = 0;
  Compression compression = Compression::kNone;
  std::uint32_t size = 0;  ///< decompressed [bytes]
};

/// One message as an index data record gives it.
struct IndexEntry {
  std::uint32_t connection = 0;
  std::int64_t time_ns = 0;
  std::uint32_t offset = 0;
};

Chunk read_chunk_header(const RegularFile& file, const ChunkInfo& info,
                        const std::string& path_text) {
  const FileRecord record =
      read_record(file, info.chunk_position, path_text, "chunk",
                  fmt::format("listed by the chunk info record at byte {}", info.record_position));
  record.fields.require_op(kChunk);
  Chunk chunk;
  chunk.position = record.position;
  chunk.data_position = record.data_position;
  chunk.data_length = record.data_length;
  chunk.size = record.fields.u32("size");
  const std::string_view name = record.fields.text("compression");
  const std::optional<Compression> compression = compression_names().find(name);
  if (!compression || *compression == Compression::kZstd) {
    fail("{}: unknown chunk compression '{}' (expected none, bz2 or lz4)", record.fields.where(),
         printable_text(name));
  }
  chunk.compression = *compression;
  if (chunk.size > kMaxChunkBytes) {
    fail("{}: chunk declares {} bytes decompressed, more than the {} a chunk may hold (corrupt?)",
         record.fields.where(), chunk.size, kMaxChunkBytes);
  }
  if (chunk.compression == Compression::kNone && chunk.size != chunk.data_length) {
    fail("{}: uncompressed chunk declares {} bytes but holds {}", record.fields.where(), chunk.size,
         chunk.data_length);
  }
  return chunk;
}

/// The index data records after `chunk`'s data, one per connection the chunk info lists:
/// every message of the chunk, checked against the chunk info's counts and the chunk's size.
std::vector<IndexEntry> read_chunk_index(const RegularFile& file, const Chunk& chunk,
                                         const ChunkInfo& info, const Index& index,
                                         const std::string& path_text) {
  std::vector<IndexEntry> entries;
  std::map<std::uint32_t, std::uint32_t> unseen = info.counts;
  std::uint64_t position = chunk.data_position + chunk.data_length;
  for (std::size_t i = 0; i < info.counts.size(); ++i) {
    const FileRecord record = read_record(file, position, path_text, "index data");
    const Fields& fields = record.fields;
    fields.require_op(kIndexData);
    if (const std::uint32_t version = fields.u32("ver"); version != kIndexDataVersion) {
      fail("{}: index data version {}, expected {}", fields.where(), version, kIndexDataVersion);
    }
    const std::uint32_t connection = fields.u32("conn");
    const std::uint32_t count = fields.u32("count");
    const auto listed = unseen.find(connection);
    if (listed == unseen.end()) {
      fail(
          "{}: index data for connection {}, which the chunk info record at byte {} does not "
          "list for the chunk at byte {} (or lists once)",
          fields.where(), connection, info.record_position, chunk.position);
    }
    // read_index checked that the index defines every connection a chunk info lists.
    const std::string& topic = index.connections.at(connection).topic;
    check_entry_count(record, count, kIndexEntryBytes, "message");
    if (listed->second != count) {
      fail(
          "{}: index data lists {} messages of connection {} (topic '{}'), the chunk info "
          "record at byte {} says {}",
          fields.where(), count, connection, topic, info.record_position, listed->second);
    }
    unseen.erase(listed);
    const std::vector<unsigned char> data = read_data(file, record);
    for (std::uint32_t m = 0; m < count; ++m) {
      const unsigned char* entry = &data[m * kIndexEntryBytes];
      const std::uint32_t offset = le32(entry + 8);
      if (offset > chunk.size || chunk.size - offset < 8) {
        fail(
            "{}: message {} of connection {} (topic '{}') at offset {}, beyond the {} bytes of "
            "the chunk at byte {}",
            fields.where(), m, connection, topic, offset, chunk.size, chunk.position);
      }
      entries.push_back({connection, time_ns(entry), offset});
    }
    position = record.end();
  }
  return entries;
}

std::atomic<std::uint64_t> next_instance{1};

/// The last chunk a thread decompressed whole, for any bag: reading a chunk's messages in
/// turn decompresses it once. read_prefix() reads from it when it holds the chunk, and
/// never puts a partly decompressed chunk there.
struct ChunkCache {
  std::uint64_t instance = 0;  ///< 0: empty
  std::uint64_t position = 0;
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint8_t> compressed;  ///< scratch: the chunk's data as stored
  std::vector<std::uint8_t> prefix;      ///< scratch: read_prefix()'s part of a chunk
};

ChunkCache& thread_chunk_cache() {
  thread_local ChunkCache cache;
  return cache;
}

/// What read_prefix() first reads of a record: its header as assumed (op, conn and time
/// fields are 38 bytes as rosbag writes them) and this much of its data (or the prefix, if
/// shorter), enough for a pose or an IMU message in one pass; a longer header or more data
/// is read in a further pass, of exactly the bytes the header then gives.
constexpr std::uint64_t kAssumedMessageHeaderBytes = 256;
constexpr std::uint64_t kFirstDataBytes = std::uint64_t{64} << 10;

/// A view of the bytes of a chunk from one record onwards: `size` of them at `data`.
struct RecordBytes {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

/// A fetch for Ros1Bag::read_record() from a whole decompressed chunk: all of it from
/// `offset`.
auto whole_chunk_from(const std::vector<std::uint8_t>& chunk, std::uint64_t offset) {
  return [&chunk, offset](std::uint64_t) {
    return RecordBytes{chunk.data() + offset, static_cast<std::size_t>(chunk.size() - offset)};
  };
}

class Ros1Bag final : public Recording {
 public:
  explicit Ros1Bag(const std::filesystem::path& path)
      : Recording(path), file_(path, "ROS 1 bag"), path_text_(path.string()) {
    const BagHeader bag = read_bag_header(file_, path_text_);
    const Index index = read_index(file_, bag, path_text_);
    assign_topics(index);
    std::vector<ChunkInfo> infos = index.chunks;
    std::sort(infos.begin(), infos.end(), [](const ChunkInfo& a, const ChunkInfo& b) {
      return a.chunk_position < b.chunk_position;
    });
    for (const ChunkInfo& info : infos) {
      if (!chunks_.empty() && chunks_.back().position == info.chunk_position) {
        fail("{}: two chunk info records point to the chunk at byte {}", path_text_,
             info.chunk_position);
      }
      chunks_.push_back(read_chunk_header(file_, info, path_text_));
      for (const IndexEntry& entry :
           read_chunk_index(file_, chunks_.back(), info, index, path_text_)) {
        const std::uint32_t topic = topic_of_connection_.at(entry.connection);
        messages_[topic].push_back(
            {{topic, 0, entry.time_ns, chunks_.back().position, entry.offset, 0},
             entry.connection});
      }
    }
    order_messages();
  }

  std::string_view container() const override { return "ROS 1 bag"; }

  std::vector<MessageRef> messages(std::uint32_t topic) const override {
    check_topic(topic);
    std::vector<MessageRef> refs;
    refs.reserve(messages_[topic].size());
    for (const Entry& entry : messages_[topic]) refs.push_back(entry.ref);
    return refs;
  }

  void read(const MessageRef& message, std::vector<std::uint8_t>& out) const override {
    const std::string where = message_where(message);
    const Entry& entry = entry_of(message, where);
    const std::vector<std::uint8_t>& chunk = chunk_bytes(message.block, where);
    read_record(chunk.size(), message.offset, entry, where, std::numeric_limits<std::size_t>::max(),
                whole_chunk_from(chunk, message.offset), out);
  }

  /// Reads only what the prefix needs: from this thread's chunk cache when it holds the
  /// chunk; else the message data record's header and the first `max_bytes` of its data,
  /// with pread from an uncompressed chunk, or decompressed from the chunk's start up to
  /// their end (in a second pass when the header is longer than assumed, or more than
  /// kFirstDataBytes of data are wanted).
  void read_prefix(const MessageRef& message, std::size_t max_bytes,
                   std::vector<std::uint8_t>& out) const override {
    const std::string where = message_where(message);
    const Entry& entry = entry_of(message, where);
    ChunkCache& cache = thread_chunk_cache();
    if (cache.instance == instance_ && cache.position == message.block) {
      read_record(cache.bytes.size(), message.offset, entry, where, max_bytes,
                  whole_chunk_from(cache.bytes, message.offset), out);
      return;
    }
    const Chunk& chunk = find_chunk(message.block, where);
    const std::uint64_t offset = message.offset;
    if (chunk.compression == Compression::kNone) {
      // The chunk's data is the decompressed chunk (chunk.size == data_length at opening).
      const auto fetch = [&](std::uint64_t bytes) {
        cache.prefix.resize(static_cast<std::size_t>(bytes));
        file_.read_at(chunk.data_position + offset, cache.prefix.data(), cache.prefix.size());
        return RecordBytes{cache.prefix.data(), cache.prefix.size()};
      };
      read_record(chunk.size, offset, entry, where, max_bytes, fetch, out);
      return;
    }
    bool read_compressed = false;
    const auto fetch = [&](std::uint64_t bytes) {
      if (!read_compressed) {
        cache.compressed.resize(chunk.data_length);
        file_.read_at(chunk.data_position, cache.compressed.data(), cache.compressed.size());
        read_compressed = true;
      }
      decompress_prefix(chunk.compression, cache.compressed.data(), cache.compressed.size(),
                        chunk.size, offset + bytes, cache.prefix, where);
      return RecordBytes{cache.prefix.data() + offset, cache.prefix.size() - offset};
    };
    read_record(chunk.size, offset, entry, where, max_bytes, fetch, out);
    if (cache.prefix.size() == chunk.size) {
      // The prefix reached the chunk's end: decompress() gave it, with every check, so it is
      // the whole chunk and can serve the next read.
      cache.bytes.swap(cache.prefix);
      cache.instance = instance_;
      cache.position = chunk.position;
    }
  }

 private:
  struct Entry {
    MessageRef ref;
    std::uint32_t connection = 0;  ///< the one its message data record must name
  };

  void check_topic(std::uint32_t topic) const {
    if (topic >= topics_.size()) {
      fail("{}: no topic {}: the bag has {} topics", path_text_, topic, topics_.size());
    }
  }

  /// One Topic per topic name, in the order of the connections' ids; connections that
  /// share a name are merged (a recorder restarted, two publishers).
  void assign_topics(const Index& index) {
    std::map<std::string, std::uint32_t> by_name;
    for (const auto& [id, connection] : index.connections) {
      auto [found, added] =
          by_name.emplace(connection.topic, static_cast<std::uint32_t>(topics_.size()));
      if (added) {
        Topic topic;
        topic.name = connection.topic;
        topic.type = connection.type;
        topic.encoding = Encoding::kRos1;
        topic.encoding_text = "ros1";
        topics_.push_back(std::move(topic));
      } else if (topics_[found->second].type != connection.type) {
        fail(
            "{}: topic '{}' carries two message types, {} and {} (connection {}): one type per "
            "topic is read",
            path_text_, connection.topic, topics_[found->second].type, connection.type, id);
      }
      topic_of_connection_.emplace(id, found->second);
    }
    messages_.resize(topics_.size());
  }

  /// Log-time order, equal times in file order; then each message's index and the topics'
  /// counts and time ranges.
  void order_messages() {
    for (std::size_t t = 0; t < messages_.size(); ++t) {
      std::vector<Entry>& entries = messages_[t];
      std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
        return std::tie(a.ref.log_time_ns, a.ref.block, a.ref.offset) <
               std::tie(b.ref.log_time_ns, b.ref.block, b.ref.offset);
      });
      for (std::size_t i = 0; i < entries.size(); ++i) entries[i].ref.index = i;
      Topic& topic = topics_[t];
      topic.message_count = entries.size();
      if (!entries.empty()) {
        topic.first_time_ns = entries.front().ref.log_time_ns;
        topic.last_time_ns = entries.back().ref.log_time_ns;
      }
    }
  }

  /// "<file>: topic '<name>' message <index> (chunk at byte <block>, offset <offset>)": what
  /// errors about reading `message` begin with; throws for a topic out of range.
  std::string message_where(const MessageRef& message) const {
    check_topic(message.topic);
    return fmt::format("{}: topic '{}' message {} (chunk at byte {}, offset {})", path_text_,
                       topics_[message.topic].name, message.index, message.block, message.offset);
  }

  const Entry& entry_of(const MessageRef& message, const std::string& where) const {
    const std::vector<Entry>& entries = messages_[message.topic];
    if (message.index >= entries.size()) {
      fail("{}: the topic has {} messages", where, entries.size());
    }
    return entries[message.index];
  }

  const Chunk& find_chunk(std::uint64_t position, const std::string& where) const {
    const auto found = std::lower_bound(
        chunks_.begin(), chunks_.end(), position,
        [](const Chunk& chunk, std::uint64_t value) { return chunk.position < value; });
    if (found == chunks_.end() || found->position != position) {
      fail("{}: no chunk record starts at byte {}", where, position);
    }
    return *found;
  }

  /// The decompressed chunk whose record is at `position`, from this thread's cache when it
  /// was the last one this thread read.
  const std::vector<std::uint8_t>& chunk_bytes(std::uint64_t position,
                                               const std::string& where) const {
    ChunkCache& cache = thread_chunk_cache();
    if (cache.instance == instance_ && cache.position == position) return cache.bytes;
    const Chunk& chunk = find_chunk(position, where);
    cache.instance = 0;  // empty until the chunk is decompressed whole
    if (chunk.compression == Compression::kNone) {
      cache.bytes.resize(chunk.data_length);
      file_.read_at(chunk.data_position, cache.bytes.data(), cache.bytes.size());
    } else {
      cache.compressed.resize(chunk.data_length);
      file_.read_at(chunk.data_position, cache.compressed.data(), cache.compressed.size());
      decompress(chunk.compression, cache.compressed.data(), cache.compressed.size(), chunk.size,
                 cache.bytes, where);
    }
    cache.instance = instance_;
    cache.position = position;
    return cache.bytes;
  }

  /// The first `max_bytes` (or fewer) of the data of the message data record at `offset` in
  /// a chunk of `chunk_size` bytes, which must be `entry`'s connection and time.
  /// `fetch(n)` gives at least the first n bytes of the chunk from the record on
  /// (n <= chunk_size - offset): every length is checked against the chunk's size before it
  /// is fetched.
  template <typename Fetch>
  void read_record(std::uint64_t chunk_size, std::uint64_t offset, const Entry& entry,
                   const std::string& where, std::size_t max_bytes, Fetch&& fetch,
                   std::vector<std::uint8_t>& out) const {
    if (offset > chunk_size || chunk_size - offset < 8) {
      fail("{}: the offset lies beyond the decompressed chunk's {} bytes", where, chunk_size);
    }
    const std::uint64_t left = chunk_size - offset;
    const std::uint64_t first_data = std::min<std::uint64_t>(max_bytes, kFirstDataBytes);
    RecordBytes record = fetch(std::min(left, 8 + kAssumedMessageHeaderBytes + first_data));
    const std::uint32_t header_length = le32(record.data);
    if (header_length > left - 8) {
      fail("{}: header of {} bytes runs past the chunk's end ({} bytes)", where, header_length,
           chunk_size);
    }
    const std::uint64_t header_end = 8 + std::uint64_t{header_length};  // and data_len
    if (record.size < header_end) record = fetch(std::min(left, header_end + first_data));
    const Fields fields({reinterpret_cast<const char*>(record.data + 4), header_length}, where);
    fields.require_op(kMessageData);
    if (const std::uint32_t connection = fields.u32("conn"); connection != entry.connection) {
      fail("{}: the message data record there is of connection {}, the index says {}", where,
           connection, entry.connection);
    }
    if (const std::int64_t time = fields.time("time"); time != entry.ref.log_time_ns) {
      fail("{}: the message data record there is stamped {} ns, the index says {} ns", where, time,
           entry.ref.log_time_ns);
    }
    const std::uint32_t data_length = le32(record.data + 4 + header_length);
    if (data_length > left - header_end) {
      fail("{}: message of {} bytes runs past the chunk's end ({} bytes)", where, data_length,
           chunk_size);
    }
    const std::size_t bytes = std::min<std::size_t>(max_bytes, data_length);
    if (record.size < header_end + bytes) record = fetch(header_end + bytes);
    out.assign(record.data + header_end, record.data + header_end + bytes);
  }

  RegularFile file_;
  std::string path_text_;
  std::uint64_t instance_ = next_instance.fetch_add(1);  ///< the chunk cache's key
  std::vector<Chunk> chunks_;                            ///< by position
  std::map<std::uint32_t, std::uint32_t> topic_of_connection_;
  std::vector<std::vector<Entry>> messages_;  ///< per topic, in log-time order
};

}  // namespace

std::unique_ptr<Recording> open_ros1_bag(const std::filesystem::path& path) {
  return std::make_unique<Ros1Bag>(path);
}

}  // namespace lidarpr::rosbag
