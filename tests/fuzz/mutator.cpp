#include "fuzz/mutator.h"

#include <cstdint>
#include <cstring>

namespace lidarpr::fuzz {
namespace {

constexpr std::uint8_t kInterestingBytes[] = {0x00, 0x01, 0x7f, 0x80, 0xff, '0', '9',
                                              '-',  ' ',  '\n', '[',  '{',  '#', '.'};
constexpr std::uint64_t kInterestingWords[] = {0,
                                               1,
                                               0x7f,
                                               0xff,
                                               0xffff,
                                               0x7fffffff,
                                               0x80000000,
                                               0xffffffff,
                                               0x100000000ull,
                                               0x4000000000000000ull,
                                               0x7fffffffffffffffull,
                                               0xffffffffffffffffull};
const char* const kHostileNumbers[] = {"-1",
                                       "0",
                                       "4294967296",
                                       "18446744073709551616",
                                       "99999999999999999999999",
                                       "2305843009213693952",
                                       "1e400",
                                       "-1e400",
                                       "nan",
                                       ".inf",
                                       "1073741824",
                                       "65536"};

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

void replace_number(std::string& s, Rng& rng) {
  std::vector<std::size_t> starts;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (is_digit(s[i]) && (i == 0 || !is_digit(s[i - 1]))) starts.push_back(i);
  }
  if (starts.empty()) return;
  const std::size_t start = starts[rng.uniform_index(starts.size())];
  std::size_t end = start;
  while (end < s.size() && (is_digit(s[end]) || s[end] == '.' || s[end] == 'e')) ++end;
  const char* replacement = kHostileNumbers[rng.uniform_index(std::size(kHostileNumbers))];
  s.replace(start, end - start, replacement);
}

void mutate_once(std::string& s, const std::vector<std::string>& pool, bool text, Rng& rng) {
  const std::size_t kinds = text ? 10 : 8;
  const std::size_t kind = rng.uniform_index(kinds);
  const auto position = [&](std::size_t extra = 0) {
    return s.empty() ? 0 : static_cast<std::size_t>(rng.uniform_index(s.size() + extra));
  };
  switch (kind) {
    case 0:  // flip a bit
      if (!s.empty()) s[position()] ^= static_cast<char>(1u << rng.uniform_index(8));
      break;
    case 1:  // an interesting byte
      if (!s.empty()) {
        s[position()] =
            static_cast<char>(kInterestingBytes[rng.uniform_index(std::size(kInterestingBytes))]);
      }
      break;
    case 2: {  // delete a range
      if (s.empty()) break;
      const std::size_t at = position();
      s.erase(at, 1 + rng.uniform_index(16));
      break;
    }
    case 3: {  // insert random bytes
      const std::size_t at = position(1);
      std::string bytes(1 + rng.uniform_index(8), '\0');
      for (auto& c : bytes) c = static_cast<char>(rng.uniform_index(256));
      s.insert(at, bytes);
      break;
    }
    case 4: {  // duplicate a range
      if (s.empty()) break;
      const std::size_t at = position();
      const std::string piece = s.substr(at, 1 + rng.uniform_index(64));
      s.insert(position(1), piece);
      break;
    }
    case 5:  // truncate
      s.resize(position(1));
      break;
    case 6: {  // an interesting integer over 4 or 8 bytes
      if (s.size() < 8) break;
      const std::uint64_t word = kInterestingWords[rng.uniform_index(std::size(kInterestingWords))];
      const std::size_t width = rng.bernoulli(0.5) ? 4 : 8;
      std::memcpy(&s[rng.uniform_index(s.size() - width + 1)], &word, width);
      break;
    }
    case 7: {  // splice: this input's head, another's tail
      if (pool.empty()) break;
      const std::string& other = pool[rng.uniform_index(pool.size())];
      const std::size_t cut = position(1);
      const std::size_t from = other.empty() ? 0 : rng.uniform_index(other.size() + 1);
      s = s.substr(0, cut) + other.substr(from);
      break;
    }
    case 8:  // text: a hostile number
      replace_number(s, rng);
      break;
    case 9: {  // text: many nested brackets or aliases
      const char* pieces[] = {"[", "{", "&a ", "*a ", "\n  ", ": "};
      const std::string piece = pieces[rng.uniform_index(std::size(pieces))];
      std::string run;
      for (std::size_t k = 0, n = 1 + rng.uniform_index(200); k < n; ++k) run += piece;
      s.insert(position(1), run);
      break;
    }
  }
}

}  // namespace

std::string mutate(const std::string& input, const std::vector<std::string>& pool, bool text,
                   Rng& rng) {
  std::string out = input;
  for (std::size_t k = 0, n = 1 + rng.uniform_index(4); k < n; ++k)
    mutate_once(out, pool, text, rng);
  // Inputs stay small: the harness looks for crashes and runaway allocations, not for
  // the cost of reading large files.
  if (out.size() > (1u << 20)) out.resize(1u << 20);
  return out;
}

}  // namespace lidarpr::fuzz
