#include "rosbag/mcap_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "core/crc32.h"
#include "core/error.h"
#include "rosbag/mcap_records.h"

namespace lidarpr::rosbag {
namespace mcap {
namespace {

Encoding channel_encoding(const std::string& message_encoding) {
  if (message_encoding == "ros1") return Encoding::kRos1;
  if (message_encoding == "cdr") return Encoding::kCdr;
  return Encoding::kOther;
}

/// A schema as first defined, for its channels' topic type.
struct Schema {
  std::string name;
  std::uint64_t position = 0;  ///< of its first record, for errors
};

/// A channel as first defined, and the topic it became.
struct Channel {
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::uint64_t position = 0;  ///< of its first record, for errors
  std::uint32_t topic_index = 0;
};

/// A message as the indexes or the scan found it, before its topic is known.
struct Entry {
  std::uint16_t channel = 0;
  std::uint64_t log_time = 0;
  std::uint64_t block = 0;
  std::uint64_t offset = 0;
};

/// The chunk a thread decompressed whole last, for read(): consecutive messages of one chunk
/// decompress it once. read_prefix() reads from it when it holds the chunk, and never puts
/// a part of a chunk there.
struct ChunkCache {
  std::uint64_t recording = 0;           ///< McapRecording::instance_ (0: empty)
  std::uint64_t chunk = 0;               ///< the Chunk record's position
  std::vector<std::uint8_t> records;     ///< the chunk's, all decompressed, CRC checked
  std::vector<std::uint8_t> compressed;  ///< scratch: the chunk's records as stored
  std::vector<std::uint8_t> prefix;      ///< scratch: read_prefix()'s part of a chunk
};

ChunkCache& thread_chunk_cache() {
  thread_local ChunkCache cache;
  return cache;
}

/// The data bytes read_prefix() first reads of a chunked message (or the prefix, if
/// shorter): enough for a pose or an IMU message in one pass; more is read in a second
/// pass, of exactly what the record's length then gives.
constexpr std::uint64_t kFirstDataBytes = std::uint64_t{64} << 10;

// Identifies a recording in the thread-local caches: a new recording at the address of a
// destroyed one must not find the old one's chunk.
std::atomic<std::uint64_t> next_instance{1};

class McapRecording final : public Recording {
 public:
  explicit McapRecording(const std::filesystem::path& path) : Recording(path), file_(path) {
    open();
  }

  std::string_view container() const override { return "MCAP"; }

  std::vector<MessageRef> messages(std::uint32_t topic) const override {
    if (topic >= messages_.size()) {
      fail("{}: topic index {} out of range: the file has {} topics", file_.name(), topic,
           messages_.size());
    }
    return messages_[topic];
  }

  void read(const MessageRef& message, std::vector<std::uint8_t>& out) const override {
    read_message(message, std::numeric_limits<std::size_t>::max(), true, out);
  }

  /// Reads only what the prefix needs: from this thread's chunk cache when it holds the
  /// chunk; else the Message record's fields and the first `max_bytes` of its data, with
  /// pread (outside chunks, or in an uncompressed chunk), or decompressed from the chunk's
  /// start up to their end (in a second pass when more than kFirstDataBytes are wanted). The
  /// chunk's CRC is not checked then: it covers all the chunk's records, which a prefix does
  /// not read (read() checks it).
  void read_prefix(const MessageRef& message, std::size_t max_bytes,
                   std::vector<std::uint8_t>& out) const override {
    read_message(message, max_bytes, false, out);
  }

 private:
  // --- opening

  void open() {
    const std::uint64_t size = file_.size();
    constexpr std::uint64_t kSmallest = 2 * kMagicSize + kRecordPrefix + kFooterRecord;
    if (size < kSmallest) {
      fail(
          "{}: {} bytes, fewer than the {} of the smallest MCAP file (magic, Header, Footer, "
          "magic): truncated?",
          file_.name(), size, kSmallest);
    }
    file_.check_magic(0, "start");
    file_.check_magic(size - kMagicSize, "end");
    footer_position_ = size - kMagicSize - kFooterRecord;
    const Footer footer = file_.footer(footer_position_, size - kMagicSize);
    data_start_ = kMagicSize + file_.header_length(footer_position_);

    bool indexed = false;
    if (footer.summary_start != 0) {
      indexed = read_summary(footer);
    }
    if (!indexed) {
      entries_.clear();
      chunks_.clear();
      scan_data_section(footer.summary_start != 0 ? footer.summary_start : footer_position_);
    }
    build_topics();
  }

