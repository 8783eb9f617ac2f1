#include "rosbag/message_walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "support/error_matchers.h"

namespace lidarpr::testing {
namespace {

/// Reads a serialised message's fields in order, keeping only the position.
class FieldWalker {
 public:
  FieldWalker(const std::vector<std::uint8_t>& message, bool cdr) : message_(message), cdr_(cdr) {
    if (cdr) {
      big_endian_ = message.at(1) == 0;
      position_ = 4;
    }
  }

  std::uint32_t u32() {
    if (cdr_) position_ = 4 + (position_ - 4 + 3) / 4 * 4;
    std::uint32_t value = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      const std::uint32_t byte = message_.at(position_ + (big_endian_ ? i : 3 - i));
      value = value << 8 | byte;
    }
    position_ += 4;
    return value;
  }
  void u8() { position_ += 1; }
  void string() { position_ += u32(); }
  std::size_t position() const { return position_; }

 private:
  const std::vector<std::uint8_t>& message_;
  bool cdr_;
  bool big_endian_ = false;
  std::size_t position_ = 0;
};

}  // namespace

CloudData point_cloud2_data(const std::vector<std::uint8_t>& message, rosbag::Encoding encoding) {
  if (encoding != rosbag::Encoding::kRos1 && encoding != rosbag::Encoding::kCdr) {
    throw std::invalid_argument("test walker: a PointCloud2 is ROS 1 or CDR serialised");
  }
  const bool cdr = encoding == rosbag::Encoding::kCdr;
  FieldWalker walker(message, cdr);
  if (!cdr) walker.u32();  // ROS 1 header.seq
  walker.u32();            // stamp: sec
  walker.u32();            // stamp: nanosec
  walker.string();         // frame_id
  walker.u32();            // height
  walker.u32();            // width
  const std::uint32_t fields = walker.u32();
  for (std::uint32_t i = 0; i < fields; ++i) {
    walker.string();  // name
    walker.u32();     // offset
    walker.u8();      // datatype
    walker.u32();     // count
  }
  walker.u8();   // is_bigendian
  walker.u32();  // point_step
  walker.u32();  // row_step
  const std::uint32_t size = walker.u32();
  return {walker.position(), size};
}

Listing listing(const rosbag::Recording& recording) {
  Listing result;
  std::vector<std::uint8_t> bytes;
  for (std::uint32_t t = 0; t < recording.topics().size(); ++t) {
    const std::string& name = recording.topics()[t].name;
    for (const rosbag::MessageRef& message : recording.messages(t)) {
      recording.read(message, bytes);
      result.times[name].push_back(message.log_time_ns);
      result.bytes[name].push_back(bytes);
    }
  }
  return result;
}

std::string error_reading(const OpenRecording& open, const std::filesystem::path& path) {
  return message_of([&] {
    const auto recording = open(path);
    std::vector<std::uint8_t> bytes;
    for (std::uint32_t t = 0; t < recording->topics().size(); ++t) {
      for (const auto& message : recording->messages(t)) recording->read(message, bytes);
    }
  });
}

void expect_prefixes_of_read(const std::function<std::unique_ptr<rosbag::Recording>()>& open) {
  using Bytes = std::vector<std::uint8_t>;
  using rosbag::MessageRef;
  const auto reference = open();
  for (std::uint32_t t = 0; t < reference->topics().size(); ++t) {
    const auto refs = reference->messages(t);
    if (refs.empty()) continue;
    for (const std::size_t i : {std::size_t{0}, refs.size() / 2, refs.size() - 1}) {
      Bytes whole;
      reference->read(refs[i], whole);
      for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{100},
                                  std::size_t{4096}, whole.size(), whole.size() + 10}) {
        SCOPED_TRACE(reference->topics()[t].name + " message " + std::to_string(i) + " prefix " +
                     std::to_string(n) + " of " + std::to_string(whole.size()));
        const Bytes expected(
            whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(std::min(n, whole.size())));
        Bytes cold(7, 0xAB), warm(7, 0xAB);
        open()->read_prefix(refs[i], n, cold);
        reference->read_prefix(refs[i], n, warm);
        EXPECT_TRUE(cold == expected);
        EXPECT_TRUE(warm == expected);
      }
    }
  }
  const auto sequential = open();
  const Listing wholes = listing(*reference);
  for (const std::size_t n : {std::size_t{4096}, std::numeric_limits<std::size_t>::max()}) {
    for (std::uint32_t t = 0; t < reference->topics().size(); ++t) {
      for (const MessageRef& ref : reference->messages(t)) {
        Bytes prefix;
        sequential->read_prefix(ref, n, prefix);
        const Bytes& whole = wholes.bytes.at(reference->topics()[t].name)[ref.index];
        EXPECT_TRUE(prefix == Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(
                                                                       std::min(n, whole.size()))))
            << reference->topics()[t].name << " message " << ref.index << " prefix " << n;
      }
    }
  }
}

}  // namespace lidarpr::testing
