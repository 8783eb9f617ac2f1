#include "data/pcd_header.h"

#include <map>

#include "core/checked_size.h"
#include "core/error.h"
#include "data/lzf.h"

namespace lidarpr::data {
namespace {

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

constexpr const char* kKeys[] = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                 "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};

bool is_key(std::string_view word) {
  for (const char* key : kKeys) {
    if (word == key) return true;
  }
  return false;
}

std::string printable(std::string_view text, std::size_t limit = 40) {
  std::string out;
  for (const char c : text.substr(0, limit)) {
    out += (c >= 32 && c < 127) ? c : '?';
  }
  return out;
}

std::uint64_t number(const std::string& origin, const char* key, std::string_view word,
                     std::uint64_t max) {
  const auto value = parse_unsigned(word);
  if (!value || *value > max) {
    fail("PCD file {}: {} '{}' is not a whole number from 0 to {}", origin, key, printable(word),
         max);
  }
  return *value;
}

}  // namespace

const PcdField* PcdHeader::find(std::string_view name) const {
  for (const auto& field : fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

PcdHeader parse_pcd_header(std::string_view file, const std::string& origin) {
  std::map<std::string, std::vector<std::string_view>> keys;
  std::size_t position = 0;
  bool saw_data = false;
  while (!saw_data) {
    if (position >= file.size()) break;
    if (position > kPcdMaxHeaderBytes) {
      fail("PCD file {}: no DATA line in the first {} bytes", origin, kPcdMaxHeaderBytes);
    }
    const std::size_t end = file.find('\n', position);
    std::string_view line = file.substr(
        position, end == std::string_view::npos ? file.size() - position : end - position);
    position = end == std::string_view::npos ? file.size() : end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto words = words_of(line);
    if (words.empty() || words[0][0] == '#') continue;
    if (!is_key(words[0])) {
      fail(
          "PCD file {}: header line '{}' is not a PCD header key (expected FIELDS, SIZE, TYPE, "
          "COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA)",
          origin, printable(line));
    }
    const std::string key(words[0]);
    if (keys.count(key) != 0) fail("PCD file {}: header key {} appears twice", origin, key);
    keys[key].assign(words.begin() + 1, words.end());
    saw_data = key == "DATA";
  }
  for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"}) {
    if (keys.count(key) == 0 || keys[key].empty())
      fail("PCD file {}: header lacks {}", origin, key);
  }

  PcdHeader header;
  header.data_offset = position;
  const auto& names = keys["FIELDS"];
  if (names.size() > kPcdMaxFields) {
    fail("PCD file {}: {} FIELDS, more than the {} a point may have", origin, names.size(),
         kPcdMaxFields);
  }
  for (const char* key : {"SIZE", "TYPE", "COUNT"}) {
    if (keys.count(key) != 0 && keys[key].size() != names.size()) {
      fail("PCD file {}: header has {} FIELDS but {} {} entries", origin, names.size(),
           keys[key].size(), key);
    }
  }
  std::uint64_t step = 0;
  for (std::size_t f = 0; f < names.size(); ++f) {
    PcdField field;
    field.name = std::string(names[f]);
    field.size = static_cast<std::uint32_t>(number(origin, "SIZE", keys["SIZE"][f], 8));
    const std::string_view type = keys["TYPE"][f];
    if (type.size() != 1 || (type[0] != 'I' && type[0] != 'U' && type[0] != 'F')) {
      fail("PCD file {}: TYPE '{}' of field '{}' is not I, U or F", origin, printable(type),
           field.name);
    }
    field.type = type[0];
    const bool integer_size =
        field.size == 1 || field.size == 2 || field.size == 4 || field.size == 8;
    const bool float_size = field.size == 4 || field.size == 8;
    if (field.type == 'F' ? !float_size : !integer_size) {
      fail("PCD file {}: field '{}' of TYPE {} has SIZE {} (expected {})", origin, field.name,
           field.type, field.size, field.type == 'F' ? "4 or 8" : "1, 2, 4 or 8");
    }
    if (keys.count("COUNT") != 0) {
      field.count =
          static_cast<std::uint32_t>(number(origin, "COUNT", keys["COUNT"][f], kPcdMaxCount));
      if (field.count == 0) fail("PCD file {}: COUNT of field '{}' is 0", origin, field.name);
    }
    field.offset = static_cast<std::size_t>(step);
    step += static_cast<std::uint64_t>(field.size) * field.count;  // <= 256 * 8 * 2^16
    header.values_per_point += field.count;
    header.fields.push_back(std::move(field));
  }
  header.point_step = static_cast<std::size_t>(step);

  const std::uint64_t max_count = ~std::uint64_t{0};
  header.width = number(origin, "WIDTH", keys["WIDTH"][0], max_count);
  header.height = number(origin, "HEIGHT", keys["HEIGHT"][0], max_count);
  header.points = number(origin, "POINTS", keys["POINTS"][0], max_count);
  const auto grid = checked_multiply(header.width, header.height);
  if (!grid || *grid != header.points) {
    fail("PCD file {}: WIDTH {} x HEIGHT {} does not equal POINTS {}", origin, header.width,
         header.height, header.points);
  }
  if (keys.count("VIEWPOINT") != 0 && keys["VIEWPOINT"].size() != 7) {
    fail("PCD file {}: VIEWPOINT has {} values, expected 7 (tx ty tz qw qx qy qz)", origin,
         keys["VIEWPOINT"].size());
  }

  const std::string_view data = keys["DATA"][0];
  const std::uint64_t body = file.size() - header.data_offset;
  const auto announced = checked_multiply(header.points, header.point_step);
  if (data == "ascii") {
    header.data = PcdData::kAscii;
    // Every number takes at least two bytes (a digit and a separator): a bound on POINTS
    // before the reader reserves memory for them.
    const auto numbers = checked_multiply(header.points, header.values_per_point);
    if (!numbers || *numbers > body / 2 + 1) {
      fail(
          "PCD file {} is truncated: its header announces {} points of {} numbers, more than "
          "the {} bytes of ascii data after the header can hold",
          origin, header.points, header.values_per_point, body);
    }
  } else if (data == "binary") {
    header.data = PcdData::kBinary;
    if (!announced || *announced > body) {
      fail(
          "PCD file {} is truncated: {} bytes, but its header announces {} points of {} bytes "
          "after a {}-byte header",
          origin, file.size(), header.points, header.point_step, header.data_offset);
    }
  } else if (data == "binary_compressed") {
    header.data = PcdData::kBinaryCompressed;
    if (!announced || *announced > body * kLzfMaxExpansion) {
      fail(
          "PCD file {}: its header announces {} points of {} bytes, more than the {} compressed "
          "bytes after the header can hold",
          origin, header.points, header.point_step, body);
    }
  } else {
    fail("PCD file {}: DATA '{}' is not ascii, binary or binary_compressed", origin,
         printable(data));
  }
  return header;
}

}  // namespace lidarpr::data