  /// Reads the summary; false when its indexes do not list every message (the caller then
  /// scans the data section).
  bool read_summary(const Footer& footer) {
    const std::string& name = file_.name();
    const std::uint64_t summary_start = footer.summary_start;
    const std::uint64_t summary_offset_start = footer.summary_offset_start;
    if (summary_start < data_start_ || summary_start > footer_position_) {
      fail("{}: the Footer's summary_start {} lies outside the file's records (bytes {} to {})",
           name, summary_start, data_start_, footer_position_);
    }
    if (summary_offset_start != 0 &&
        (summary_offset_start < summary_start || summary_offset_start > footer_position_)) {
      fail(
          "{}: the Footer's summary_offset_start {} lies outside bytes {} to {} (the summary "
          "to the Footer)",
          name, summary_offset_start, summary_start, footer_position_);
    }
    // The summary CRC covers the summary and summary offset sections and the Footer up to
    // its summary_crc field.
    const std::uint64_t crc_end = footer_position_ + kRecordPrefix + 16;
    if (crc_end - summary_start > kMaxRecordBytes) {
      fail("{}: the MCAP summary at byte {} is {} bytes, more than the {} this reader accepts",
           name, summary_start, crc_end - summary_start, kMaxRecordBytes);
    }
    std::vector<std::uint8_t> summary(static_cast<std::size_t>(crc_end - summary_start));
    file_.read_at(summary_start, summary.data(), summary.size());
    if (footer.summary_crc != 0) {
      const std::uint32_t crc = crc32(summary.data(), summary.size());
      if (crc != footer.summary_crc) {
        fail(
            "{}: the MCAP summary (bytes {} to {}) has CRC-32 {:08x}, the Footer says {:08x}: "
            "damaged",
            name, summary_start, crc_end, crc, footer.summary_crc);
      }
    }
    const std::uint64_t summary_end =
        summary_offset_start != 0 ? summary_offset_start : footer_position_;
    std::vector<RecordView> chunk_indexes;  // into `summary`
    std::optional<std::uint64_t> message_count;
    for_each_record(name, summary.data(), static_cast<std::size_t>(summary_end - summary_start),
                    summary_start, std::nullopt, [&](const RecordView& record) {
                      if (record.opcode == kChunkIndex) {
                        chunk_indexes.push_back(record);
                      } else if (record.opcode == kStatistics) {
                        Fields fields(name, record.opcode, record.at, record.content, record.size);
                        message_count = parse_statistics_message_count(fields);
                      } else {
                        definition(record);
                      }
                    });
    if (chunk_indexes.empty() && !message_count) return false;  // nothing says where messages are
    for (const auto& index : chunk_indexes) {
      if (!chunk_from_index(index, summary_start)) return false;
    }
    std::sort(chunks_.begin(), chunks_.end(),
              [](const Chunk& a, const Chunk& b) { return a.position < b.position; });
    return !message_count || *message_count == entries_.size();
  }

  /// A Schema or Channel record (others are skipped); one that redefines an id
  /// differently is refused.
  void definition(const RecordView& record) {
    Fields fields(file_.name(), record.opcode, record.at, record.content, record.size);
    if (record.opcode == kSchema) {
      const SchemaRecord schema = parse_schema(fields);
      const auto [found, added] =
          schemas_.try_emplace(schema.id, Schema{schema.name, record.at.position});
      if (!added && found->second.name != schema.name) {
        fields.refuse(fmt::format("schema {} is '{}' here but '{}' at byte {}", schema.id,
                                  shown(schema.name), shown(found->second.name),
                                  found->second.position));
      }
    } else if (record.opcode == kChannel) {
      const ChannelRecord parsed = parse_channel(fields);
      Channel channel;
      channel.schema_id = parsed.schema_id;
      channel.topic = parsed.topic;
      channel.message_encoding = parsed.message_encoding;
      channel.position = record.at.position;
      const auto [found, added] = channels_.try_emplace(parsed.id, channel);
      const Channel& known = found->second;
      if (!added && (known.topic != channel.topic || known.schema_id != channel.schema_id ||
                     known.message_encoding != channel.message_encoding)) {
        fields.refuse(fmt::format(
            "channel {} is topic '{}' (schema {}, {}) here but '{}' (schema {}, {}) at byte {}",
            parsed.id, shown(channel.topic), channel.schema_id, shown(channel.message_encoding),
            shown(known.topic), known.schema_id, shown(known.message_encoding), known.position));
      }
    }
  }

