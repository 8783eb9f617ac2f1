#include "core/rng.h"

#include <cmath>
#include <cstring>

#include "core/checksum.h"
#include "core/error.h"

namespace lidarpr {
namespace {

std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

}  // namespace

std::uint64_t mix64(std::uint64_t value) {
  value += 0x9e3779b97f4a7c15ULL;
  value = (value ^ (value >> 30)) * 0xbf58476d1ce4e5b9ULL;
  value = (value ^ (value >> 27)) * 0x94d049bb133111ebULL;
  return value ^ (value >> 31);
}

Rng::Rng(std::uint64_t seed) : seed_(seed) {
  // splitmix64 expands the seed into the xoshiro state, as its authors recommend.
  for (std::uint64_t i = 0; i < 4; ++i) s_[i] = mix64(seed + i * 0x9e3779b97f4a7c15ULL);
}

Rng Rng::derive(std::string_view stream) const {
  return Rng(mix64(seed_ ^ checksum64(stream.data(), stream.size(), 0x6c696461727072ULL)));
}

Rng Rng::derive(std::uint64_t index) const {
  return Rng(mix64(seed_ ^ mix64(index + 1)));
}

std::uint64_t Rng::next_u64() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() {
  return unit_interval(next_u64());
}

double Rng::uniform(double low, double high) {
  return low + (high - low) * uniform();
}

std::uint64_t Rng::uniform_index(std::uint64_t n) {
  if (n == 0) throw InternalError("Rng::uniform_index(0)");
  unsigned __int128 m = static_cast<unsigned __int128>(next_u64()) * n;
  auto low = static_cast<std::uint64_t>(m);
  if (low < n) {
    const std::uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(next_u64()) * n;
      low = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

double Rng::normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  double u, v, s;
  do {
    u = uniform(-1.0, 1.0);
    v = uniform(-1.0, 1.0);
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_normal_ = v * factor;
  has_spare_normal_ = true;
  return u * factor;
}

std::vector<std::uint64_t> Rng::state() const {
  std::uint64_t spare_bits;
  std::memcpy(&spare_bits, &spare_normal_, sizeof spare_bits);
  return {seed_, s_[0], s_[1], s_[2], s_[3], has_spare_normal_ ? 1u : 0u, spare_bits};
}

void Rng::set_state(const std::vector<std::uint64_t>& state) {
  if (state.size() != 7) fail("random generator state has {} words, expected 7", state.size());
  seed_ = state[0];
  for (int i = 0; i < 4; ++i) s_[i] = state[static_cast<std::size_t>(i) + 1];
  has_spare_normal_ = state[5] != 0;
  std::memcpy(&spare_normal_, &state[6], sizeof spare_normal_);
}

}  // namespace lidarpr
