#pragma once
/// \file
/// Reading the fields of one serialised message, ROS 1 or CDR, each read checked against
/// the bytes that remain: a length or count a hostile file makes huge is refused before
/// anything is allocated, with the message type and the field named.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

class MessageReader {
 public:
  /// Reads a message of `type` (for errors) in `encoding` from `size` bytes at `data`,
  /// which must outlive the reader. For CDR, the 4-byte encapsulation header is read
  /// here: CDR_BE (00 00) and CDR_LE (00 01); a parameter-list or XCDR2 representation is
  /// refused.
  MessageReader(const std::uint8_t* data, std::size_t size, Encoding encoding,
                std::string_view type);

  std::uint8_t u8(const char* field);
  bool boolean(const char* field);
  std::uint32_t u32(const char* field);
  std::int32_t i32(const char* field);
  double f64(const char* field);
  /// A string: ROS 1 u32 length + bytes; CDR u32 length counting a terminating NUL.
  std::string string(const char* field);
  /// The element count of a sequence (or array) whose elements take at least
  /// `min_element_bytes` each, refused when that many cannot fit in what remains.
  std::uint32_t sequence_length(const char* field, std::size_t min_element_bytes);
  /// `count` bytes of a uint8 sequence, in place.
  const std::uint8_t* bytes(std::size_t count, const char* field);
  /// Skips `count` float64 values (a covariance matrix).
  void skip_f64(std::size_t count, const char* field);

  std::size_t position() const { return position_; }
  std::size_t remaining() const { return size_ - position_; }
  std::string_view type() const { return type_; }
  Encoding encoding() const { return encoding_; }

  /// Throws lidarpr::Error "<type> field '<field>': <what>" (the caller adds the file,
  /// topic and message).
  [[noreturn]] void refuse(const char* field, const std::string& what) const;

 private:
  template <typename T>
  T primitive(const char* field);
  /// CDR aligns a primitive of `size` bytes to a multiple of `size` from the byte after
  /// the encapsulation header; ROS 1 is packed.
  void align(std::size_t size, const char* field);
  void require(std::size_t count, const char* field) const;

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t position_ = 0;
  std::size_t origin_ = 0;  ///< where CDR's alignment counts from
  Encoding encoding_;
  bool swap_ = false;  ///< a big-endian CDR message on this little-endian reader
  std::string_view type_;
};

}  // namespace lidarpr::rosbag