  /// A Chunk Index of the summary: the chunk's header and its Message Index records. False
  /// when it indexes a channel the summary does not define (a writer may leave channels
  /// out of the summary): then the data section, which must define it, is scanned instead.
  bool chunk_from_index(const RecordView& record, std::uint64_t summary_start) {
    Fields fields(file_.name(), kChunkIndex, record.at, record.content, record.size);
    const ChunkIndex index = parse_chunk_index(fields);
    const std::uint64_t chunk_start = index.chunk_start;
    if (chunk_start < data_start_ || chunk_start > summary_start ||
        index.chunk_length > summary_start - chunk_start) {
      fields.refuse(
          fmt::format("the chunk at byte {} of {} bytes lies outside the data section "
                      "(bytes {} to {})",
                      chunk_start, index.chunk_length, data_start_, summary_start));
    }
    const auto prefix = file_.prefix(chunk_start, chunk_start + index.chunk_length);
    if (prefix.opcode != kChunk) {
      fail(
          "{}: the Chunk Index points at byte {}, which holds an MCAP record of opcode 0x{:02X}, "
          "not a Chunk",
          file_.name(), chunk_start, prefix.opcode);
    }
    const Chunk& chunk = add_chunk(chunk_start, prefix.length);
    if (chunk.uncompressed_size != index.uncompressed_size) {
      fail("{}: the chunk at byte {} decompresses to {} bytes, its Chunk Index says {}",
           file_.name(), chunk_start, chunk.uncompressed_size, index.uncompressed_size);
    }
    if (index.message_indexes.empty()) {
      // A writer that wrote no Message Index records: the chunk's own records list them.
      scan_chunk(chunk);
      return true;
    }
    for (const auto& [channel, position] : index.message_indexes) {
      if (channels_.count(channel) == 0) return false;
      read_message_index(chunk, channel, position, summary_start);
    }
    return true;
  }

  void read_message_index(const Chunk& chunk, std::uint16_t channel, std::uint64_t position,
                          std::uint64_t summary_start) {
    if (position < data_start_ || position >= summary_start) {
      fail(
          "{}: the Chunk Index of the chunk at byte {} puts channel {}'s Message Index at byte "
          "{}, outside the data section (bytes {} to {})",
          file_.name(), chunk.position, channel, position, data_start_, summary_start);
    }
    const auto content = file_.whole(position, summary_start, kMessageIndex);
    const Location at{position, {}};
    Fields fields(file_.name(), kMessageIndex, at, content.data(), content.size());
    const MessageIndex index = parse_message_index(fields);
    if (index.channel_id != channel) {
      fields.refuse(fmt::format("it indexes channel {}, the Chunk Index says channel {}",
                                index.channel_id, channel));
    }
    require_channel(channel, kMessageIndex, at);
    for (const MessageIndex::Entry& entry : index.entries) {
      if (entry.offset >= chunk.uncompressed_size ||
          chunk.uncompressed_size - entry.offset < kRecordPrefix + kMessageFields) {
        fields.refuse(
            fmt::format("message {} of the index is at byte {} of the chunk at byte {}, "
                        "which decompresses to {} bytes",
                        entries_.size(), entry.offset, chunk.position, chunk.uncompressed_size));
      }
      add_entry(channel, entry.log_time, chunk.position, entry.offset, kMessageIndex, at);
    }
  }

