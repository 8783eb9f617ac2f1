#pragma once
/// \file
/// The record layer of MCAP files (https://mcap.dev/spec, major version 0), internal to
/// rosbag's MCAP reader (mcap_file.cpp builds the Recording on it): the opcodes, a record's
/// framing (opcode u8, content length u64, content) and the fields of the records the
/// reader uses. Integers are little-endian; strings, maps and arrays u32-length-prefixed.
///
/// Every length read from the file is checked against what remains of its record or
/// section before anything is allocated: a hostile or damaged file is a lidarpr::Error
/// naming the file, the record, its byte position and the field.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "rosbag/decompress.h"

namespace lidarpr::rosbag::mcap {

inline constexpr std::uint8_t kMagic[] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::uint64_t kMagicSize = sizeof(kMagic);
inline constexpr std::uint64_t kRecordPrefix = 9;  // opcode u8 + content length u64
// summary_start, summary_offset_start, summary_crc
inline constexpr std::uint64_t kFooterContent = 20;
inline constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;
// channel_id u16, sequence u32, log_time u64, publish_time u64: what precedes a message's data
inline constexpr std::uint64_t kMessageFields = 22;
// message_start_time, message_end_time, uncompressed_size u64, uncompressed_crc u32, and the
// compression string's length u32: what precedes the compression name in a Chunk record
inline constexpr std::uint64_t kChunkFixedFields = 32;
// A record this reader reads whole (a Schema, a summary section, a Message Index) is refused
// above this size, as a chunk is, rather than allocated.
inline constexpr std::uint64_t kMaxRecordBytes = kMaxChunkBytes;

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};

/// The specification's name of the record ("Message Index"), "unknown" for other opcodes.
const char* record_name(std::uint8_t opcode);

/// Where a record lies, for errors: a file position, or an offset in a chunk's
/// decompressed records.
struct Location {
  std::uint64_t position = 0;
  std::optional<std::uint64_t> chunk;  ///< the Chunk record's file position, inside one

  std::string text() const;
};

/// The error about the `opcode` record at `at` of `file`: "<file>: MCAP <record> record at
/// <location>: <what>".
[[noreturn]] void refuse_record(const std::string& file, std::uint8_t opcode, const Location& at,
                                const std::string& what);

/// A string read from the file, for an error message: printable, and cut short (a hostile
/// one may be megabytes long).
std::string shown(std::string_view text);

/// The little-endian u64 at `bytes`.
std::uint64_t load_u64(const std::uint8_t* bytes);

/// The little-endian fields of one record's content, each read checked against what is
/// left of the record: a length a hostile file makes huge is refused, naming the file, the
/// record, its position and the field. Refers to `file` and `data`, which must outlive it.
class Fields {
 public:
  Fields(const std::string& file, std::uint8_t opcode, Location at, const std::uint8_t* data,
         std::size_t size)
      : file_(file), opcode_(opcode), at_(std::move(at)), data_(data), size_(size) {}

  std::uint8_t u8(const char* field) { return static_cast<std::uint8_t>(integer(1, field)); }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(integer(2, field)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(integer(4, field)); }
  std::uint64_t u64(const char* field) { return integer(8, field); }
  std::string string(const char* field);
  /// A map or array: its u32 byte length, then its entries, read with the Fields returned.
  Fields nested(const char* field);

  std::size_t remaining() const { return size_ - position_; }

  [[noreturn]] void refuse(const std::string& what) const {
    refuse_record(file_, opcode_, at_, what);
  }

 private:
  void require(std::uint64_t count, const char* field, const char* what) const;
  std::uint64_t integer(std::size_t bytes, const char* field);

  const std::string& file_;
  std::uint8_t opcode_;
  Location at_;
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t position_ = 0;
};

/// One record found in a buffer (a decompressed chunk, the summary section).
struct RecordView {
  std::uint8_t opcode = 0;
  Location at;
  const std::uint8_t* content = nullptr;
  std::size_t size = 0;
};

