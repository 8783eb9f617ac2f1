// A recording as a sequence (dataset.format rosbag): the clouds of one PointCloud2 topic
// are the frames, in the order of their header stamps; their poses come from an odometry
// or pose topic, or from tf, interpolated to each cloud's stamp. Opening reads the
// container's index, each cloud's header (its stamp and frame) and every pose message;
// a scan's points are read when asked for.
#include <fmt/format.h>

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "data/open_sequence.h"
#include "data/point_cloud2_scan.h"
#include "data/recording_summary.h"
#include "data/scan_listing.h"
#include "data/sequence_formats.h"
#include "rosbag/recording.h"
#include "rosbag/ros_messages.h"
#include "rosbag/tf_buffer.h"

namespace lidarpr::data::detail {
namespace {

namespace fs = std::filesystem;
using rosbag::MessageRef;
using rosbag::Recording;

constexpr const char* kPointCloud2 = "sensor_msgs/PointCloud2";
constexpr const char* kTfMessage = "tf2_msgs/TFMessage";
/// What opening reads of each cloud: its header (stamp, frame_id) lies in the first bytes.
constexpr std::size_t kHeaderPrefixBytes = 4096;

/// What a cloud message says about itself before its points are read.
struct CloudMessage {
  MessageRef ref;
  std::int64_t stamp_ns = 0;
  std::string frame_id;
};

class RosbagSequence final : public Sequence {
 public:
  RosbagSequence(const DatasetConfig& config, const std::string& name,
                 std::shared_ptr<const Recording> recording, std::uint32_t topic,
                 std::vector<MessageRef> refs, bool has_poses, std::vector<FrameInfo> frames,
                 std::string provenance, std::size_t dropped_without_pose)
      : Sequence("rosbag/" + name, dataset_sensor_model(config), has_poses),
        recording_(std::move(recording)),
        topic_(topic),
        refs_(std::move(refs)),
        provenance_(std::move(provenance)) {
    missing_poses_reason_ = "dataset.topics.poses is empty";
    report_.scans_on_disk = refs_.size();
    report_.dropped_without_pose = dropped_without_pose;
    set_frames(std::move(frames), config.selection);
  }

  std::string provenance() const override { return provenance_; }

 protected:
  Scan read_scan(const FrameInfo& frame, ScanReadStats* stats) const override {
    const MessageRef& ref = refs_.at(static_cast<std::size_t>(frame.frame_id));
    const rosbag::Topic& topic = recording_->topics()[topic_];
    return with_context(
        fmt::format("{}: topic {} message {}", recording_->path().string(), topic.name, ref.index),
        [&] {
          thread_local std::vector<std::uint8_t> bytes;
          recording_->read(ref, bytes);
          const auto cloud = rosbag::parse_point_cloud2(bytes.data(), bytes.size(), topic.encoding);
          return scan_of_point_cloud2(cloud, recording_->path(), stats);
        });
  }

