#include "rosbag/mcap_records.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "core/crc32.h"

namespace lidarpr::rosbag::mcap {
namespace {

Compression chunk_compression(const std::string& name, const Fields& fields) {
  if (name.empty()) return Compression::kNone;
  if (name == "lz4") return Compression::kLz4;
  if (name == "zstd") return Compression::kZstd;
  fields.refuse(
      fmt::format("compression '{}' is none MCAP defines (\"\", \"lz4\", \"zstd\")", shown(name)));
}

}  // namespace

const char* record_name(std::uint8_t opcode) {
  switch (opcode) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kStatistics:
      return "Statistics";
    case kDataEnd:
      return "Data End";
    default:
      return "unknown";
  }
}

std::string Location::text() const {
  if (!chunk) return fmt::format("byte {}", position);
  return fmt::format("byte {} of the records of the chunk at byte {}", position, *chunk);
}

void refuse_record(const std::string& file, std::uint8_t opcode, const Location& at,
                   const std::string& what) {
  fail("{}: MCAP {} record at {}: {}", file, record_name(opcode), at.text(), what);
}

std::string shown(std::string_view text) {
  constexpr std::size_t kShownBytes = 64;
  if (text.size() <= kShownBytes) return printable_text(text);
  return printable_text(text.substr(0, kShownBytes)) + "...";
}

std::uint64_t load_u64(const std::uint8_t* bytes) {
  std::uint64_t value = 0;
  for (int i = 7; i >= 0; --i) value = (value << 8) | bytes[i];
  return value;
}

// --- Fields

std::string Fields::string(const char* field) {
  const std::uint32_t length = u32(field);
  require(length, field, "a string");
  std::string text(reinterpret_cast<const char*>(data_ + position_), length);
  position_ += length;
  return text;
}

Fields Fields::nested(const char* field) {
  const std::uint32_t length = u32(field);
  require(length, field, "a map or array");
  Fields inner(file_, opcode_, at_, data_ + position_, length);
  position_ += length;
  return inner;
}

void Fields::require(std::uint64_t count, const char* field, const char* what) const {
  if (count > remaining()) {
    refuse(fmt::format("field '{}' is {} of {} bytes, but only {} bytes of the record are left",
                       field, what, count, remaining()));
  }
}

std::uint64_t Fields::integer(std::size_t bytes, const char* field) {
  if (bytes > remaining()) {
    refuse(fmt::format("field '{}' needs {} bytes, but only {} bytes of the record are left", field,
                       bytes, remaining()));
  }
  std::uint64_t value = 0;
  for (std::size_t i = bytes; i-- > 0;) value = (value << 8) | data_[position_ + i];
  position_ += bytes;
  return value;
}

// --- records in a buffer

RecordView record_in_buffer(const std::string& file, const std::uint8_t* data, std::size_t left,
                            const Location& at) {
  if (left < kRecordPrefix) {
    fail("{}: MCAP record at {}: {} bytes left, fewer than a record's opcode and length", file,
         at.text(), left);
  }
  const std::uint8_t opcode = data[0];
  const std::uint64_t length = load_u64(data + 1);
  if (length > left - kRecordPrefix) {
    fail("{}: MCAP {} record at {}: its length {} runs past the {} bytes that remain{}", file,
         record_name(opcode), at.text(), length, left - kRecordPrefix,
         at.chunk ? " in its chunk" : "");
  }
  return RecordView{opcode, at, data + kRecordPrefix, static_cast<std::size_t>(length)};
}

void require_record_in_chunk(const std::string& file, std::uint64_t records_size,
                             std::uint64_t offset, std::uint64_t chunk) {
  if (offset > records_size || records_size - offset < kRecordPrefix) {
    fail("{}: no MCAP record at {}: the chunk decompresses to {} bytes", file,
         Location{offset, chunk}.text(), records_size);
  }
}

