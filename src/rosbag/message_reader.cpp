#include "rosbag/message_reader.h"

#include <fmt/format.h>

#include <cstring>
#include <type_traits>

#include "core/error.h"

namespace lidarpr::rosbag {
namespace {

static_assert(sizeof(double) == 8 && sizeof(float) == 4, "IEEE 754 types expected");

template <typename T>
T byte_swapped(T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

}  // namespace

MessageReader::MessageReader(const std::uint8_t* data, std::size_t size, Encoding encoding,
                             std::string_view type)
    : data_(data), size_(size), encoding_(encoding), type_(type) {
  if (encoding == Encoding::kOther)
    refuse("(encoding)", "the message encoding is neither ros1 nor cdr");
  if (encoding != Encoding::kCdr) return;
  if (size < 4)
    refuse("(encapsulation)",
           fmt::format("a CDR message needs a 4-byte header, it has {} bytes", size));
  // The representation identifier: 0x0000 CDR_BE, 0x0001 CDR_LE (XCDR1, ROS 2's default).
  if (data[0] != 0 || data[1] > 1) {
    refuse("(encapsulation)",
           fmt::format("representation {:02x} {:02x} is not plain CDR (00 00 big-endian or 00 01 "
                       "little-endian)",
                       data[0], data[1]));
  }
  swap_ = data[1] == 0;
  position_ = origin_ = 4;
}

void MessageReader::refuse(const char* field, const std::string& what) const {
  fail("{} field '{}': {}", type_, field, what);
}

void MessageReader::require(std::size_t count, const char* field) const {
  if (count > remaining()) {
    refuse(field, fmt::format("needs {} bytes at byte {} but the message has {} left", count,
                              position_, remaining()));
  }
}

void MessageReader::align(std::size_t size, const char* field) {
  if (encoding_ != Encoding::kCdr) return;
  const std::size_t misalignment = (position_ - origin_) % size;
  if (misalignment == 0) return;
  require(size - misalignment, field);
  position_ += size - misalignment;
}

template <typename T>
T MessageReader::primitive(const char* field) {
  static_assert(std::is_trivially_copyable_v<T>);
  align(sizeof(T), field);
  require(sizeof(T), field);
  T value;
  std::memcpy(&value, data_ + position_, sizeof(T));
  position_ += sizeof(T);
  return swap_ ? byte_swapped(value) : value;
}

std::uint8_t MessageReader::u8(const char* field) {
  return primitive<std::uint8_t>(field);
}

bool MessageReader::boolean(const char* field) {
  const std::uint8_t value = u8(field);
  if (value > 1) refuse(field, fmt::format("a bool must be 0 or 1, it is {}", value));
  return value == 1;
}

std::uint32_t MessageReader::u32(const char* field) {
  return primitive<std::uint32_t>(field);
}
std::int32_t MessageReader::i32(const char* field) {
  return primitive<std::int32_t>(field);
}
double MessageReader::f64(const char* field) {
  return primitive<double>(field);
}

std::string MessageReader::string(const char* field) {
  const std::uint32_t length = u32(field);
  require(length, field);
  const char* text = reinterpret_cast<const char*>(data_ + position_);
  position_ += length;
  if (encoding_ != Encoding::kCdr) return std::string(text, length);
  // CDR counts the terminating NUL; an empty string is length 1 ("\0"), some writers 0.
  if (length == 0) return {};
  if (text[length - 1] != '\0') refuse(field, "a CDR string must end with its NUL byte");
  return std::string(text, length - 1);
}

std::uint32_t MessageReader::sequence_length(const char* field, std::size_t min_element_bytes) {
  const std::uint32_t count = u32(field);
  if (min_element_bytes > 0 && count > remaining() / min_element_bytes) {
    refuse(field, fmt::format("{} elements of at least {} bytes do not fit in the {} bytes left",
                              count, min_element_bytes, remaining()));
  }
  return count;
}

const std::uint8_t* MessageReader::bytes(std::size_t count, const char* field) {
  require(count, field);
  const std::uint8_t* start = data_ + position_;
  position_ += count;
  return start;
}

void MessageReader::skip_f64(std::size_t count, const char* field) {
  if (count == 0) return;
  align(8, field);
  if (count > remaining() / 8) {
    refuse(field, fmt::format("{} float64 values do not fit in the {} bytes left at byte {}", count,
                              remaining(), position_));
  }
  position_ += count * 8;
}

}  // namespace lidarpr::rosbag
