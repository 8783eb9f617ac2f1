#include "fuzz/fuzz_targets.h"

#include <fmt/format.h>
#include <pcl/io/lzf.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "bank/bank.h"
#include "config/experiment.h"
#include "config/value.h"
#include "core/atomic_file.h"
#include "core/npy.h"
#include "core/rng.h"
#include "data/point_cloud2_scan.h"
#include "data/poses.h"
#include "data/scan_readers.h"
#include "projection/cache_file.h"
#include "recognition/place_map.h"
#if LIDARPR_FUZZ_RECORDINGS
#include "rosbag/recording.h"
#include "rosbag/ros_messages.h"
#endif
#include "train/checkpoint_store.h"

namespace lidarpr::fuzz {
namespace {

namespace fs = std::filesystem;

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

template <typename T>
void append(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(value));
}

/// A reader that takes a path: the input becomes `scratch/name`.
FuzzTarget file_target(std::string name, std::string file_name, std::vector<std::string> seeds,
                       std::function<void(const fs::path&)> read, bool text = false) {
  FuzzTarget target;
  target.name = std::move(name);
  target.seeds = std::move(seeds);
  target.text = text;
  target.run = [file_name, read](const std::string& input, const fs::path& scratch) {
    const fs::path path = scratch / file_name;
    write_bytes(path, input);
    read(path);
  };
  return target;
}

std::vector<std::string> record_seeds(std::size_t record_bytes, std::uint64_t seed) {
  Rng rng(seed);
  std::string records;
  for (std::size_t i = 0; i < 64; ++i) {
    for (std::size_t k = 0; k < record_bytes / 4; ++k) {
      append(records, static_cast<float>(rng.uniform(-50, 50)));
    }
    for (std::size_t k = record_bytes / 4 * 4; k < record_bytes; ++k) {
      records.push_back(static_cast<char>(rng.uniform_index(256)));
    }
  }
  return {records};
}

std::vector<std::string> pcd_seeds() {
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity ring\n"
      "SIZE 4 4 4 4 2\nTYPE F F F F U\nCOUNT 1 1 1 1 1\nWIDTH 4\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ";
  std::string ascii = header + "ascii\n";
  std::string binary = header + "binary\n";
  std::string fields;  // structure of arrays, for binary_compressed
  std::string columns[5];
  for (int i = 0; i < 4; ++i) {
    const float x = 1.5f * static_cast<float>(i), y = -2.0f, z = 0.25f, intensity = 0.5f;
    const auto ring = static_cast<std::uint16_t>(i);
    ascii += fmt::format("{} {} {} {} {}\n", x, y, z, intensity, ring);
    append(binary, x), append(binary, y), append(binary, z), append(binary, intensity);
    append(binary, ring);
    append(columns[0], x), append(columns[1], y), append(columns[2], z);
    append(columns[3], intensity), append(columns[4], ring);
  }
  for (const auto& column : columns) fields += column;
  std::string compressed_block(fields.size() * 2 + 16, '\0');
  const unsigned length =
      pcl::lzfCompress(fields.data(), static_cast<unsigned>(fields.size()), compressed_block.data(),
                       static_cast<unsigned>(compressed_block.size()));
  std::string compressed = header + "binary_compressed\n";
  append(compressed, static_cast<std::uint32_t>(length));
  append(compressed, static_cast<std::uint32_t>(fields.size()));
  compressed += compressed_block.substr(0, length);
  return {ascii, binary, compressed};
}

std::vector<std::string> npy_seeds() {
  const std::vector<float> floats(24, 0.5f);
  const std::vector<std::int64_t> ints = {0, 1, 2, 3, 4, 5};
  return {encode_npy(DType::kFloat32, floats.data(), {6, 4}),
          encode_npy(DType::kInt64, ints.data(), {6}),
          encode_npy(DType::kInt64, ints.data(), {2, 3})};
}

projection::CacheLayout small_cache_layout() {
  projection::CacheLayout layout;
  layout.dtype = projection::CacheDtype::kFloat16;
  layout.channels = 2, layout.height = 4, layout.width = 4;
  layout.key_text = "fuzz cache";
  layout.key = 0x1234;
  layout.frame_ids = {"000000", "000001", "000002"};
  return layout;
}

std::vector<std::string> cache_seeds(const fs::path& scratch) {
  const fs::path path = scratch / "seed.lpc";
  {
    projection::CacheWriter writer(path, small_cache_layout());
    std::vector<float> tensor(32, 0.25f);
    writer.write(0, tensor.data());
    writer.write(2, std::vector<float>(32, 0.0f).data());
    writer.flush();
  }
  return {read_bytes(path)};
}

void read_cache(const fs::path& path) {
  const auto cache = projection::ProjectionCache::open(path);
  for (std::size_t i = 0; i < cache.size(); ++i) {
    if (cache.check(i) == projection::RecordState::kValid) cache.read(i);
    cache.is_blank(i);
  }
}

bank::DescriptorBank small_bank() {
  bank::DescriptorBank bank;
  bank.descriptors = bank::DescriptorMatrix(4, 3);
  for (std::size_t i = 0; i < bank.descriptors.values.size(); ++i) {
    bank.descriptors.values[i] = static_cast<float>(i % 5) * 0.25f;
  }
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(i, 0, 0);
    bank.poses.push_back(pose);
    bank.timestamps.push_back(0.1 * i);
    bank.frame_ids.push_back(i);
  }
  bank.meta.describer = "fuzz";
  bank.meta.sequence = "00";
  return bank;
}

