/// \file
/// \brief BoxDepthEstimator's passes eight samples at a time (box_depth_avx2.h). The same operations per sample
/// as the SSE2 code of box_depth.cpp (no FMA: the ranges are identical to the bit) in half the instructions:
/// the robust method takes 0.85-0.90x its time with SSE2 alone (doc/box_depth.md). The functions alone are compiled
/// for AVX2 (target attribute), so the library still runs on any x86-64; available() checks the CPU.
#include "box_depth_avx2.h"

#include <limits>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(SP_BOX_DEPTH_NO_SIMD) && \
    !defined(SP_BOX_DEPTH_NO_AVX2)
#define SP_BOX_DEPTH_HAVE_AVX2 1
#include <immintrin.h>
#define SP_AVX2 __attribute__((target("avx2")))
#else
#define SP_BOX_DEPTH_HAVE_AVX2 0
#endif

namespace substation_perception
{
namespace core
{
namespace box_depth_avx2
{
#if SP_BOX_DEPTH_HAVE_AVX2
namespace
{
/// x, y, z of eight consecutive packed points (points 0-3 in the low 128 bits, 4-7 in the high ones).
SP_AVX2 inline void load8(const std::uint8_t* q, __m256* x, __m256* y, __m256* z)
{
  const float* f = reinterpret_cast<const float*>(q);
  const __m256 a0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f)), _mm_loadu_ps(f + 16), 1);
  const __m256 a1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 4)), _mm_loadu_ps(f + 20), 1);
  const __m256 a2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 8)), _mm_loadu_ps(f + 24), 1);
  const __m256 a3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 12)), _mm_loadu_ps(f + 28), 1);
  const __m256 t0 = _mm256_unpacklo_ps(a0, a1);  // x0 x1 y0 y1 | x4 x5 y4 y5
  const __m256 t1 = _mm256_unpacklo_ps(a2, a3);  // x2 x3 y2 y3 | x6 x7 y6 y7
  const __m256 t2 = _mm256_unpackhi_ps(a0, a1);  // z0 z1 w0 w1 | ...
  const __m256 t3 = _mm256_unpackhi_ps(a2, a3);
  *x = _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(1, 0, 1, 0));
  *y = _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(3, 2, 3, 2));
  *z = _mm256_shuffle_ps(t2, t3, _MM_SHUFFLE(1, 0, 1, 0));
}

/// All ones in the 32-bit lanes whose label (8 of them at u) is id.
template <int kLabelBytes>
SP_AVX2 inline __m256 labelMask8(const std::uint8_t* label_row, int u, std::uint16_t id)
{
  if (kLabelBytes == 1)
  {
    const __m128i eq = _mm_cmpeq_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(label_row + u)),
                                      _mm_set1_epi8(static_cast<char>(id)));
    return _mm256_castsi256_ps(_mm256_cvtepi8_epi32(eq));  // -1 stays all ones
  }
  const __m128i eq = _mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(label_row + 2 * u)),
                                     _mm_set1_epi16(static_cast<short>(id)));
  return _mm256_castsi256_ps(_mm256_cvtepi16_epi32(eq));
}

/// acc += the eight floats of v, in double.
SP_AVX2 inline void flush(__m256d* acc, __m256 v)
{
  *acc = _mm256_add_pd(
      *acc, _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(v)), _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1))));
}

SP_AVX2 inline double hsum(__m256d v)
{
  alignas(32) double t[4];
  _mm256_store_pd(t, v);
  return (t[0] + t[1]) + (t[2] + t[3]);
}

SP_AVX2 inline int hsum(__m256i v)
{
  alignas(32) std::int32_t t[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(t), v);
  return t[0] + t[1] + t[2] + t[3] + t[4] + t[5] + t[6] + t[7];
}

template <int kLabelBytes>
SP_AVX2 int rangesOf(const std::uint8_t* p, const std::uint8_t* label_row, std::uint16_t id, int u0, int nu, float* r,
                     std::ptrdiff_t ahead, int* valid)
{
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  const __m256 ones = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
  __m256i invalid = _mm256_setzero_si256();  // per lane
  int j = 0;
  for (; j + 8 <= nu; j += 8)
  {
    const std::uint8_t* q = p + 16 * j;
    _mm_prefetch(reinterpret_cast<const char*>(q + ahead), _MM_HINT_T0);
    _mm_prefetch(reinterpret_cast<const char*>(q + 64 + ahead), _MM_HINT_T0);
    __m256 x, y, z;
    load8(q, &x, &y, &z);
    const __m256 rr = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
    __m256 bad = _mm256_cmp_ps(rr, inf, _CMP_NLT_UQ);                             // NaN or +Inf (all ones, a NaN)
    bad = _mm256_or_ps(bad, _mm256_cmp_ps(z, _mm256_setzero_ps(), _CMP_NGT_UQ));  // z <= 0: 0,0,0 is no return
    if (kLabelBytes != 0) bad = _mm256_or_ps(bad, _mm256_xor_ps(labelMask8<kLabelBytes>(label_row, u0 + j, id), ones));
    _mm256_storeu_ps(r + j, _mm256_or_ps(_mm256_sqrt_ps(rr), bad));
    invalid = _mm256_sub_epi32(invalid, _mm256_castps_si256(bad));
  }
  *valid += j - hsum(invalid);
  return j;
}