  /// Reads the header of the Chunk record at `position` (content `length` bytes) into
  /// chunks_.
  const Chunk& add_chunk(std::uint64_t position, std::uint64_t length) {
    chunks_.push_back(file_.chunk(position, length));
    return chunks_.back();
  }

  /// Scans the data section (records from after the Header to `end`, or to Data End).
  void scan_data_section(std::uint64_t end) {
    std::uint64_t position = data_start_;
    while (position < end) {
      const auto [opcode, length] = file_.prefix(position, end);
      if (opcode == kDataEnd) break;
      if (opcode == kSchema || opcode == kChannel) {
        const auto content = file_.content(position, length, opcode);
        definition(RecordView{opcode, {position, {}}, content.data(), content.size()});
      } else if (opcode == kMessage) {
        add_message(file_.message_header(position, length), {position, {}}, position, 0);
      } else if (opcode == kChunk) {
        scan_chunk(add_chunk(position, length));
      }
      position += kRecordPrefix + length;
    }
  }

  /// Lists the messages (and definitions) of one chunk by decompressing it.
  void scan_chunk(const Chunk& chunk) {
    std::vector<std::uint8_t> records;
    std::vector<std::uint8_t> compressed;
    file_.load_chunk(chunk, compressed, records);
    for_each_record(file_.name(), records.data(), records.size(), 0, chunk.position,
                    [&](const RecordView& record) {
                      if (record.opcode == kMessage) {
                        Fields fields(file_.name(), kMessage, record.at, record.content,
                                      record.size);
                        add_message(parse_message_header(fields), record.at, chunk.position,
                                    record.at.position);
                      } else {
                        definition(record);
                      }
                    });
  }

  /// The Message record at `at`, whose bytes `block` and `offset` will locate.
  void add_message(const MessageHeader& header, const Location& at, std::uint64_t block,
                   std::uint64_t offset) {
    require_channel(header.channel_id, kMessage, at);
    add_entry(header.channel_id, header.log_time, block, offset, kMessage, at);
  }

  /// `opcode` and `at`: the record that lists the message, for errors.
  void add_entry(std::uint16_t channel, std::uint64_t log_time, std::uint64_t block,
                 std::uint64_t offset, std::uint8_t opcode, const Location& at) {
    if (log_time > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      refuse_record(file_.name(), opcode, at,
                    fmt::format("log time {} ns is past the year 2262", log_time));
    }
    entries_.push_back(Entry{channel, log_time, block, offset});
  }

  void require_channel(std::uint16_t channel, std::uint8_t opcode, const Location& at) const {
    if (channels_.count(channel) == 0) {
      refuse_record(file_.name(), opcode, at,
                    fmt::format("a message on channel {}, which no Channel record before it "
                                "defines",
                                channel));
    }
  }

  /// Topics from the channels (merged by name), and each topic's messages in order.
  void build_topics() {
    std::map<std::string, std::uint32_t> by_name;
    std::map<std::uint32_t, std::uint16_t> first_channel;  // topic -> a channel, for errors
    for (auto& [id, channel] : channels_) {
      std::string type;
      if (channel.schema_id != 0) {
        const auto schema = schemas_.find(channel.schema_id);
        if (schema == schemas_.end()) {
          fail(
              "{}: MCAP channel {} (topic '{}', byte {}) refers to schema {}, which the file "
              "does not define",
              file_.name(), id, shown(channel.topic), channel.position, channel.schema_id);
        }
        type = schema->second.name;
      }
      const auto [found, added] =
          by_name.try_emplace(channel.topic, static_cast<std::uint32_t>(topics_.size()));
      channel.topic_index = found->second;
      if (added) {
        Topic topic;
        topic.name = channel.topic;
        topic.type = type;
        topic.encoding = channel_encoding(channel.message_encoding);
        topic.encoding_text = channel.message_encoding;
        topics_.push_back(std::move(topic));
        first_channel[found->second] = id;
        continue;
      }
      const Topic& topic = topics_[found->second];
      if (topic.type != type || topic.encoding_text != channel.message_encoding) {
        fail("{}: MCAP channels {} and {} both carry topic '{}', as {} ({}) and as {} ({})",
             file_.name(), first_channel[found->second], id, shown(topic.name), shown(topic.type),
             shown(topic.encoding_text), shown(type), shown(channel.message_encoding));
      }
    }
    messages_.assign(topics_.size(), {});
    for (const Entry& entry : entries_) {
      MessageRef message;
      message.topic = channels_.at(entry.channel).topic_index;
      message.log_time_ns = static_cast<std::int64_t>(entry.log_time);
      message.block = entry.block;
      message.offset = entry.offset;
      messages_[message.topic].push_back(message);
    }
    entries_ = {};
    for (std::size_t t = 0; t < topics_.size(); ++t) {
      auto& list = messages_[t];
      // block and offset are file order: chunks and unchunked records by file position,
      // messages of one chunk by their offset in it.
      std::sort(list.begin(), list.end(), [](const MessageRef& a, const MessageRef& b) {
        return std::tie(a.log_time_ns, a.block, a.offset) <
               std::tie(b.log_time_ns, b.block, b.offset);
      });
      for (std::size_t i = 0; i < list.size(); ++i) list[i].index = i;
      topics_[t].message_count = list.size();
      if (!list.empty()) {
        topics_[t].first_time_ns = list.front().log_time_ns;
        topics_[t].last_time_ns = list.back().log_time_ns;
      }
    }
  }