/// A bank member fuzzed inside an otherwise valid bank folder.
FuzzTarget bank_target(const std::string& member, const fs::path& scratch, bool text) {
  const fs::path seed_bank = scratch / ("seed-bank-" + member);
  bank::write_bank(seed_bank, small_bank());
  FuzzTarget target;
  target.name = "bank_" + fs::path(member).stem().string();
  target.seeds = {read_bytes(seed_bank / member)};
  target.text = text;
  target.run = [seed_bank, member](const std::string& input, const fs::path& dir) {
    const fs::path bank = dir / "bank";
    fs::remove_all(bank);
    fs::copy(seed_bank, bank);
    write_bytes(bank / member, input);
    bank::read_bank(bank);
  };
  return target;
}

/// A file of an online map (has_pose.npy, travelled.npy, clouds.bin) fuzzed inside an
/// otherwise valid map: PlaceMap::load validates the map as a whole.
FuzzTarget map_target(const std::string& member, const fs::path& scratch) {
  const fs::path seed_map = scratch / ("seed-map-" + member);
  recognition::DescriberIdentity identity;
  identity.name = "fuzz";
  identity.dimension = 3;
  recognition::PlaceMap map(identity);
  bank::DescriptorBank bank = small_bank();
  bank::l2_normalize(bank.descriptors);  // a map's rows are unit vectors, as its meta says
  for (std::size_t i = 0; i < bank.size(); ++i) {
    recognition::MapEntry entry;
    entry.frame_id = bank.frame_ids[i];
    entry.timestamp_s = bank.timestamps[i];
    if (i != 2) entry.T_world_sensor = bank.poses[i];  // one entry without a pose estimate
    entry.travelled_m = static_cast<double>(i);
    map.add(bank.descriptors.row(i), entry,
            recognition::VerificationCloud{{0.5f * static_cast<float>(i), 1, 2, 3, 4, 5}, {}});
  }
  map.save(seed_map);
  FuzzTarget target;
  target.name = "map_" + fs::path(member).stem().string();
  target.seeds = {read_bytes(seed_map / member)};
  target.text = false;
  target.run = [seed_map, member, identity](const std::string& input, const fs::path& dir) {
    const fs::path copy = dir / "map";
    fs::remove_all(copy);
    fs::copy(seed_map, copy);
    write_bytes(copy / member, input);
    recognition::PlaceMap::load(copy, identity);
  };
  return target;
}

