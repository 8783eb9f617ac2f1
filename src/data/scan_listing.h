#pragma once
/// \file
/// Finding the scan files of a sequence folder.

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

namespace lidarpr::data {

/// Regular files in `folder` whose extension is `extension` (".bin"), in natural order
/// (numeric stems by value, the rest by name). Throws lidarpr::Error when the folder does
/// not exist or holds no such file; `what` names the folder's role in the message.
std::vector<std::filesystem::path> list_scan_files(const std::filesystem::path& folder,
                                                   std::string_view extension,
                                                   std::string_view what);

/// The file name's stem as a non-negative integer (KITTI frame number, NCLT utime, HeLiPR
/// t_ns); throws naming the file when it is not one.
std::int64_t numeric_stem(const std::filesystem::path& file, std::string_view meaning);

/// Throws "<what> <path> does not exist" unless `path` is a directory.
void require_directory(const std::filesystem::path& path, std::string_view what);

}  // namespace lidarpr::data
