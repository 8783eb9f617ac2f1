#include "rosbag/ros2_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "rosbag/mcap_file.h"
#include "rosbag/ros2_db3.h"

namespace lidarpr::rosbag {
namespace {

namespace fs = std::filesystem;

/// metadata.yaml is a few kilobytes; anything far larger is not one.
constexpr std::uint64_t kMaxMetadataBytes = 64ull << 20;

/// What this reader needs of metadata.yaml.
struct BagMetadata {
  std::string storage_identifier;
  std::vector<std::string> files;
  std::string compression_format;
};

std::string_view trimmed(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

/// A YAML scalar without its quotes ('it''s' -> it's; "a\"b" -> a"b).
std::string unquoted(std::string_view text) {
  text = trimmed(text);
  if (text.size() >= 2 && text.front() == '\'' && text.back() == '\'') {
    std::string value;
    const auto inner = text.substr(1, text.size() - 2);
    for (std::size_t i = 0; i < inner.size(); ++i) {
      value += inner[i];
      if (inner[i] == '\'' && i + 1 < inner.size() && inner[i + 1] == '\'') ++i;
    }
    return value;
  }
  if (text.size() >= 2 && text.front() == '"' && text.back() == '"') {
    std::string value;
    const auto inner = text.substr(1, text.size() - 2);
    for (std::size_t i = 0; i < inner.size(); ++i) {
      if (inner[i] == '\\' && i + 1 < inner.size()) ++i;
      value += inner[i];
    }
    return value;
  }
  return std::string(text);
}

std::size_t indent_of(std::string_view line) {
  const auto first = line.find_first_not_of(' ');
  return first == std::string_view::npos ? line.size() : first;
}

/// The keys of `rosbag2_bagfile_information` this reader uses, from a line-by-line reading
/// of the block style rosbag2 writes (its keys one indent in; relative_file_paths a block
/// list of `- name` lines or a flow list `[a, b]`). nullopt when the text has no such
/// mapping.
std::optional<BagMetadata> parse_metadata(std::string_view text) {
  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start <= text.size();) {
    const auto end = std::min(text.find('\n', start), text.size());
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  BagMetadata metadata;
  bool found = false;
  std::optional<std::size_t> key_indent;  // of the mapping's keys, from its first key
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = lines[i];
    const std::string_view content = trimmed(line);
    if (content.empty() || content.front() == '#') continue;
    const std::size_t indent = indent_of(line);
    if (indent == 0) {
      if (found) break;  // the next top-level key ends the mapping
      found = trimmed(content.substr(0, content.find(':'))) == "rosbag2_bagfile_information";
      continue;
    }
    if (!found) continue;
    if (!key_indent) key_indent = indent;
    if (indent != *key_indent) continue;  // nested deeper: not a key of ours
    const auto colon = content.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view key = trimmed(content.substr(0, colon));
    const std::string_view value = trimmed(content.substr(colon + 1));
    if (key == "storage_identifier") {
      metadata.storage_identifier = unquoted(value);
    } else if (key == "compression_format") {
      metadata.compression_format = unquoted(value);
    } else if (key == "relative_file_paths") {
      if (value.size() >= 2 && value.front() == '[' && value.back() == ']') {
        std::string_view items = value.substr(1, value.size() - 2);
        while (!trimmed(items).empty()) {
          const auto comma = std::min(items.find(','), items.size());
          metadata.files.push_back(unquoted(items.substr(0, comma)));
          items = comma < items.size() ? items.substr(comma + 1) : std::string_view();
        }
        continue;
      }
      // A block list: `- item` lines indented at least as far as the key.
      while (i + 1 < lines.size()) {
        const std::string_view item = trimmed(lines[i + 1]);
        if (indent_of(lines[i + 1]) < *key_indent || item.empty() || item.front() != '-') break;
        metadata.files.push_back(unquoted(item.substr(1)));
        ++i;
      }
    }
  }
  if (!found) return std::nullopt;
  return metadata;
}

/// The folder's *.db3 and *.mcap files, in name order.
std::vector<fs::path> listed_bag_files(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const auto extension = entry.path().extension();
    if ((extension == ".db3" || extension == ".mcap") && entry.is_regular_file(error)) {
      files.push_back(entry.path());
    }
  }
  if (error) fail("{}: cannot list the ROS 2 bag folder: {}", folder.string(), error.message());
  std::sort(files.begin(), files.end());
  return files;
}

/// The files metadata.yaml lists, found in `folder` (older rosbag2 versions wrote them
/// with the folder's name in front: then by their file name).
std::vector<fs::path> metadata_files(const fs::path& folder, const BagMetadata& metadata) {
  std::vector<fs::path> files;
  for (const auto& name : metadata.files) {
    const fs::path relative(name);
    std::error_code error;
    if (fs::exists(folder / relative, error)) {
      files.push_back(folder / relative);
    } else if (fs::exists(folder / relative.filename(), error)) {
      files.push_back(folder / relative.filename());
    } else {
      fail("{}: metadata.yaml lists '{}', which is not in the folder", folder.string(),
           printable_text(name));
    }
  }
  return files;
}

std::unique_ptr<Recording> open_storage_file(const fs::path& file, const std::string& storage) {
  const std::string kind =
      !storage.empty() ? storage : (file.extension() == ".mcap" ? "mcap" : "sqlite3");
  if (kind == "sqlite3") return open_ros2_db3(file);
  if (kind == "mcap") return open_mcap(file);
  fail("{}: the bag's storage_identifier is '{}'; lidarpr reads 'sqlite3' and 'mcap'",
       file.string(), printable_text(storage));
}

class FolderRecording final : public Recording {
 public:
  FolderRecording(const fs::path& folder, std::vector<std::unique_ptr<Recording>> files)
      : Recording(folder), files_(std::move(files)) {
    for (std::uint32_t f = 0; f < files_.size(); ++f) {
      const auto& topics = files_[f]->topics();
      for (std::uint32_t t = 0; t < topics.size(); ++t) add_topic(f, t, topics[t]);
    }
  }

