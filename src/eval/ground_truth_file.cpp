#include "eval/ground_truth_file.h"

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/checksum.h"
#include "core/npy.h"
#include "core/npz.h"

namespace lidarpr::eval {

std::uint64_t ground_truth_hash(const std::vector<GroundTruthPair>& pairs) {
  Checksum64 hash;
  fmt::memory_buffer line;
  for (const GroundTruthPair& pair : pairs) {
    line.clear();
    fmt::format_to(std::back_inserter(line), "{},{}\n", pair.query_id, pair.database_id);
    hash.update(line.data(), line.size());
  }
  return hash.digest();
}

std::string ground_truth_hash_text(const std::vector<GroundTruthPair>& pairs) {
  return "xxh3:" + hex64(ground_truth_hash(pairs));
}

std::string ground_truth_file_name(GroundTruthFile format) {
  switch (format) {
    case GroundTruthFile::kNone:
      return "";
    case GroundTruthFile::kCsv:
      return "ground_truth.csv";
    case GroundTruthFile::kNpz:
      return "ground_truth.npz";
  }
  return "";
}

namespace {

std::string ground_truth_csv(const std::vector<GroundTruthPair>& pairs) {
  std::string out = "query_id,database_id,distance_m\n";
  for (const GroundTruthPair& pair : pairs) {
    out += fmt::format("{},{},{:.4f}\n", pair.query_id, pair.database_id, pair.distance_m);
  }
  return out;
}

std::vector<NpzEntry> ground_truth_npz(const std::vector<GroundTruthPair>& pairs) {
  std::vector<std::int64_t> query_ids, database_ids;
  std::vector<double> distances;
  query_ids.reserve(pairs.size());
  database_ids.reserve(pairs.size());
  distances.reserve(pairs.size());
  for (const GroundTruthPair& pair : pairs) {
    query_ids.push_back(pair.query_id);
    database_ids.push_back(pair.database_id);
    distances.push_back(pair.distance_m);
  }
  const std::vector<std::int64_t> shape = {static_cast<std::int64_t>(pairs.size())};
  return {{"query_id", encode_npy(DType::kInt64, query_ids.data(), shape)},
          {"database_id", encode_npy(DType::kInt64, database_ids.data(), shape)},
          {"distance_m", encode_npy(DType::kFloat64, distances.data(), shape)}};
}

}  // namespace

void write_ground_truth(const std::filesystem::path& dir, const std::vector<GroundTruthPair>& pairs,
                        GroundTruthFile format) {
  const std::filesystem::path path = dir / ground_truth_file_name(format);
  switch (format) {
    case GroundTruthFile::kNone:
      return;
    case GroundTruthFile::kCsv:
      atomic_write_file(path, ground_truth_csv(pairs));
      return;
    case GroundTruthFile::kNpz:
      write_npz(path, ground_truth_npz(pairs));
      return;
  }
}

}  // namespace lidarpr::eval
