#pragma once
/// \file
/// TensorBoard event files (`events.out.tfevents.<time>.<host>`) with scalar summaries,
/// written without a protobuf dependency: TFRecord framing (uint64 length, masked CRC32C
/// of the length, payload, masked CRC32C of the payload) around hand-encoded
/// tensorflow.Event messages (wall_time = 1, step = 2, file_version = 3, summary = 5;
/// Summary.value = 1; Value.tag = 1, Value.simple_value = 2). Records are appended and
/// flushed one by one, as TensorBoard expects of a growing event file.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace lidarpr::train {

/// TFRecord's masked CRC: ((crc >> 15) | (crc << 17)) + 0xa282ead8.
std::uint32_t masked_crc32c(const void* data, std::size_t size);

/// One TFRecord: framing around `payload`.
std::string tfrecord(std::string_view payload);
/// A serialised tensorflow.Event with one scalar summary.
std::string scalar_event(double wall_time, std::int64_t step, std::string_view tag, float value);
/// The first Event of a file: file_version "brain.Event:2".
std::string file_version_event(double wall_time);

class EventWriter {
 public:
  /// Creates a new event file in `folder` (created if missing); throws lidarpr::Error naming
  /// the file when it cannot.
  explicit EventWriter(const std::filesystem::path& folder);
  ~EventWriter();
  EventWriter(const EventWriter&) = delete;
  EventWriter& operator=(const EventWriter&) = delete;

  void add_scalar(std::string_view tag, std::int64_t step, double value);
  const std::filesystem::path& path() const { return path_; }

 private:
  void write_record(const std::string& payload);

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

}  // namespace lidarpr::train