 private:
  std::shared_ptr<const Recording> recording_;
  std::uint32_t topic_;
  std::vector<MessageRef> refs_;  ///< by frame id: the clouds in stamp order
  std::string provenance_;
};

/// <root>/<name> as given, else with the containers' extensions.
fs::path recording_path(const DatasetConfig& config, const std::string& name) {
  const fs::path root(config.root);
  require_directory(root, "rosbag dataset.root");
  std::vector<fs::path> tried{root / name};
  for (const char* extension : {".bag", ".mcap", ".db3"})
    tried.push_back(root / (name + extension));
  for (const auto& path : tried) {
    std::error_code error;
    if (fs::exists(path, error)) return path;
  }
  std::vector<std::string> shown;
  for (const auto& path : tried) shown.push_back(path.string());
  fail("recording '{}' not found: none of {} exists", name, fmt::join(shown, ", "));
}

std::uint32_t cloud_topic(const Recording& recording, const std::string& configured) {
  if (!configured.empty()) {
    const std::uint32_t index = recording.topic_index(configured);
    const auto& topic = recording.topics()[index];
    if (rosbag::message_type_name(topic.type) != kPointCloud2) {
      fail("{}: dataset.topics.points is {}, a {} topic, not a {} one", recording.path().string(),
           configured, topic.type, kPointCloud2);
    }
    return index;
  }
  std::vector<std::uint32_t> clouds;
  for (std::uint32_t i = 0; i < recording.topics().size(); ++i) {
    if (rosbag::message_type_name(recording.topics()[i].type) == kPointCloud2) clouds.push_back(i);
  }
  if (clouds.size() == 1) return clouds.front();
  fail("{}: {} {} topics; set dataset.topics.points to one of its topics: {}",
       recording.path().string(), clouds.empty() ? "no" : "several", kPointCloud2,
       recording.topic_list());
}

/// Each cloud's stamp and frame, sorted by stamp; two clouds with one stamp are refused.
std::vector<CloudMessage> read_cloud_headers(const Recording& recording, std::uint32_t topic) {
  const rosbag::Topic& info = recording.topics()[topic];
  std::vector<CloudMessage> clouds;
  std::vector<std::uint8_t> bytes;
  for (const MessageRef& ref : recording.messages(topic)) {
    CloudMessage cloud;
    cloud.ref = ref;
    with_context(
        fmt::format("{}: topic {} message {}", recording.path().string(), info.name, ref.index),
        [&] {
          recording.read_prefix(ref, kHeaderPrefixBytes, bytes);
          rosbag::MessageHeader header;
          try {
            header = rosbag::parse_header(bytes.data(), bytes.size(), info.encoding, info.type);
          } catch (const Error&) {
            // A frame_id longer than the prefix: read the whole message (its errors stand).
            recording.read(ref, bytes);
            header = rosbag::parse_header(bytes.data(), bytes.size(), info.encoding, info.type);
          }
          cloud.stamp_ns = header.stamp_ns;
          cloud.frame_id = std::move(header.frame_id);
        });
    clouds.push_back(std::move(cloud));
  }
  std::stable_sort(clouds.begin(), clouds.end(), [](const CloudMessage& a, const CloudMessage& b) {
    return a.stamp_ns < b.stamp_ns;
  });
  for (std::size_t i = 1; i < clouds.size(); ++i) {
    if (clouds[i].stamp_ns == clouds[i - 1].stamp_ns) {
      fail(
          "{}: topic {} messages {} and {} have the same header stamp {} ns; frames need "
          "distinct times",
          recording.path().string(), info.name, clouds[i - 1].ref.index, clouds[i].ref.index,
          clouds[i].stamp_ns);
    }
  }
  return clouds;
}

std::vector<rosbag::StampedTransform> read_transforms(const Recording& recording,
                                                      std::uint32_t topic) {
  const rosbag::Topic& info = recording.topics()[topic];
  std::vector<rosbag::StampedTransform> all;
  std::vector<std::uint8_t> bytes;
  for (const MessageRef& ref : recording.messages(topic)) {
    with_context(
        fmt::format("{}: topic {} message {}", recording.path().string(), info.name, ref.index),
        [&] {
          recording.read(ref, bytes);
          for (auto& transform :
               rosbag::parse_transforms(bytes.data(), bytes.size(), info.encoding, info.type)) {
            all.push_back(std::move(transform));
          }
        });
  }
  return all;
}

Eigen::Isometry3d sensor_to_base(const RosbagConfig& config) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (config.sensor_to_base.empty()) return pose;
  const auto& v = config.sensor_to_base;  // the schema checked 7 values, a unit quaternion
  pose.linear() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return pose;
}

/// The pose of each cloud's base at its stamp; nullopt where the poses do not reach it.
class PoseSource {
 public:
  PoseSource(const DatasetConfig& config, const Recording& recording) : config_(config) {
    const std::uint32_t topic = recording.topic_index(config.topics.poses);
    const auto& info = recording.topics()[topic];
    type_ = rosbag::message_type_name(info.type);
    const auto& types = rosbag::pose_message_types();
    if (std::find(types.begin(), types.end(), type_) == types.end()) {
      fail("{}: dataset.topics.poses is {}, a {} topic; poses are read from {}",
           recording.path().string(), info.name, info.type, fmt::join(types, ", "));
    }
    if (type_ == kTfMessage) {
      for (const auto& transform : read_transforms(recording, topic)) tf_.add(transform, false);
      if (!config.topics.tf_static.empty()) {
        for (std::uint32_t i = 0; i < recording.topics().size(); ++i) {
          if (recording.topics()[i].name != config.topics.tf_static) continue;
          for (const auto& transform : read_transforms(recording, i)) tf_.add(transform, true);
        }
      }
      return;
    }
    for (const auto& transform : read_transforms(recording, topic)) {
      if (series_.empty()) {
        parent_ = transform.parent;
      } else if (transform.parent != parent_) {
        fail("{}: topic {} gives poses in frame '{}' and later in '{}'; one fixed frame is needed",
             recording.path().string(), info.name, parent_, transform.parent);
      }
      series_.add(transform.stamp_ns, transform.transform);
    }
  }

