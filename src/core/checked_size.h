#pragma once
/// \file
/// Sizes and counts read from untrusted files: strict parsing and arithmetic that reports
/// overflow instead of wrapping, so a hostile header cannot make a reader allocate a
/// wrapped-around (or astronomically large) buffer.

#include <charconv>
#include <cstdint>
#include <optional>
#include <string_view>

namespace lidarpr {

/// Parses a decimal unsigned integer: digits only (no sign, no spaces, no exponent), no
/// more than fits in 64 bits. std::nullopt for anything else ("-1", "1e3", "", "12x").
inline std::optional<std::uint64_t> parse_unsigned(std::string_view text) {
  if (text.empty()) return std::nullopt;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

/// a * b, or std::nullopt when it does not fit in 64 bits.
inline std::optional<std::uint64_t> checked_multiply(std::uint64_t a, std::uint64_t b) {
  std::uint64_t product = 0;
  if (__builtin_mul_overflow(a, b, &product)) return std::nullopt;
  return product;
}

/// a + b, or std::nullopt when it does not fit in 64 bits.
inline std::optional<std::uint64_t> checked_add(std::uint64_t a, std::uint64_t b) {
  std::uint64_t sum = 0;
  if (__builtin_add_overflow(a, b, &sum)) return std::nullopt;
  return sum;
}

}  // namespace lidarpr