/// state.json or mining.npy fuzzed inside an otherwise valid checkpoint folder.
FuzzTarget checkpoint_target(const std::string& member, const fs::path& scratch, bool text) {
  const fs::path seed_dir = scratch / ("seed-ckpt-" + member);
  fs::create_directories(seed_dir);
  train::TrainerState state;
  state.epoch = 2, state.global_step = 12, state.negatives = 2, state.mining_epoch = 1;
  state.order_rng_state = Rng(5).state();
  state.config_hash = "0123456789abcdef";
  atomic_write_file(seed_dir / "state.json", train::state_to_json(state));
  const std::vector<std::int64_t> rows = {0, 1, 2, 3, 1, 0, 3, 2};
  write_npy(seed_dir / "mining.npy", rows, {2, 4});
  FuzzTarget target;
  target.name = "checkpoint_" + fs::path(member).stem().string();
  target.seeds = {read_bytes(seed_dir / member)};
  target.text = text;
  target.run = [seed_dir, member](const std::string& input, const fs::path& dir) {
    const fs::path ckpt = dir / "ckpt";
    fs::remove_all(ckpt);
    fs::copy(seed_dir, ckpt);
    write_bytes(ckpt / member, input);
    train::MiningState mining;
    const auto read = train::CheckpointStore::read_state(ckpt, &mining);
    Rng rng(1);
    if (!read.order_rng_state.empty()) rng.set_state(read.order_rng_state);
  };
  return target;
}

std::vector<std::string> yaml_seeds() {
  return {read_bytes(fs::path(LIDARPR_SOURCE_DIR) / "configs" / "quickstart.yaml"),
          "experiment: fuzz\nseed: 3\ntrain: {epochs: 2, batch_size: 4}\n"
          "eval: {recall_at: [1, 5, 10], positive_distance: 5.0}\n",
          "a: &x [1, 2, 3]\nb: *x\nc: {d: *x, e: [*x, *x]}\n"};
}

void read_config(const fs::path& path) {
  config::load_experiment(path, {});
}

#if LIDARPR_FUZZ_RECORDINGS
/// Opens a recording and decodes every message lidarpr reads (clouds into scans, poses),
/// as `dataset check` would.
void read_recording(const fs::path& path) {
  const auto recording = rosbag::open_recording(path);
  std::vector<std::uint8_t> bytes;
  for (std::uint32_t topic = 0; topic < recording->topics().size(); ++topic) {
    const rosbag::Topic& info = recording->topics()[topic];
    const std::string type = rosbag::message_type_name(info.type);
    const auto& pose_types = rosbag::pose_message_types();
    for (const rosbag::MessageRef& message : recording->messages(topic)) {
      recording->read(message, bytes);
      if (type == "sensor_msgs/PointCloud2") {
        data::scan_of_point_cloud2(
            rosbag::parse_point_cloud2(bytes.data(), bytes.size(), info.encoding), path);
      } else if (std::find(pose_types.begin(), pose_types.end(), type) != pose_types.end()) {
        rosbag::parse_transforms(bytes.data(), bytes.size(), info.encoding, info.type);
      }
    }
  }
}

/// A recording target whose seeds are the small recordings in tests/fuzz/recordings, written
/// by the independent writers of tests/rosbag (see the README there), named `*<extension>`.
FuzzTarget recording_target(const std::string& name, const std::string& extension) {
  std::vector<std::string> seeds;
  const fs::path folder = fs::path(LIDARPR_SOURCE_DIR) / "tests" / "fuzz" / "recordings";
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == extension) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) seeds.push_back(read_bytes(file));
  return file_target(name, "recording" + extension, std::move(seeds), read_recording);
}
#endif

}  // namespace

