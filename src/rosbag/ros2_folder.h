#pragma once
/// \file
/// A ROS 2 bag folder (what `ros2 bag record` writes) as one Recording: metadata.yaml and
/// the storage files it lists, each opened with open_ros2_db3 (sqlite3) or open_mcap.
///
/// Of metadata.yaml only `rosbag2_bagfile_information.storage_identifier`,
/// `relative_file_paths` (a block or flow list) and `compression_format` are read, by a small
/// line parser (the rosbag library links no YAML library). A folder without metadata.yaml,
/// or with one that lists no files, is read as its *.db3 and *.mcap files in name order.
/// A bag compressed by rosbag2 (compression_format set: .db3.zstd files or zstd messages)
/// is refused; `ros2 bag convert` writes an uncompressed copy.
///
/// Topics merge by name across the files: a topic must have the same type and
/// serialisation in each (else an error naming both files); counts add, first and last
/// times span the files. messages() merges the files' lists by log time (equal times in
/// file order) and numbers them anew; MessageRef.file is the file's position in the list
/// above, and `block` and `offset` are that file's. read() is as thread-safe as the
/// files' readers (both are).

#include <filesystem>
#include <memory>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

/// Opens the rosbag2 folder `folder`; throws lidarpr::Error naming the folder (and the file)
/// for a folder without bag files, a listed file that is missing, a compressed bag, a
/// storage other than sqlite3 and mcap, or topics whose types disagree between files.
std::unique_ptr<Recording> open_ros2_folder(const std::filesystem::path& folder);

}  // namespace lidarpr::rosbag