  std::optional<Eigen::Isometry3d> base_pose(const CloudMessage& cloud) const {
    if (type_ != kTfMessage) return series_.at(cloud.stamp_ns);
    const std::string& base =
        config_.rosbag.base_frame.empty() ? cloud.frame_id : config_.rosbag.base_frame;
    const std::string world =
        config_.rosbag.world_frame.empty() ? tf_.root_of(base) : config_.rosbag.world_frame;
    return tf_.lookup(world, base, cloud.stamp_ns);
  }

 private:
  const DatasetConfig& config_;
  std::string type_;
  std::string parent_;
  rosbag::TransformSeries series_;
  rosbag::TfBuffer tf_;
};

}  // namespace

std::unique_ptr<Sequence> open_rosbag_sequence(const DatasetConfig& config,
                                               const std::string& name) {
  const fs::path path = recording_path(config, name);
  std::shared_ptr<const Recording> recording = rosbag::open_recording(path);
  const std::uint32_t topic = cloud_topic(*recording, config.topics.points);
  const auto clouds = read_cloud_headers(*recording, topic);
  const bool has_poses = !config.topics.poses.empty();
  std::optional<PoseSource> poses;
  if (has_poses) poses.emplace(config, *recording);
  const Eigen::Isometry3d extrinsic = sensor_to_base(config.rosbag);

  std::vector<MessageRef> refs;
  std::vector<FrameInfo> frames;
  std::size_t dropped_without_pose = 0;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    refs.push_back(clouds[i].ref);
    FrameInfo frame;
    frame.frame_id = static_cast<std::int64_t>(i);
    frame.timestamp_s = static_cast<double>(clouds[i].stamp_ns) * 1e-9;
    frame.scan_path = path;
    if (poses) {
      const auto base = with_context(
          fmt::format("{}: the pose of topic {} message {} (stamp {} ns)", path.string(),
                      recording->topics()[topic].name, clouds[i].ref.index, clouds[i].stamp_ns),
          [&] { return poses->base_pose(clouds[i]); });
      if (!base) {
        ++dropped_without_pose;
        continue;
      }
      frame.T_world_sensor = *base * extrinsic;
    }
    frames.push_back(std::move(frame));
  }
  if (has_poses && frames.empty() && !clouds.empty()) {
    fail("{}: none of the {} clouds of {} lies inside the time range of the poses of {}",
         path.string(), clouds.size(), recording->topics()[topic].name, config.topics.poses);
  }
  const auto& v = config.rosbag.sensor_to_base;
  const std::string provenance = fmt::format(
      "format=rosbag path={} container={} points={} poses={} tf_static={} world_frame={} "
      "base_frame={} sensor_to_base={} {}",
      fs::absolute(path).lexically_normal().string(), recording->container(),
      recording->topics()[topic].name, config.topics.poses, config.topics.tf_static,
      config.rosbag.world_frame, config.rosbag.base_frame, fmt::join(v, ","),
      describe_selection(config.selection));
  return std::make_unique<RosbagSequence>(config, name, std::move(recording), topic,
                                          std::move(refs), has_poses, std::move(frames), provenance,
                                          dropped_without_pose);
}

}  // namespace lidarpr::data::detail

namespace lidarpr::data {

RecordingSummary summarise_recording(const DatasetConfig& config, const std::string& name) {
  const auto recording = rosbag::open_recording(detail::recording_path(config, name));
  RecordingSummary summary;
  summary.path = recording->path().string();
  summary.container = std::string(recording->container());
  for (const rosbag::Topic& topic : recording->topics()) {
    RecordedTopic listed;
    listed.name = topic.name;
    listed.type = topic.type;
    listed.encoding = topic.encoding_text;
    listed.messages = topic.message_count;
    listed.first_s = static_cast<double>(topic.first_time_ns) * 1e-9;
    listed.last_s = static_cast<double>(topic.last_time_ns) * 1e-9;
    if (topic.message_count > 1 && topic.last_time_ns > topic.first_time_ns) {
      listed.rate_hz =
          static_cast<double>(topic.message_count - 1) / (listed.last_s - listed.first_s);
    }
    summary.topics.push_back(std::move(listed));
  }
  return summary;
}

}  // namespace lidarpr::data