std::vector<FuzzTarget> fuzz_targets(const fs::path& scratch) {
  fs::create_directories(scratch);
  std::vector<FuzzTarget> targets;
  targets.push_back(file_target("kitti_scan", "000000.bin", record_seeds(16, 1),
                                [](const fs::path& p) { data::read_kitti_scan(p); }));
  targets.push_back(file_target("nclt_scan", "1326652795280148.bin", record_seeds(8, 2),
                                [](const fs::path& p) { data::read_nclt_scan(p); }));
  targets.push_back(file_target("helipr_velodyne_scan", "1.bin", record_seeds(22, 3),
                                [](const fs::path& p) { data::read_helipr_velodyne_scan(p); }));
  targets.push_back(file_target("helipr_ouster_scan", "1.bin", record_seeds(26, 4),
                                [](const fs::path& p) { data::read_helipr_ouster_scan(p); }));
  targets.push_back(file_target(
      "pcd", "scan.pcd", pcd_seeds(), [](const fs::path& p) { data::read_pcd_scan(p); }, true));
  targets.push_back(file_target(
      "kitti_poses", "00.txt", {"1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.5 0 1 0 0 0 0 1 1.5\n"},
      [](const fs::path& p) { data::read_kitti_poses(p); }, true));
  targets.push_back(file_target(
      "kitti_times", "times.txt", {"0.0\n1.036e-01\n2.07e-01\n"},
      [](const fs::path& p) { data::read_kitti_times(p); }, true));
  targets.push_back(file_target(
      "kitti_calib", "calib.txt",
      {"P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 0 -1 0 0.1 0 0 -1 0.2 1 0 0 -0.3\n"},
      [](const fs::path& p) { data::read_kitti_calib_tr(p); }, true));
  targets.push_back(file_target(
      "tum_poses", "poses.txt",
      {"# t x y z qx qy qz qw\n0.0 1 2 3 0 0 0 1\n0.1 1 2 3 0 0 0.7 0.7\n"},
      [](const fs::path& p) { data::read_tum_poses(p); }, true));
  targets.push_back(file_target(
      "nclt_ground_truth", "groundtruth.csv",
      {"1326652795280148,1.0,2.0,0.1,0.01,0.02,0.3\n1326652795380148,1.5,2.0,0.1,0.01,0.02,0.3\n"},
      [](const fs::path& p) { data::read_nclt_ground_truth(p); }, true));
  targets.push_back(file_target(
      "helipr_ground_truth", "Ouster_gt.txt",
      {"1692173348000000000 1 2 3 0 0 0 1\n1692173348100000000 1.5 2 3 0 0 0 1\n"},
      [](const fs::path& p) { data::read_helipr_ground_truth(p); }, true));
  {
    FuzzTarget npy;
    npy.name = "npy";
    npy.seeds = npy_seeds();
    npy.run = [](const std::string& input, const fs::path&) {
      const NpyArray array = decode_npy(input, "fuzz.npy");
      (void)array.element_count();
    };
    targets.push_back(std::move(npy));
  }
  targets.push_back(file_target("cache_file", "seq.lpc", cache_seeds(scratch), read_cache));
  targets.push_back(bank_target("meta.json", scratch, true));
  targets.push_back(bank_target("descriptors.npy", scratch, false));
  targets.push_back(bank_target("index.faiss", scratch, false));
  for (const char* member : {"has_pose.npy", "travelled.npy", "clouds.bin"}) {
    targets.push_back(map_target(member, scratch));
  }
  targets.push_back(checkpoint_target("state.json", scratch, true));
  targets.push_back(checkpoint_target("mining.npy", scratch, false));
  targets.push_back(file_target("yaml_config", "experiment.yaml", yaml_seeds(), read_config, true));
#if LIDARPR_FUZZ_RECORDINGS
  targets.push_back(recording_target("ros1_bag", ".bag"));
  targets.push_back(recording_target("mcap", ".mcap"));
  targets.push_back(recording_target("ros2_db3", ".db3"));
#endif
  return targets;
}

}  // namespace lidarpr::fuzz
