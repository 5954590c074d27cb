/// \file
/// \brief BoxDepthEstimator's two passes over packed 16-byte points, eight samples at a time with AVX2
/// (box_depth_avx2.cpp, chosen at run time); box_depth.cpp does the rest of each row. Internal header.
#pragma once

#include <cstddef>
#include <cstdint>

namespace substation_perception
{
namespace core
{
namespace box_depth_avx2
{
/// \brief Compiled in (GCC on x86-64, without SP_BOX_DEPTH_NO_SIMD / SP_BOX_DEPTH_NO_AVX2) and the CPU has AVX2.
bool available();

/// \brief The first pass for samples [0, 8 * floor(nu / 8)) of a row of packed points p (x, y, z at 0, 4, 8 of
/// 16 bytes): r[j] = the range, NaN where it is not finite or (label_bytes 1 or 2) label_row[u0 + j] != id.
/// Prefetches `ahead` bytes on. Returns the number of samples done; *valid += how many of them are valid.
int ranges(const std::uint8_t* p, const std::uint8_t* label_row, int label_bytes, std::uint16_t id, int u0, int nu,
           float* r, std::ptrdiff_t ahead, int* valid);

/// \brief The layer pass for samples [0, 8 * floor(nu / 8)): for lo <= r[j] <= hi, adds x - ref[0], y - ref[1],
/// z - ref[2], r - ref[3] and its square to sums[0..4] and counts them in *count; with fine (four copies of
/// fine_bins + 1 counters, the first of each the dump), ++fine[c * (fine_bins + 1) + 1 + min(fine_bins - 1,
/// (r - lo) * fine_scale)]. Returns the number of samples done.
int layer(const std::uint8_t* p, const float* r, int nu, float lo, float hi, const float* ref, double* sums, int* count,
          std::uint32_t* fine, int fine_bins, float fine_scale, std::ptrdiff_t ahead, std::ptrdiff_t r_ahead);
}  // namespace box_depth_avx2
}  // namespace core
}  // namespace substation_perception