ChunkMessage message_in_chunk(const std::string& file, const std::uint8_t* records,
                              std::uint64_t first, std::size_t available,
                              std::uint64_t records_size, std::uint64_t offset,
                              std::uint64_t chunk) {
  require_record_in_chunk(file, records_size, offset, chunk);
  const Location at{offset, chunk};
  const std::uint64_t needed = std::min(records_size, offset + kRecordPrefix + kMessageFields);
  LIDARPR_CHECK(first <= offset && first + available >= needed,
                "{}: {} bytes of the records from byte {} hold no record's fields at {}", file,
                available, first, at.text());
  const std::uint8_t* record = records + (offset - first);
  const std::size_t here = available - static_cast<std::size_t>(offset - first);
  const std::uint64_t length = load_u64(record + 1);
  if (record[0] != kMessage) {
    fail("{}: the MCAP record at {} is opcode 0x{:02X}, not a Message", file, at.text(), record[0]);
  }
  if (length > records_size - offset - kRecordPrefix) {
    fail("{}: MCAP Message record at {}: its length {} runs past the chunk's {} bytes", file,
         at.text(), length, records_size);
  }
  // Only the fixed fields are read: a record shorter than them is refused there.
  Fields fields(file, kMessage, at, record + kRecordPrefix,
                static_cast<std::size_t>(std::min<std::uint64_t>(length, here - kRecordPrefix)));
  ChunkMessage message;
  message.at = at;
  message.header = parse_message_header(fields);
  message.data_offset = offset + kRecordPrefix + kMessageFields;
  message.data_size = length - kMessageFields;
  return message;
}

// --- the records' fields

SchemaRecord parse_schema(Fields& fields) {
  SchemaRecord schema;
  schema.id = fields.u16("id");
  schema.name = fields.string("name");
  if (schema.id == 0) fields.refuse("schema id 0 is reserved for channels without a schema");
  return schema;
}

ChannelRecord parse_channel(Fields& fields) {
  ChannelRecord channel;
  channel.id = fields.u16("id");
  channel.schema_id = fields.u16("schema_id");
  channel.topic = fields.string("topic");
  channel.message_encoding = fields.string("message_encoding");
  return channel;
}

MessageHeader parse_message_header(Fields& fields) {
  MessageHeader header;
  header.channel_id = fields.u16("channel_id");
  header.sequence = fields.u32("sequence");
  header.log_time = fields.u64("log_time");
  header.publish_time = fields.u64("publish_time");
  return header;
}

ChunkIndex parse_chunk_index(Fields& fields) {
  ChunkIndex index;
  fields.u64("message_start_time");
  fields.u64("message_end_time");
  index.chunk_start = fields.u64("chunk_start_offset");
  index.chunk_length = fields.u64("chunk_length");
  Fields offsets = fields.nested("message_index_offsets");
  while (offsets.remaining() > 0) {
    const std::uint16_t channel = offsets.u16("message_index_offsets channel");
    index.message_indexes.emplace_back(channel, offsets.u64("message_index_offsets offset"));
  }
  fields.u64("message_index_length");
  fields.string("compression");
  fields.u64("compressed_size");
  index.uncompressed_size = fields.u64("uncompressed_size");
  if (index.uncompressed_size > kMaxChunkBytes) {
    fields.refuse(
        fmt::format("the chunk at byte {} decompresses to {} bytes, more than the {} "
                    "this reader accepts",
                    index.chunk_start, index.uncompressed_size, kMaxChunkBytes));
  }
  return index;
}

MessageIndex parse_message_index(Fields& fields) {
  MessageIndex index;
  index.channel_id = fields.u16("channel_id");
  Fields records = fields.nested("records");
  while (records.remaining() > 0) {
    MessageIndex::Entry entry;
    entry.log_time = records.u64("records log_time");
    entry.offset = records.u64("records offset");
    index.entries.push_back(entry);
  }
  return index;
}

std::uint64_t parse_statistics_message_count(Fields& fields) {
  return fields.u64("message_count");
}

// --- RecordFile

RecordFile::RecordFile(const std::filesystem::path& path)
    : file_(path, "MCAP file"), name_(path.string()) {}

void RecordFile::check_magic(std::uint64_t position, const char* which) const {
  std::uint8_t bytes[kMagicSize];
  file_.read_at(position, bytes, kMagicSize);
  if (std::memcmp(bytes, kMagic, kMagicSize) == 0) return;
  if (std::memcmp(bytes, kMagic, 5) == 0) {
    fail("{}: the MCAP magic at byte {} has major version '{}'; this reader reads version '0'",
         name_, position, shown(std::string_view(reinterpret_cast<const char*>(bytes + 5), 1)));
  }
  fail("{}: does not {} with MCAP's magic (89 4D 43 41 50 30 0D 0A) but with {:02X}{}", name_,
       which, fmt::join(bytes, bytes + kMagicSize, " "),
       std::string_view(which) == "end"
           ? ": truncated, or written by a recorder that did not close it"
           : "");
}

