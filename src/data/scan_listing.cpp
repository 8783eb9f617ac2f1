#include "data/scan_listing.h"

#include <algorithm>
#include <charconv>
#include <string>

#include "core/error.h"

namespace lidarpr::data {
namespace {

bool all_digits(const std::string& text) {
  return !text.empty() &&
         std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

void require_directory(const std::filesystem::path& path, std::string_view what) {
  std::error_code error;
  if (!std::filesystem::is_directory(path, error)) {
    fail("{} {} does not exist or is not a folder", what, path.string());
  }
}

std::vector<std::filesystem::path> list_scan_files(const std::filesystem::path& folder,
                                                   std::string_view extension,
                                                   std::string_view what) {
  require_directory(folder, what);
  std::vector<std::filesystem::path> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    if (entry.path().extension() != extension) continue;
    // With an error_code: a dangling link or a link loop (a.bin -> a.bin) is reported
    // here, not thrown by the filesystem library.
    std::error_code status_error;
    if (!entry.is_regular_file(status_error)) {
      fail("{} {}: {} is not a regular file{}", what, folder.string(),
           entry.path().filename().string(),
           status_error ? " (" + status_error.message() + ")" : std::string());
    }
    files.push_back(entry.path());
  }
  if (error) fail("cannot list {} {}: {}", what, folder.string(), error.message());
  if (files.empty()) fail("{} {} holds no {} files", what, folder.string(), extension);
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    const std::string sa = a.stem().string(), sb = b.stem().string();
    const bool na = all_digits(sa), nb = all_digits(sb);
    if (na && nb) {
      // Compare by value without overflow: strip leading zeros, then length, then text.
      const auto strip = [](const std::string& s) {
        const auto p = s.find_first_not_of('0');
        return p == std::string::npos ? std::string("0") : s.substr(p);
      };
      const std::string ta = strip(sa), tb = strip(sb);
      if (ta.size() != tb.size()) return ta.size() < tb.size();
      if (ta != tb) return ta < tb;
      return sa < sb;
    }
    if (na != nb) return na;  // numeric names first
    return sa < sb;
  });
  return files;
}

std::int64_t numeric_stem(const std::filesystem::path& file, std::string_view meaning) {
  const std::string stem = file.stem().string();
  std::int64_t value = 0;
  const auto [next, error] = std::from_chars(stem.data(), stem.data() + stem.size(), value);
  if (!all_digits(stem) || error != std::errc() || next != stem.data() + stem.size()) {
    fail("scan file {}: the name must be {} (digits only), got '{}'", file.string(), meaning, stem);
  }
  return value;
}

}  // namespace lidarpr::data