  // --- reading

  /// The first `max_bytes` of `message`'s data (all of it when it is shorter), the chunk
  /// it lies in decompressed whole into this thread's cache first when `whole_chunk`;
  /// errors carry the message's index, topic and file.
  void read_message(const MessageRef& message, std::size_t max_bytes, bool whole_chunk,
                    std::vector<std::uint8_t>& out) const {
    if (message.topic >= topics_.size()) {
      fail("{}: topic index {} out of range: the file has {} topics", file_.name(), message.topic,
           topics_.size());
    }
    try {
      const auto chunk = std::lower_bound(
          chunks_.begin(), chunks_.end(), message.block,
          [](const Chunk& c, std::uint64_t position) { return c.position < position; });
      if (chunk != chunks_.end() && chunk->position == message.block) {
        read_chunked(*chunk, message, max_bytes, whole_chunk, out);
      } else {
        read_unchunked(message, max_bytes, out);
      }
    } catch (Error& error) {
      error.add_context(fmt::format("reading message {} of topic '{}' from {}", message.index,
                                    shown(topics_[message.topic].name), file_.name()));
      throw;
    }
  }

  void read_chunked(const Chunk& chunk, const MessageRef& message, std::size_t max_bytes,
                    bool whole_chunk, std::vector<std::uint8_t>& out) const {
    ChunkCache& cache = thread_chunk_cache();
    const bool cached = cache.recording == instance_ && cache.chunk == chunk.position;
    if (cached || whole_chunk) {
      if (!cached) {
        cache.recording = 0;  // stays empty if loading throws
        file_.load_chunk(chunk, cache.compressed, cache.records);
        cache.recording = instance_;
        cache.chunk = chunk.position;
      }
      copy_message(find_message(chunk, message, cache.records, 0), cache.records, 0, max_bytes,
                   out);
      return;
    }
    // Only the records up to the message's fields and the first max_bytes of its data: at
    // first up to kFirstDataBytes of it, then, when more is wanted, exactly what the record's
    // length gives.
    require_record_in_chunk(file_.name(), chunk.uncompressed_size, message.offset, chunk.position);
    const std::uint64_t fields_end = message.offset + kRecordPrefix + kMessageFields;
    const std::uint64_t first_data = std::min<std::uint64_t>(max_bytes, kFirstDataBytes);
    std::uint64_t first = file_.load_chunk_range(
        chunk, message.offset, std::min(chunk.uncompressed_size, fields_end + first_data),
        cache.compressed, cache.prefix);
    const ChunkMessage found = find_message(chunk, message, cache.prefix, first);
    const std::uint64_t end =
        found.data_offset + std::min<std::uint64_t>(max_bytes, found.data_size);
    if (first + cache.prefix.size() < end) {
      first = file_.load_chunk_range(chunk, message.offset, end, cache.compressed, cache.prefix);
    }
    copy_message(found, cache.prefix, first, max_bytes, out);
    if (first == 0 && cache.prefix.size() == chunk.uncompressed_size) {
      // The range was the whole chunk, loaded as load_chunk() loads it: it serves the next read.
      cache.records.swap(cache.prefix);
      cache.recording = instance_;
      cache.chunk = chunk.position;
    }
  }

