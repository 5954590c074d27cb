/// \file
/// \brief Counter-based random numbers for the simulator (private to the core).
///
/// Every random draw is a pure function of (seed, frame, stream, index), so a frame renders the same
/// bytes on every run and platform, whatever order pixels are visited in. std:: distributions are not
/// used because their output is implementation-defined.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace sim_random
{
/// \brief The splitmix64 finaliser: a bijective 64-bit mix with good avalanche.
inline std::uint64_t mix64(std::uint64_t z)
{
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// \brief Key of one frame's random stream; `stream` separates independent uses (noise, segmentation...).
inline std::uint64_t frameKey(std::uint64_t seed, std::uint64_t frame, std::uint64_t stream)
{
  return mix64(mix64(mix64(seed) ^ stream) ^ frame);
}

/// \brief A short sequence of draws for one counter (a pixel, a detection) under a frame key.
class CounterRng
{
public:
  CounterRng(std::uint64_t key, std::uint64_t counter) : state_(mix64(key ^ (counter * 0xD1B54A32D192ED03ULL))) {}

  std::uint64_t next()
  {
    state_ += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// \brief Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

private:
  std::uint64_t state_;
};

/// \brief The standard normal quantile function (Acklam's rational approximation, relative error < 1.2e-9).
inline double normalQuantile(double p)
{
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  if (p < 0.02425)
  {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - 0.02425) return -normalQuantile(1.0 - p);
  const double q = p - 0.5;
  const double r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

/// \brief Standard normal samples by table: entry k is the normal quantile at (k + 0.5) / 65536.
///
/// Indexed by 16 random bits it draws from a 65536-point discretisation of N(0, 1) (tails cut at
/// 4.2 sigma, rescaled to unit variance): one load per sample instead of a log and a sine, which is what
/// lets the renderer draw a normal for every pixel of every frame.
class NormalTable
{
public:
  static const NormalTable& instance()
  {
    static const NormalTable table;
    return table;
  }
  float operator()(std::uint64_t bits) const { return values_[bits & 0xFFFFu]; }
  /// \brief The 65536 values, for loops that index them directly.
  const float* data() const { return values_.data(); }

private:
  NormalTable() : values_(65536)
  {
    double sum_sq = 0.0;
    for (int k = 0; k < 65536; ++k)
    {
      const double z = normalQuantile((k + 0.5) / 65536.0);
      values_[static_cast<std::size_t>(k)] = static_cast<float>(z);
      sum_sq += z * z;
    }
    const double scale = 1.0 / std::sqrt(sum_sq / 65536.0);  // symmetric, so the mean is already 0
    for (float& v : values_) v = static_cast<float>(v * scale);
  }
  std::vector<float> values_;
};

}  // namespace sim_random
}  // namespace core
}  // namespace substation_perception