template <bool kFine>
SP_AVX2 int layerOf(const std::uint8_t* p, const float* r, int nu, float lo, float hi, const float* ref, double* sums,
                    int* count, std::uint32_t* fine, int fine_bins, float fine_scale, std::ptrdiff_t ahead,
                    std::ptrdiff_t r_ahead)
{
  constexpr int kBlock = 64;  // samples per float block: 8 per lane, as the SSE2 code
  const std::size_t stride = static_cast<std::size_t>(fine_bins) + 1;
  const __m256 lo8 = _mm256_set1_ps(lo), hi8 = _mm256_set1_ps(hi), fs8 = _mm256_set1_ps(fine_scale);
  const __m256 fmax8 = _mm256_set1_ps(static_cast<float>(fine_bins - 1));
  const __m256 x08 = _mm256_set1_ps(ref[0]), y08 = _mm256_set1_ps(ref[1]), z08 = _mm256_set1_ps(ref[2]),
               r08 = _mm256_set1_ps(ref[3]);
  // The fine histogram's indices (copy offset included) of up to kBlock samples, then their increments: the
  // compiler otherwise moves each index out of the vector register lane by lane, which costs more.
  alignas(32) std::uint32_t idx[kBlock];
  const int st = static_cast<int>(stride);
  const __m256i copy8 = _mm256_setr_epi32(0, st, 2 * st, 3 * st, 0, st, 2 * st, 3 * st);  // copy = lane % 4
  __m256d dx = _mm256_setzero_pd(), dy = dx, dz = dx, dr = dx, drr = dx;
  __m256i cnt = _mm256_setzero_si256();
  const int end8 = nu & ~7;
  int j = 0;
  while (j < end8)
  {
    const int end = end8 < j + kBlock ? end8 : j + kBlock;
    __m256 ax = _mm256_setzero_ps(), ay = ax, az = ax, ar = ax, arr = ax;
    int m = 0;  // indices in idx
    for (; j < end; j += 8)
    {
      const std::uint8_t* q = p + 16 * j;
      _mm_prefetch(reinterpret_cast<const char*>(q + ahead), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(q + 64 + ahead), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(r + j + r_ahead), _MM_HINT_T0);
      const __m256 rv = _mm256_loadu_ps(r + j);
      const __m256 in = _mm256_and_ps(_mm256_cmp_ps(rv, lo8, _CMP_GE_OQ), _mm256_cmp_ps(rv, hi8, _CMP_LE_OQ));
      if (_mm256_movemask_ps(in) == 0) continue;
      const __m256i ini = _mm256_castps_si256(in);
      if (kFine)
      {
        // As binRow: + 1 inside (minus the all-ones mask), 0 (the dump) outside.
        const __m256 t = _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(rv, lo8), fs8), fmax8);
        const __m256i bin = _mm256_sub_epi32(_mm256_and_si256(_mm256_cvttps_epi32(t), ini), ini);
        _mm256_store_si256(reinterpret_cast<__m256i*>(idx + m), _mm256_add_epi32(bin, copy8));
        m += 8;
      }
      __m256 x, y, z;
      load8(q, &x, &y, &z);
      ax = _mm256_add_ps(ax, _mm256_and_ps(in, _mm256_sub_ps(x, x08)));
      ay = _mm256_add_ps(ay, _mm256_and_ps(in, _mm256_sub_ps(y, y08)));
      az = _mm256_add_ps(az, _mm256_and_ps(in, _mm256_sub_ps(z, z08)));
      const __m256 d = _mm256_and_ps(in, _mm256_sub_ps(rv, r08));
      ar = _mm256_add_ps(ar, d);
      arr = _mm256_add_ps(arr, _mm256_mul_ps(d, d));
      cnt = _mm256_sub_epi32(cnt, ini);
    }
    for (int k = 0; k < m; k += 4)
    {
      ++fine[idx[k]];
      ++fine[idx[k + 1]];
      ++fine[idx[k + 2]];
      ++fine[idx[k + 3]];
    }
    flush(&dx, ax);
    flush(&dy, ay);
    flush(&dz, az);
    flush(&dr, ar);
    flush(&drr, arr);
  }
  sums[0] += hsum(dx);
  sums[1] += hsum(dy);
  sums[2] += hsum(dz);
  sums[3] += hsum(dr);
  sums[4] += hsum(drr);
  *count += hsum(cnt);
  return j;
}
}  // namespace

bool available()
{
  static const bool has = []
  {
    __builtin_cpu_init();  // needed where this runs before main (a static initialiser)
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}

int ranges(const std::uint8_t* p, const std::uint8_t* label_row, int label_bytes, std::uint16_t id, int u0, int nu,
           float* r, std::ptrdiff_t ahead, int* valid)
{
  if (label_bytes == 1) return rangesOf<1>(p, label_row, id, u0, nu, r, ahead, valid);
  if (label_bytes == 2) return rangesOf<2>(p, label_row, id, u0, nu, r, ahead, valid);
  return rangesOf<0>(p, label_row, id, u0, nu, r, ahead, valid);
}

int layer(const std::uint8_t* p, const float* r, int nu, float lo, float hi, const float* ref, double* sums, int* count,
          std::uint32_t* fine, int fine_bins, float fine_scale, std::ptrdiff_t ahead, std::ptrdiff_t r_ahead)
{
  if (fine != nullptr)
    return layerOf<true>(p, r, nu, lo, hi, ref, sums, count, fine, fine_bins, fine_scale, ahead, r_ahead);
  return layerOf<false>(p, r, nu, lo, hi, ref, sums, count, fine, fine_bins, fine_scale, ahead, r_ahead);
}

#else  // not compiled in: never available, never called

bool available()
{
  return false;
}

int ranges(const std::uint8_t*, const std::uint8_t*, int, std::uint16_t, int, int, float*, std::ptrdiff_t, int*)
{
  return 0;
}

int layer(const std::uint8_t*, const float*, int, float, float, const float*, double*, int*, std::uint32_t*, int, float,
          std::ptrdiff_t, std::ptrdiff_t)
{
  return 0;
}
#endif
}  // namespace box_depth_avx2
}  // namespace core
}  // namespace substation_perception