  /// `message`'s record in `chunk`, checked to be its, from `records`: the chunk's
  /// decompressed records from byte `first` on.
  ChunkMessage find_message(const Chunk& chunk, const MessageRef& message,
                            const std::vector<std::uint8_t>& records, std::uint64_t first) const {
    const ChunkMessage found =
        message_in_chunk(file_.name(), records.data(), first, records.size(),
                         chunk.uncompressed_size, message.offset, chunk.position);
    check_message_header(found.header, found.at, message);
    return found;
  }

  /// The first `max_bytes` of `found`'s data, from `records` as find_message() takes them.
  void copy_message(const ChunkMessage& found, const std::vector<std::uint8_t>& records,
                    std::uint64_t first, std::size_t max_bytes,
                    std::vector<std::uint8_t>& out) const {
    const auto bytes =
        static_cast<std::size_t>(std::min<std::uint64_t>(max_bytes, found.data_size));
    const std::uint64_t start = found.data_offset - first;
    LIDARPR_CHECK(first <= found.data_offset && start + bytes <= records.size(),
                  "{}: {} bytes of the records from byte {}, {} needed", file_.name(),
                  records.size(), first, found.data_offset + bytes);
    out.assign(records.data() + start, records.data() + start + bytes);
  }

  void read_unchunked(const MessageRef& message, std::size_t max_bytes,
                      std::vector<std::uint8_t>& out) const {
    if (message.block < data_start_ || message.block >= footer_position_) {
      fail("{}: no MCAP record at byte {} (the records are bytes {} to {})", file_.name(),
           message.block, data_start_, footer_position_);
    }
    const auto [opcode, length] = file_.prefix(message.block, footer_position_);
    if (opcode != kMessage) {
      fail("{}: the MCAP record at byte {} is opcode 0x{:02X}, not a Message", file_.name(),
           message.block, opcode);
    }
    if (length < kMessageFields || length > kMaxRecordBytes) {
      fail("{}: MCAP Message record at byte {} of {} bytes: not between {} and {}", file_.name(),
           message.block, length, kMessageFields, kMaxRecordBytes);
    }
    check_message_header(file_.message_header(message.block, length), {message.block, {}}, message);
    out.resize(
        static_cast<std::size_t>(std::min<std::uint64_t>(max_bytes, length - kMessageFields)));
    file_.read_at(message.block + kRecordPrefix + kMessageFields, out.data(), out.size());
  }

  /// The Message record at `at` is the one `message` refers to: of its topic, at its time.
  void check_message_header(const MessageHeader& header, const Location& at,
                            const MessageRef& message) const {
    const auto found = channels_.find(header.channel_id);
    if (found == channels_.end() || found->second.topic_index != message.topic) {
      refuse_record(file_.name(), kMessage, at,
                    fmt::format("it is a message of channel {}, not of topic '{}'",
                                header.channel_id, shown(topics_[message.topic].name)));
    }
    if (header.log_time != static_cast<std::uint64_t>(message.log_time_ns)) {
      refuse_record(file_.name(), kMessage, at,
                    fmt::format("its log time is {} ns, the index said {} ns", header.log_time,
                                message.log_time_ns));
    }
  }

  RecordFile file_;
  std::uint64_t instance_ = next_instance.fetch_add(1);
  std::uint64_t footer_position_ = 0;
  std::uint64_t data_start_ = 0;  ///< the first record after the Header
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Chunk> chunks_;                      ///< by position, after opening
  std::vector<Entry> entries_;                     ///< while opening
  std::vector<std::vector<MessageRef>> messages_;  ///< per topic, in order
};

}  // namespace
}  // namespace mcap

std::unique_ptr<Recording> open_mcap(const std::filesystem::path& path) {
  return std::make_unique<mcap::McapRecording>(path);
}

}  // namespace lidarpr::rosbag
