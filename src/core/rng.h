#pragma once
/// \file
/// Seeded randomness. One `seed` in the config seeds everything: each consumer derives its
/// own stream by name (`Rng(seed).derive("sim.world")`), so adding a random draw in one
/// module never shifts the numbers another module sees. Distributions are implemented
/// here rather than taken from <random>, whose algorithms differ between standard
/// libraries, so a seed gives the same run with any compiler.

#include <cstdint>
#include <string_view>
#include <vector>

namespace lidarpr {

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  /// An independent generator for the named stream; same (seed, name) -> same stream.
  Rng derive(std::string_view stream) const;
  /// An independent generator for the index-th item (e.g. per frame, per thread).
  Rng derive(std::uint64_t index) const;

  std::uint64_t seed() const { return seed_; }

  /// Raw 64 random bits (xoshiro256**).
  std::uint64_t next_u64();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [low, high).
  double uniform(double low, double high);
  /// Uniform integer in [0, n); n > 0. Unbiased (Lemire's method).
  std::uint64_t uniform_index(std::uint64_t n);
  /// Standard normal (Marsaglia polar method).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  bool bernoulli(double p) { return uniform() < p; }

  /// Fisher-Yates shuffle.
  template <typename T>
  void shuffle(std::vector<T>& items) {
    for (std::size_t i = items.size(); i > 1; --i) {
      std::size_t j = uniform_index(i);
      std::swap(items[i - 1], items[j]);
    }
  }

  /// The full generator state, for checkpoints; restore with set_state.
  std::vector<std::uint64_t> state() const;
  void set_state(const std::vector<std::uint64_t>& state);

 private:
  std::uint64_t seed_;
  std::uint64_t s_[4];
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

/// Mixes a 64-bit value (splitmix64 finaliser); used to derive seeds.
std::uint64_t mix64(std::uint64_t value);

/// The top 53 bits of `bits` as a double in [0, 1): how Rng::uniform maps its draws, for
/// values that follow from a hash instead of a stream.
inline double unit_interval(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

}  // namespace lidarpr