/// The record at `at`, the start of what is left of its buffer (`left` bytes at `data`);
/// one whose length runs past the buffer is refused.
RecordView record_in_buffer(const std::string& file, const std::uint8_t* data, std::size_t left,
                            const Location& at);

/// Calls visit(RecordView) for each record of the `size` bytes at `data`, whose first byte
/// is at `start` (a file position, or 0 of `chunk`'s records). A record whose length runs
/// past the buffer is refused.
template <typename Visit>
void for_each_record(const std::string& file, const std::uint8_t* data, std::size_t size,
                     std::uint64_t start, std::optional<std::uint64_t> chunk, Visit&& visit) {
  std::size_t offset = 0;
  while (offset < size) {
    const RecordView record =
        record_in_buffer(file, data + offset, size - offset, Location{start + offset, chunk});
    visit(record);
    offset += kRecordPrefix + record.size;
  }
}

// --- the records' fields, each read with its checks

struct Footer {
  std::uint64_t summary_start = 0;         ///< 0: no summary section
  std::uint64_t summary_offset_start = 0;  ///< 0: no summary offset section
  std::uint32_t summary_crc = 0;           ///< 0: none recorded
};

struct SchemaRecord {
  std::uint16_t id = 0;  ///< never 0 (reserved for channels without a schema)
  std::string name;
};

struct ChannelRecord {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;
};

/// What precedes a Message record's data.
struct MessageHeader {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;  ///< [ns]
  std::uint64_t publish_time = 0;
};

/// A Chunk record's header, where its records lie and how they decompress.
struct Chunk {
  std::uint64_t position = 0;          ///< of the Chunk record
  std::uint64_t records_position = 0;  ///< of its (compressed) records in the file
  std::uint64_t records_size = 0;      ///< compressed
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  ///< 0: none recorded
  Compression compression = Compression::kNone;
};

/// The fields of a Chunk Index record the reader uses.
struct ChunkIndex {
  std::uint64_t chunk_start = 0;   ///< the Chunk record's file position
  std::uint64_t chunk_length = 0;  ///< the Chunk record's, prefix included
  /// (channel, file position of its Message Index record after the chunk)
  std::vector<std::pair<std::uint16_t, std::uint64_t>> message_indexes;
  std::uint64_t uncompressed_size = 0;  ///< at most kMaxChunkBytes
};

/// A Message Index record: one channel's messages in one chunk.
struct MessageIndex {
  struct Entry {
    std::uint64_t log_time = 0;  ///< [ns]
    std::uint64_t offset = 0;    ///< of the Message record in the chunk's decompressed records
  };
  std::uint16_t channel_id = 0;
  std::vector<Entry> entries;
};

/// A Message record of a chunk: its fixed fields, and where its data lies.
struct ChunkMessage {
  Location at;
  MessageHeader header;
  std::uint64_t data_offset = 0;  ///< of its data in the chunk's decompressed records
  std::uint64_t data_size = 0;
};

/// Refuses an `offset` of a chunk's decompressed records (`records_size` bytes; the chunk at
/// file position `chunk`) where no record's opcode and length fit.
void require_record_in_chunk(const std::string& file, std::uint64_t records_size,
                             std::uint64_t offset, std::uint64_t chunk);

/// The Message record at `offset` of a chunk's decompressed records (`records_size` bytes;
/// the chunk at file position `chunk`), refused unless it is one whose length stays inside
/// the chunk and that holds its fixed fields. `records` holds `available` bytes of the
/// records, from byte `first` (<= offset) on: at least the record's opcode, length and
/// fixed fields (or all up to the chunk's end), which is all this reads of it, so that
/// read_prefix() can pass a part of the chunk.
ChunkMessage message_in_chunk(const std::string& file, const std::uint8_t* records,
                              std::uint64_t first, std::size_t available,
                              std::uint64_t records_size, std::uint64_t offset,
                              std::uint64_t chunk);

