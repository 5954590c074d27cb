/// \file
/// \brief Internal: a small deterministic PRNG (SplitMix64) for RANSAC sampling; seeded, never from time.
#pragma once

#include <cstdint>

namespace substation_perception
{
namespace core
{
namespace detail
{
/// SplitMix64: passes BigCrush, one multiply-xorshift per draw, trivially reproducible from a seed.
class FastRandom
{
public:
  explicit FastRandom(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next()
  {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform integer in [0, n) (multiply-shift; the bias is below 2^-32 for the n used here).
  int below(int n) { return static_cast<int>(((next() >> 32) * static_cast<std::uint64_t>(n)) >> 32); }
  /// Uniform double in [0, 1).
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }

private:
  std::uint64_t state_;
};

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