std::uint64_t RecordFile::header_length(std::uint64_t footer_position) const {
  std::uint8_t prefix[kRecordPrefix];
  file_.read_at(kMagicSize, prefix, kRecordPrefix);
  if (prefix[0] != kHeader) {
    fail("{}: the record after the magic is opcode 0x{:02X}, not the Header (0x01)", name_,
         prefix[0]);
  }
  const std::uint64_t length = load_u64(prefix + 1);
  if (length > footer_position - kMagicSize - kRecordPrefix) {
    fail("{}: the MCAP Header at byte {} is {} bytes long, past the Footer at byte {}", name_,
         kMagicSize, length, footer_position);
  }
  return kRecordPrefix + length;
}

Footer RecordFile::footer(std::uint64_t position, std::uint64_t end) const {
  const auto content = whole(position, end, kFooter);
  if (content.size() != kFooterContent) {
    fail("{}: the MCAP Footer at byte {} holds {} bytes, not {}", name_, position, content.size(),
         kFooterContent);
  }
  Fields fields(name_, kFooter, {position, {}}, content.data(), content.size());
  Footer footer;
  footer.summary_start = fields.u64("summary_start");
  footer.summary_offset_start = fields.u64("summary_offset_start");
  footer.summary_crc = fields.u32("summary_crc");
  return footer;
}

RecordFile::Prefix RecordFile::prefix(std::uint64_t position, std::uint64_t end) const {
  if (position > end || end - position < kRecordPrefix) {
    fail("{}: MCAP record at byte {}: it would run past byte {} (the end of its section)", name_,
         position, end);
  }
  std::uint8_t prefix[kRecordPrefix];
  file_.read_at(position, prefix, kRecordPrefix);
  const std::uint64_t length = load_u64(prefix + 1);
  if (length > end - position - kRecordPrefix) {
    fail(
        "{}: MCAP {} record at byte {}: its length {} runs past byte {} (the end of its "
        "section)",
        name_, record_name(prefix[0]), position, length, end);
  }
  return {prefix[0], length};
}

std::vector<std::uint8_t> RecordFile::content(std::uint64_t position, std::uint64_t length,
                                              std::uint8_t opcode) const {
  if (length > kMaxRecordBytes) {
    fail("{}: MCAP {} record at byte {} is {} bytes, more than the {} this reader accepts", name_,
         record_name(opcode), position, length, kMaxRecordBytes);
  }
  std::vector<std::uint8_t> content(static_cast<std::size_t>(length));
  file_.read_at(position + kRecordPrefix, content.data(), content.size());
  return content;
}

std::vector<std::uint8_t> RecordFile::whole(std::uint64_t position, std::uint64_t end,
                                            std::uint8_t opcode) const {
  const Prefix found = prefix(position, end);
  if (found.opcode != opcode) {
    fail("{}: byte {} holds an MCAP record of opcode 0x{:02X}, not the {} record expected", name_,
         position, found.opcode, record_name(opcode));
  }
  return content(position, found.length, opcode);
}

MessageHeader RecordFile::message_header(std::uint64_t position, std::uint64_t length) const {
  if (length < kMessageFields) {
    fail("{}: MCAP Message record at byte {}: {} bytes, fewer than a message's fields", name_,
         position, length);
  }
  std::uint8_t bytes[kMessageFields];
  file_.read_at(position + kRecordPrefix, bytes, kMessageFields);
  Fields fields(name_, kMessage, {position, {}}, bytes, kMessageFields);
  return parse_message_header(fields);
}