/// A Schema record; its id 0 is refused.
SchemaRecord parse_schema(Fields& fields);
ChannelRecord parse_channel(Fields& fields);
/// The fixed fields of a Message record: a record shorter than them is refused.
MessageHeader parse_message_header(Fields& fields);
/// A Chunk Index record; a chunk said to decompress to more than kMaxChunkBytes is refused.
ChunkIndex parse_chunk_index(Fields& fields);
MessageIndex parse_message_index(Fields& fields);
/// The message_count of a Statistics record.
std::uint64_t parse_statistics_message_count(Fields& fields);

/// An MCAP file read record by record with pread (thread-safe: every member is const),
/// each record's framing checked against the section it must end in.
class RecordFile {
 public:
  /// Throws lidarpr::Error when `path` cannot be opened or is no regular file.
  explicit RecordFile(const std::filesystem::path& path);

  const std::string& name() const { return name_; }  ///< the path, for errors
  std::uint64_t size() const { return file_.size(); }
  void read_at(std::uint64_t position, void* data, std::size_t size) const {
    file_.read_at(position, data, size);
  }

  /// The magic at `position` (`which`: "start" or "end"), its major version named when
  /// only that differs.
  void check_magic(std::uint64_t position, const char* which) const;
  /// The Header's record length (opcode and length included), ending before the Footer.
  std::uint64_t header_length(std::uint64_t footer_position) const;
  /// The Footer record at `position`, ending by `end` (the final magic).
  Footer footer(std::uint64_t position, std::uint64_t end) const;

  struct Prefix {
    std::uint8_t opcode = 0;
    std::uint64_t length = 0;  ///< of the content
  };
  /// The opcode and content length of the record at `position`, which must end by `end`.
  Prefix prefix(std::uint64_t position, std::uint64_t end) const;
  /// The `length` bytes of content of the `opcode` record at `position`, at most
  /// kMaxRecordBytes.
  std::vector<std::uint8_t> content(std::uint64_t position, std::uint64_t length,
                                    std::uint8_t opcode) const;
  /// The content of the record at `position` (ending by `end`), which must be `opcode`.
  std::vector<std::uint8_t> whole(std::uint64_t position, std::uint64_t end,
                                  std::uint8_t opcode) const;

  /// The fixed fields of the Message record at `position`, of content `length` bytes.
  MessageHeader message_header(std::uint64_t position, std::uint64_t length) const;
  /// The header of the Chunk record at `position`, of content `length` bytes: its records
  /// inside the record, at most kMaxChunkBytes either way, a compression MCAP defines.
  Chunk chunk(std::uint64_t position, std::uint64_t length) const;
  /// The chunk's decompressed records into `records` (`compressed` holds what was read),
  /// their CRC checked when the chunk records one.
  void load_chunk(const Chunk& chunk, std::vector<std::uint8_t>& compressed,
                  std::vector<std::uint8_t>& records) const;
  /// Bytes `from` to `to` (at most its uncompressed_size) of the chunk's decompressed records
  /// into `records`, which start at the byte returned: `from` for an uncompressed chunk
  /// (read with pread), 0 for a compressed one (decompressed from its start, no further than
  /// `to` needs). Their CRC is not checked, since it covers all the chunk's records and
  /// decompressing them all is what a prefix saves; except when the records are loaded to
  /// the chunk's end from its start (any `from` for a compressed chunk): then this is
  /// load_chunk(), CRC checked, and returns 0.
  std::uint64_t load_chunk_range(const Chunk& chunk, std::uint64_t from, std::uint64_t to,
                                 std::vector<std::uint8_t>& compressed,
                                 std::vector<std::uint8_t>& records) const;

 private:
  RegularFile file_;
  std::string name_;
};

}  // namespace lidarpr::rosbag::mcap
