#include "core/run_directory.h"

#include <ctime>

#include "core/error.h"

namespace lidarpr {

std::string timestamp_for_run(std::chrono::system_clock::time_point when) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(when);
  std::tm local{};
  localtime_r(&seconds, &local);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%d-%H%M%S", &local);
  return text;
}

void check_path_component(const std::string& name, const std::string& what) {
  if (name.empty() || name == "." || name == ".." ||
      name.find_first_of("/\\") != std::string::npos) {
    fail("{} '{}' must be a plain name (no '/', not empty, not '.' or '..')", what, name);
  }
}

std::filesystem::path create_run_directory(const std::filesystem::path& root,
                                           const std::string& experiment,
                                           std::chrono::system_clock::time_point when) {
  check_path_component(experiment, "experiment name");
  const std::filesystem::path parent = root / experiment;
  std::error_code error;
  std::filesystem::create_directories(parent, error);
  if (error) fail("cannot create output folder '{}': {}", parent.string(), error.message());

  const std::string stamp = timestamp_for_run(when);
  for (int attempt = 1; attempt < 1000; ++attempt) {
    auto candidate = parent / (attempt == 1 ? stamp : fmt::format("{}-{}", stamp, attempt));
    // create_directory is atomic: it returns false when another run took the name first.
    if (std::filesystem::create_directory(candidate, error)) return candidate;
    if (error) fail("cannot create run folder '{}': {}", candidate.string(), error.message());
  }
  fail("too many runs of '{}' started at {} in '{}'", experiment, stamp, parent.string());
}

}  // namespace lidarpr