Chunk RecordFile::chunk(std::uint64_t position, std::uint64_t length) const {
  // records_length u64, after the compression name
  constexpr std::uint64_t kRecordsLength = 8;
  if (length < kChunkFixedFields + kRecordsLength) {
    fail("{}: MCAP Chunk record at byte {}: {} bytes, fewer than a chunk's fields", name_, position,
         length);
  }
  std::uint8_t fixed[kChunkFixedFields];
  file_.read_at(position + kRecordPrefix, fixed, kChunkFixedFields);
  const Location at{position, {}};
  Fields head(name_, kChunk, at, fixed, kChunkFixedFields);
  Chunk chunk;
  chunk.position = position;
  head.u64("message_start_time");
  head.u64("message_end_time");
  chunk.uncompressed_size = head.u64("uncompressed_size");
  chunk.uncompressed_crc = head.u32("uncompressed_crc");
  // The name is read from the file apart from the fixed fields: its length is only known now.
  const std::uint32_t name_length = head.u32("compression");
  if (name_length > length - kChunkFixedFields - kRecordsLength) {
    head.refuse(
        fmt::format("field 'compression' is a string of {} bytes, but only {} bytes of "
                    "the record are left",
                    name_length, length - kChunkFixedFields - kRecordsLength));
  }
  std::vector<std::uint8_t> rest(name_length + std::size_t{kRecordsLength});
  file_.read_at(position + kRecordPrefix + kChunkFixedFields, rest.data(), rest.size());
  const std::string compression(reinterpret_cast<const char*>(rest.data()), name_length);
  Fields tail(name_, kChunk, at, rest.data() + name_length, kRecordsLength);
  chunk.records_size = tail.u64("records");
  chunk.compression = chunk_compression(compression, tail);
  const std::uint64_t header = kChunkFixedFields + name_length + kRecordsLength;
  if (chunk.records_size > length - header) {
    tail.refuse(fmt::format("its records of {} bytes run past the record's {} bytes",
                            chunk.records_size, length));
  }
  if (chunk.uncompressed_size > kMaxChunkBytes || chunk.records_size > kMaxChunkBytes) {
    tail.refuse(
        fmt::format("a chunk of {} bytes ({} compressed), more than the {} this reader "
                    "accepts",
                    chunk.uncompressed_size, chunk.records_size, kMaxChunkBytes));
  }
  if (chunk.compression == Compression::kNone && chunk.records_size != chunk.uncompressed_size) {
    tail.refuse(
        fmt::format("an uncompressed chunk whose records are {} bytes but whose "
                    "uncompressed_size is {}",
                    chunk.records_size, chunk.uncompressed_size));
  }
  chunk.records_position = position + kRecordPrefix + header;
  return chunk;
}

void RecordFile::load_chunk(const Chunk& chunk, std::vector<std::uint8_t>& compressed,
                            std::vector<std::uint8_t>& records) const {
  const std::size_t stored = static_cast<std::size_t>(chunk.records_size);
  if (chunk.compression == Compression::kNone) {
    records.resize(stored);
    file_.read_at(chunk.records_position, records.data(), stored);
  } else {
    compressed.resize(stored);
    file_.read_at(chunk.records_position, compressed.data(), stored);
    decompress(chunk.compression, compressed.data(), stored, chunk.uncompressed_size, records,
               fmt::format("{}: MCAP chunk at byte {}", name_, chunk.position));
  }
  if (chunk.uncompressed_crc != 0) {
    const std::uint32_t crc = crc32(records.data(), records.size());
    if (crc != chunk.uncompressed_crc) {
      fail(
          "{}: MCAP chunk at byte {}: its records have CRC-32 {:08x}, the chunk says {:08x}: "
          "damaged",
          name_, chunk.position, crc, chunk.uncompressed_crc);
    }
  }
}

std::uint64_t RecordFile::load_chunk_range(const Chunk& chunk, std::uint64_t from, std::uint64_t to,
                                           std::vector<std::uint8_t>& compressed,
                                           std::vector<std::uint8_t>& records) const {
  LIDARPR_CHECK(from <= to && to <= chunk.uncompressed_size,
                "{}: bytes {} to {} of the chunk at byte {}, which decompresses to {}", name_, from,
                to, chunk.position, chunk.uncompressed_size);
  // To the chunk's end from its start, or from anywhere in a compressed chunk (which is
  // decompressed from its start): the whole chunk, CRC checked.
  if (to == chunk.uncompressed_size && (from == 0 || chunk.compression != Compression::kNone)) {
    load_chunk(chunk, compressed, records);
    return 0;
  }
  if (chunk.compression == Compression::kNone) {
    // chunk() checked an uncompressed chunk's records_size is its uncompressed_size.
    records.resize(static_cast<std::size_t>(to - from));
    file_.read_at(chunk.records_position + from, records.data(), records.size());
    return from;
  }
  compressed.resize(static_cast<std::size_t>(chunk.records_size));
  file_.read_at(chunk.records_position, compressed.data(), compressed.size());
  decompress_prefix(chunk.compression, compressed.data(), compressed.size(),
                    chunk.uncompressed_size, to, records,
                    fmt::format("{}: MCAP chunk at byte {}", name_, chunk.position));
  return 0;
}

}  // namespace lidarpr::rosbag::mcap