  std::string_view container() const override { return "ROS 2 bag folder"; }

  std::vector<MessageRef> messages(std::uint32_t topic) const override {
    check_topic(topic);
    std::vector<MessageRef> merged;
    for (std::uint32_t f = 0; f < files_.size(); ++f) {
      const auto local = local_topics_[topic][f];
      if (!local) continue;
      for (MessageRef message : files_[f]->messages(*local)) {
        message.topic = topic;
        message.file = f;
        merged.push_back(message);
      }
    }
    // Stable: equal times stay in file order.
    std::stable_sort(merged.begin(), merged.end(), [](const MessageRef& a, const MessageRef& b) {
      return a.log_time_ns < b.log_time_ns;
    });
    for (std::size_t i = 0; i < merged.size(); ++i) merged[i].index = i;
    return merged;
  }

  void read(const MessageRef& message, std::vector<std::uint8_t>& out) const override {
    const std::uint32_t file = message_file(message);
    files_[file]->read(in_file(message), out);
  }

  void read_prefix(const MessageRef& message, std::size_t max_bytes,
                   std::vector<std::uint8_t>& out) const override {
    const std::uint32_t file = message_file(message);
    files_[file]->read_prefix(in_file(message), max_bytes, out);
  }

 private:
  void add_topic(std::uint32_t file, std::uint32_t local, const Topic& topic) {
    std::size_t index = 0;
    while (index < topics_.size() && topics_[index].name != topic.name) ++index;
    if (index == topics_.size()) {
      topics_.push_back(topic);
      local_topics_.emplace_back(files_.size());
      local_topics_.back()[file] = local;
      first_file_.push_back(file);
      return;
    }
    Topic& merged = topics_[index];
    if (merged.type != topic.type || merged.encoding_text != topic.encoding_text) {
      fail("{}: topic '{}' is {} ({}) in {} but {} ({}) in {}", path().string(),
           printable_text(topic.name), printable_text(merged.type),
           printable_text(merged.encoding_text), files_[first_file_[index]]->path().string(),
           printable_text(topic.type), printable_text(topic.encoding_text),
           files_[file]->path().string());
    }
    local_topics_[index][file] = local;
    if (topic.message_count == 0) return;
    if (merged.message_count == 0) {
      merged.first_time_ns = topic.first_time_ns;
      merged.last_time_ns = topic.last_time_ns;
    } else {
      merged.first_time_ns = std::min(merged.first_time_ns, topic.first_time_ns);
      merged.last_time_ns = std::max(merged.last_time_ns, topic.last_time_ns);
    }
    merged.message_count += topic.message_count;
  }

  /// The file `message` lies in; throws for a topic or file it does not have.
  std::uint32_t message_file(const MessageRef& message) const {
    check_topic(message.topic);
    const auto local =
        message.file < files_.size() ? local_topics_[message.topic][message.file] : std::nullopt;
    if (!local) {
      fail(
          "{}: message {} of topic '{}' refers to file {}, which has no such topic (the folder "
          "has {} files)",
          path().string(), message.index, printable_text(topics_[message.topic].name), message.file,
          files_.size());
    }
    return message.file;
  }

  /// `message` as its file's recording numbers it (message_file() checked it).
  MessageRef in_file(const MessageRef& message) const {
    MessageRef local = message;
    local.topic = *local_topics_[message.topic][message.file];
    local.file = 0;
    return local;
  }

  void check_topic(std::uint32_t topic) const {
    if (topic >= topics_.size()) {
      fail("{}: topic index {} out of range: the bag has {} topics", path().string(), topic,
           topics_.size());
    }
  }

  std::vector<std::unique_ptr<Recording>> files_;
  /// [merged topic][file]: the topic's index in that file, if it has it.
  std::vector<std::vector<std::optional<std::uint32_t>>> local_topics_;
  std::vector<std::uint32_t> first_file_;  ///< the file each topic was first seen in
};

}  // namespace

std::unique_ptr<Recording> open_ros2_folder(const std::filesystem::path& folder) {
  std::error_code error;
  if (!fs::is_directory(folder, error)) {
    fail("{}: not a folder, which a ROS 2 bag (metadata.yaml and its .db3 or .mcap files) is",
         folder.string());
  }
  const fs::path metadata_path = folder / "metadata.yaml";
  std::optional<BagMetadata> metadata;
  if (fs::exists(metadata_path, error)) {
    metadata = parse_metadata(read_file(metadata_path, kMaxMetadataBytes));
  }
  if (metadata && !metadata->compression_format.empty()) {
    fail(
        "{}: a bag compressed by rosbag2 (compression_format '{}'), which lidarpr does not "
        "read; `ros2 bag convert` writes an uncompressed copy",
        folder.string(), printable_text(metadata->compression_format));
  }
  const bool listed = metadata && !metadata->files.empty();
  const auto paths = listed ? metadata_files(folder, *metadata) : listed_bag_files(folder);
  if (paths.empty()) {
    fail(
        "{}: a ROS 2 bag folder needs .db3 or .mcap files (listed in metadata.yaml's "
        "relative_file_paths, or beside it); this one has none",
        folder.string());
  }
  std::vector<std::unique_ptr<Recording>> files;
  for (const auto& path : paths) {
    files.push_back(open_storage_file(path, listed ? metadata->storage_identifier : ""));
  }
  return std::make_unique<FolderRecording>(folder, std::move(files));
}

}  // namespace lidarpr::rosbag
