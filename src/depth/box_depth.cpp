/// \file
/// \brief BoxDepthEstimator: the paper's nearest-fraction estimate and the robust depth-mode estimate,
/// reading the organized cloud in place (doc/box_depth.md).
#include "substation_perception/depth/box_depth.h"

#include "box_depth_avx2.h"

#include "substation_perception/common/config_error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

// SP_BOX_DEPTH_NO_SIMD: the scalar code everywhere (to test it on x86).
#if defined(__SSE2__) && !defined(SP_BOX_DEPTH_NO_SIMD)
#define SP_BOX_DEPTH_SSE2 1
#include <emmintrin.h>
#else
#define SP_BOX_DEPTH_SSE2 0
#endif

namespace substation_perception
{
namespace core
{
namespace
{
constexpr int kBins = 1024;  ///< robust: range bins at most (20.5 m at the default 2 cm)

/// Pixel rectangle [u0, u1) x [v0, v1).
struct Rect
{
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
};

/// The central `rate` of a rectangle (at least one pixel each way).
Rect central(const Rect& r, double rate)
{
  Rect c;
  const int w = std::max(1, static_cast<int>(std::lround(rate * r.width())));
  const int h = std::max(1, static_cast<int>(std::lround(rate * r.height())));
  c.u0 = r.u0 + (r.width() - w) / 2;
  c.v0 = r.v0 + (r.height() - h) / 2;
  c.u1 = c.u0 + w;
  c.v1 = c.v0 + h;
  return c;
}

constexpr int kFine = 1024;          ///< robust, box only: bins of the histogram of the layer that gives the median
constexpr int kMaskSubBins = 2048;   ///< robust with a mask: sub-bins of the range histogram in all (the median)
constexpr int kMinMedianBins = 256;  ///< robust with a mask: a layer of fewer sub-bins gets a fine histogram
/// Rows of the box between a point being read and the software prefetch of the same column: a box row is a
/// short stream of its own (a few KB, then a jump of row_step), which the hardware prefetchers pick up late.
constexpr int kPrefetchRows = 1;
constexpr int kSelect = 4096;  ///< paper: bins of the histogram that finds the k-th nearest range

/// x, y, z are float32 at offsets 0, 4, 8 of a 16-byte point (PointCloud2 of the RealSense driver, the
/// simulated camera): read with fixed offsets, which the compiler vectorises.
bool packedXyz16(const CloudView& c)
{
  return c.point_step == 16 && c.x_offset == 0 && c.y_offset == 4 && c.z_offset == 8;
}

inline float loadFloat(const std::uint8_t* p)
{
  float f;
  std::memcpy(&f, p, sizeof(float));
  return f;
}

inline std::uint16_t labelAt(const std::uint8_t* row, int bytes_per_pixel, int u)
{
  if (bytes_per_pixel == 1) return row[u];
  std::uint16_t l;
  std::memcpy(&l, row + 2 * u, 2);
  return l;
}

#if SP_BOX_DEPTH_SSE2
/// x, y, z of four consecutive packed 16-byte points.
inline void load4(const std::uint8_t* q, __m128* x, __m128* y, __m128* z)
{
  __m128 p0 = _mm_loadu_ps(reinterpret_cast<const float*>(q));
  __m128 p1 = _mm_loadu_ps(reinterpret_cast<const float*>(q + 16));
  __m128 p2 = _mm_loadu_ps(reinterpret_cast<const float*>(q + 32));
  __m128 p3 = _mm_loadu_ps(reinterpret_cast<const float*>(q + 48));
  _MM_TRANSPOSE4_PS(p0, p1, p2, p3);
  *x = p0;
  *y = p1;
  *z = p2;
}

/// All ones in the 32-bit lanes whose label (4 of them at u) is id.
template <int kLabelBytes>
inline __m128 labelMask4(const std::uint8_t* label_row, int u, std::uint16_t id)
{
  if (kLabelBytes == 1)
  {
    std::int32_t four;
    std::memcpy(&four, label_row + u, 4);
    const __m128i eq = _mm_cmpeq_epi8(_mm_cvtsi32_si128(four), _mm_set1_epi8(static_cast<char>(id)));
    const __m128i wide = _mm_unpacklo_epi8(eq, eq);
    return _mm_castsi128_ps(_mm_unpacklo_epi16(wide, wide));
  }
  const __m128i eq = _mm_cmpeq_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(label_row + 2 * u)),
                                     _mm_set1_epi16(static_cast<short>(id)));
  return _mm_castsi128_ps(_mm_unpacklo_epi16(eq, eq));
}
#endif

/// A depth image's rows: the range of pixel (u, v) at depth z is z * sqrt(1 + ((u - cx) / fx)^2 + ((v - cy) / fy)^2),
/// and x, y follow from z and the pixel; the image's row of `row` is (row - data) / row_step.
struct DepthRow
{
  const CloudView& c;
  int v;
  float inv_fx, bb;
  DepthRow(const CloudView& cloud, const std::uint8_t* row)
    : c(cloud),
      v(static_cast<int>((row - cloud.data) / cloud.row_step)),
      inv_fx(1.0f / cloud.fx),
      bb(1.0f + ((static_cast<float>(v) - cloud.cy) / cloud.fy) * ((static_cast<float>(v) - cloud.cy) / cloud.fy))
  {
  }
  float depth(const std::uint8_t* row, int u) const
  {
    return c.depthFromBytes(row + static_cast<std::size_t>(u) * c.point_step);
  }
  float range(float z, int u) const
  {
    const float a = (static_cast<float>(u) - c.cx) * inv_fx;
    return z * std::sqrt(a * a + bb);
  }
};

template <int kLabelBytes>
int rangesRowDepth(const CloudView& c, const std::uint8_t* row, const std::uint8_t* label_row, std::uint16_t id, int u0,
                   int nu, int ds, float* r)
{
  const DepthRow d(c, row);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int n = 0;
  int j = 0;
#if SP_BOX_DEPTH_SSE2
  // 16UC1, every pixel: eight depths a load (16 bytes, where the cloud needs 128), ranges four at a time.
  if (c.encoding == CloudView::Encoding::depth_u16 && ds == 1 && (kLabelBytes != 1 || id < 256))
  {
    const __m128 scale = _mm_set1_ps(c.depth_scale), cx = _mm_set1_ps(c.cx), inv_fx = _mm_set1_ps(d.inv_fx),
                 bb = _mm_set1_ps(d.bb), ones = _mm_castsi128_ps(_mm_set1_epi32(-1)), zero = _mm_setzero_ps();
    const __m128 lane = _mm_set_ps(3.0f, 2.0f, 1.0f, 0.0f);
    const __m128i zeros = _mm_setzero_si128();
    __m128i invalid = _mm_setzero_si128();
    const std::uint8_t* p = row + 2 * static_cast<std::size_t>(u0);
    for (; j + 8 <= nu; j += 8)
    {
      const __m128i raw = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 2 * j));
      for (int half = 0; half < 2; ++half)
      {
        const __m128i wide = half == 0 ? _mm_unpacklo_epi16(raw, zeros) : _mm_unpackhi_epi16(raw, zeros);
        const __m128 z = _mm_mul_ps(_mm_cvtepi32_ps(wide), scale);
        const __m128 u = _mm_add_ps(_mm_set1_ps(static_cast<float>(u0 + j + 4 * half)), lane);
        const __m128 a = _mm_mul_ps(_mm_sub_ps(u, cx), inv_fx);
        const __m128 r4 = _mm_mul_ps(z, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(a, a), bb)));
        __m128 bad = _mm_cmpeq_ps(z, zero);  // 0: no return
        if (kLabelBytes != 0)
          bad = _mm_or_ps(bad, _mm_xor_ps(labelMask4<kLabelBytes>(label_row, u0 + j + 4 * half, id), ones));
        _mm_storeu_ps(r + j + 4 * half, _mm_or_ps(r4, bad));
        invalid = _mm_sub_epi32(invalid, _mm_castps_si128(bad));
      }
    }
    alignas(16) std::int32_t v[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(v), invalid);
    n += j - (v[0] + v[1] + v[2] + v[3]);
  }
#else
  (void)id;
#endif
  for (; j < nu; ++j)
  {
    const int u = u0 + j * ds;
    const float z = d.depth(row, u);  // NaN where invalid
    bool ok = z == z;
    if (kLabelBytes != 0) ok = ok && labelAt(label_row, kLabelBytes, u) == id;
    r[j] = ok ? d.range(z, u) : nan;
    n += ok;
  }
  return n;
}

/// One row of samples: r[j] = the range of the point at pixel u0 + j * ds of the row, NaN where the range is
/// not finite (a coordinate is not, or the square overflows), z <= 0 (no return in realsense clouds) or (kLabelBytes 1
/// or 2) the label is not id. Returns how
/// many are valid.
template <bool kPacked, int kLabelBytes>
int rangesRow(const CloudView& c, const std::uint8_t* row, const std::uint8_t* label_row, std::uint16_t id, int u0,
              int nu, int ds, float* r, std::ptrdiff_t ahead, bool avx2)
{
  if (!kPacked && c.isDepthImage()) return rangesRowDepth<kLabelBytes>(c, row, label_row, id, u0, nu, ds, r);
  const std::size_t step = kPacked ? 16u : static_cast<std::size_t>(c.point_step) * ds;
  const std::uint8_t* p = row + static_cast<std::size_t>(u0) * (kPacked ? 16u : c.point_step);
  const int xo = kPacked ? 0 : c.x_offset, yo = kPacked ? 4 : c.y_offset, zo = kPacked ? 8 : c.z_offset;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int n = 0;
  int j = 0;
#if SP_BOX_DEPTH_SSE2
  if (kPacked && (kLabelBytes != 1 || id < 256))  // an 8-bit label never equals an id above 255
  {
    if (avx2) j = box_depth_avx2::ranges(p, label_row, kLabelBytes, id, u0, nu, r, ahead, &n);
    const int j0 = j;
    const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
    const __m128 ones = _mm_castsi128_ps(_mm_set1_epi32(-1));
    __m128i invalid = _mm_setzero_si128();  // the number of invalid samples, per lane
    for (; j + 4 <= nu; j += 4)
    {
      __m128 x, y, z;
      _mm_prefetch(reinterpret_cast<const char*>(p + 16 * j + ahead), _MM_HINT_T0);
      load4(p + 16 * j, &x, &y, &z);
      // The squared range is NaN or +Inf when a coordinate is (or is beyond 1.8e19 m): one test for all.
      const __m128 rr = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
      __m128 bad = _mm_cmpnlt_ps(rr, inf);                       // all ones (a NaN) where not valid
      bad = _mm_or_ps(bad, _mm_cmpngt_ps(z, _mm_setzero_ps()));  // z <= 0: realsense's 0, 0, 0 is no return
      if (kLabelBytes != 0) bad = _mm_or_ps(bad, _mm_xor_ps(labelMask4<kLabelBytes>(label_row, u0 + j, id), ones));
      _mm_storeu_ps(r + j, _mm_or_ps(_mm_sqrt_ps(rr), bad));
      invalid = _mm_sub_epi32(invalid, _mm_castps_si128(bad));
    }
    alignas(16) std::int32_t v[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(v), invalid);
    n += (j - j0) - (v[0] + v[1] + v[2] + v[3]);
  }
#else
  (void)ahead;
  (void)avx2;
#endif
  for (; j < nu; ++j)
  {
    const std::uint8_t* q = p + j * step;
    const float x = loadFloat(q + xo), y = loadFloat(q + yo), z = loadFloat(q + zo);
    const float rr = x * x + y * y + z * z;
    bool ok = rr < std::numeric_limits<float>::infinity() && z > 0.0f;  // 0, 0, 0 (realsense) is no return
    if (kLabelBytes != 0) ok = ok && labelAt(label_row, kLabelBytes, u0 + j * ds) == id;
    r[j] = ok ? std::sqrt(rr) : nan;
    n += ok;
  }
  return n;
}

/// Smallest and largest of the non-NaN values of r[0, n) into lo, hi.
inline void minMax(const float* r, int n, float* lo, float* hi)
{
  float a = *lo, b = *hi;
  int j = 0;
#if SP_BOX_DEPTH_SSE2
  if (n >= 8)
  {
    // Four pairs of accumulators: one pair would wait on min's latency every four samples.
    __m128 a4 = _mm_set1_ps(a), b4 = _mm_set1_ps(b), a4b = a4, b4b = b4, a4c = a4, b4c = b4, a4d = a4, b4d = b4;
    for (; j + 16 <= n; j += 16)
    {
      const __m128 v0 = _mm_loadu_ps(r + j), v1 = _mm_loadu_ps(r + j + 4), v2 = _mm_loadu_ps(r + j + 8),
                   v3 = _mm_loadu_ps(r + j + 12);
      a4 = _mm_min_ps(v0, a4);  // v < a4 ? v : a4: a NaN v is skipped
      b4 = _mm_max_ps(v0, b4);
      a4b = _mm_min_ps(v1, a4b);
      b4b = _mm_max_ps(v1, b4b);
      a4c = _mm_min_ps(v2, a4c);
      b4c = _mm_max_ps(v2, b4c);
      a4d = _mm_min_ps(v3, a4d);
      b4d = _mm_max_ps(v3, b4d);
    }
    for (; j + 4 <= n; j += 4)
    {
      const __m128 v = _mm_loadu_ps(r + j);
      a4 = _mm_min_ps(v, a4);
      b4 = _mm_max_ps(v, b4);
    }
    a4 = _mm_min_ps(_mm_min_ps(a4, a4b), _mm_min_ps(a4c, a4d));  // accumulators hold no NaN
    b4 = _mm_max_ps(_mm_max_ps(b4, b4b), _mm_max_ps(b4c, b4d));
    float av[4], bv[4];
    _mm_storeu_ps(av, a4);
    _mm_storeu_ps(bv, b4);
    for (int k = 0; k < 4; ++k)
    {
      a = av[k] < a ? av[k] : a;
      b = bv[k] > b ? bv[k] : b;
    }
  }
#endif
  for (; j < n; ++j)
  {
    a = r[j] < a ? r[j] : a;  // NaN compares false: skipped
    b = r[j] > b ? r[j] : b;
  }
  *lo = a;
  *hi = b;
}

/// Sums over the points whose range lies in [lo, hi] (NaN never does), relative to a reference point and range
/// (layerRow).
struct Sums
{
  double x = 0.0, y = 0.0, z = 0.0, r = 0.0, rr = 0.0;
  int count = 0;
};

/// The weighted range histogram of one run of samples: counts[c * stride + 1 + bin] += weight for r[j] >= a
/// (bin = min(max_bin, (r[j] - a) * scale)), counts[c * stride] (the dump) for NaN. Four interleaved copies
/// (c = 0..3) so that neighbours in the same bin do not wait on each other.
inline void binRow(const float* r, int n, float a, float scale, int max_bin, std::uint32_t weight,
                   std::uint32_t* counts, std::size_t stride)
{
  int j = 0;
#if SP_BOX_DEPTH_SSE2
  const __m128 a4 = _mm_set1_ps(a), s4 = _mm_set1_ps(scale), max4 = _mm_set1_ps(static_cast<float>(max_bin));
  const int st = static_cast<int>(stride);
  const __m128i copy4 = _mm_set_epi32(3 * st, 2 * st, st, 0);  // lane c counts into copy c
  // The indices of up to 256 samples first, then the increments: the compiler otherwise moves each index
  // from the vector register lane by lane, which costs more than a store and four loads.
  alignas(16) std::uint32_t idx[256];  // unsigned: no sign extension for the addressing
  const int end4 = n & ~3;
  while (j < end4)
  {
    const int m = std::min(end4 - j, 256);
    for (int k = 0; k < m; k += 4)
    {
      const __m128 v = _mm_loadu_ps(r + j + k);
      const __m128i in = _mm_castps_si128(_mm_cmpge_ps(v, a4));
      // (v - a) * scale >= 0 inside: the truncation of min(t, max_bin) is min(max_bin, truncation of t); + 1
      // inside (minus the all-ones mask), 0 (the dump) outside.
      const __m128 t = _mm_min_ps(_mm_mul_ps(_mm_sub_ps(v, a4), s4), max4);
      const __m128i bin = _mm_sub_epi32(_mm_and_si128(_mm_cvttps_epi32(t), in), in);
      _mm_store_si128(reinterpret_cast<__m128i*>(idx + k), _mm_add_epi32(bin, copy4));
    }
    for (int k = 0; k < m; k += 4)
    {
      counts[idx[k]] += weight;
      counts[idx[k + 1]] += weight;
      counts[idx[k + 2]] += weight;
      counts[idx[k + 3]] += weight;
    }
    j += m;
  }
#else
  (void)stride;
#endif
  for (; j < n; ++j)
  {
    const float x = r[j];
    // min in float first: (x - a) * scale of a far outlier does not fit an int.
    counts[x >= a ? 1 + static_cast<int>(std::min(static_cast<float>(max_bin), (x - a) * scale)) : 0] += weight;
  }
}

#if SP_BOX_DEPTH_SSE2
inline void flush(__m128d* acc, __m128 v)
{
  *acc = _mm_add_pd(*acc, _mm_add_pd(_mm_cvtps_pd(v), _mm_cvtps_pd(_mm_movehl_ps(v, v))));
}
inline double hsum(__m128d v)
{
  double t[2];
  _mm_storeu_pd(t, v);
  return t[0] + t[1];
}
#endif

#if SP_BOX_DEPTH_SSE2
/// layerRow's SSE2 loop from sample *j on, 4 samples a step up to the last multiple of 4: the sums of x, y, z (from
/// load(k, &x, &y, &z) for samples k..k+3), r and r^2 relative to ref over the samples with lo <= r <= hi, in float
/// blocks of 32 samples flushed to double, and (kFineHist) their fine histogram; prefetch(k) every step. Shared by
/// the packed cloud and the 16UC1 depth image, which differ only in how a point is loaded.
template <bool kFineHist, class Prefetch, class Load>
void layerSse2(const float* r, int nu, float lo, float hi, const float* ref, std::uint32_t* fine, float fine_scale,
               int* j_io, double* sx, double* sy, double* sz, double* sr, double* srr, int* count, Prefetch prefetch,
               Load load)
{
  constexpr int kBlock = 32;  // samples per float block: 8 per lane
  constexpr std::size_t kStride = kFine + 1;
  const __m128 lo4 = _mm_set1_ps(lo), hi4 = _mm_set1_ps(hi), fs4 = _mm_set1_ps(fine_scale);
  const __m128 fmax4 = _mm_set1_ps(static_cast<float>(kFine - 1));
  const __m128 x04 = _mm_set1_ps(ref[0]), y04 = _mm_set1_ps(ref[1]), z04 = _mm_set1_ps(ref[2]),
               r04 = _mm_set1_ps(ref[3]);
  alignas(16) std::uint32_t idx[4];  // unsigned: no sign extension for the addressing
  __m128d dx = _mm_setzero_pd(), dy = dx, dz = dx, dr = dx, drr = dx;
  __m128i cnt = _mm_setzero_si128();
  const int end4 = nu & ~3;
  int j = *j_io;
  while (j < end4)
  {
    const int end = std::min(end4, j + kBlock);
    __m128 ax = _mm_setzero_ps(), ay = ax, az = ax, ar = ax, arr = ax;
    for (; j < end; j += 4)
    {
      __m128 x, y, z;
      prefetch(j);
      const __m128 rv = _mm_loadu_ps(r + j);
      const __m128 in = _mm_and_ps(_mm_cmpge_ps(rv, lo4), _mm_cmple_ps(rv, hi4));
      if (_mm_movemask_ps(in) == 0) continue;
      const __m128i ini = _mm_castps_si128(in);
      if (kFineHist)
      {
        const __m128 t = _mm_min_ps(_mm_mul_ps(_mm_sub_ps(rv, lo4), fs4), fmax4);
        _mm_store_si128(reinterpret_cast<__m128i*>(idx), _mm_sub_epi32(_mm_and_si128(_mm_cvttps_epi32(t), ini), ini));
        ++fine[idx[0]];
        ++fine[kStride + idx[1]];
        ++fine[2 * kStride + idx[2]];
        ++fine[3 * kStride + idx[3]];
      }
      load(j, &x, &y, &z);
      ax = _mm_add_ps(ax, _mm_and_ps(in, _mm_sub_ps(x, x04)));
      ay = _mm_add_ps(ay, _mm_and_ps(in, _mm_sub_ps(y, y04)));
      az = _mm_add_ps(az, _mm_and_ps(in, _mm_sub_ps(z, z04)));
      const __m128 d = _mm_and_ps(in, _mm_sub_ps(rv, r04));
      ar = _mm_add_ps(ar, d);
      arr = _mm_add_ps(arr, _mm_mul_ps(d, d));
      cnt = _mm_sub_epi32(cnt, ini);
    }
    flush(&dx, ax);
    flush(&dy, ay);
    flush(&dz, az);
    flush(&dr, ar);
    flush(&drr, arr);
  }
  *sx += hsum(dx);
  *sy += hsum(dy);
  *sz += hsum(dz);
  *sr += hsum(dr);
  *srr += hsum(drr);
  _mm_store_si128(reinterpret_cast<__m128i*>(idx), cnt);
  *count += static_cast<int>(idx[0] + idx[1] + idx[2] + idx[3]);
  *j_io = j;
}
#endif

/// Adds the points of one row of samples with lo <= r[j] <= hi to s, reading x, y, z from the cloud
/// again, and (kFineHist) ++fine[c * (kFine + 1) + 1 + min(kFine - 1, (r - lo) * fine_scale)] for them (bin 0
/// of each copy: the dump). The sums are relative to a reference point (x0, y0, z0) and range r0 (ref[0..3]), so that
/// float lanes over short blocks (flushed to double) keep ~1e-7 of the spread of the values, not of the values.
template <bool kPacked, bool kFineHist>
void layerRow(const CloudView& c, const std::uint8_t* row, int u0, int nu, int ds, const float* r, float lo, float hi,
              const float* ref, Sums* s, std::uint32_t* fine, float fine_scale, std::ptrdiff_t ahead,
              std::ptrdiff_t r_ahead, bool avx2)
{
  const std::size_t step = kPacked ? 16u : static_cast<std::size_t>(c.point_step) * ds;
  const std::uint8_t* p = row + static_cast<std::size_t>(u0) * (kPacked ? 16u : c.point_step);
  const int xo = kPacked ? 0 : c.x_offset, yo = kPacked ? 4 : c.y_offset, zo = kPacked ? 8 : c.z_offset;
  double sx = 0.0, sy = 0.0, sz = 0.0, sr = 0.0, srr = 0.0;
  int count = 0;
  int j = 0;
  if (!kPacked && c.isDepthImage())
  {
    const DepthRow d(c, row);
    const float inv_fy = 1.0f / c.fy, yv = (static_cast<float>(d.v) - c.cy) * inv_fy;
#if SP_BOX_DEPTH_SSE2
    if (c.encoding == CloudView::Encoding::depth_u16 && ds == 1 && nu >= 4)
    {
      // As the packed cloud's loop, with x, y, z made from the depths (16 bytes of depth for 4 points' 64).
      const __m128 scale = _mm_set1_ps(c.depth_scale), cx = _mm_set1_ps(c.cx), inv_fx = _mm_set1_ps(d.inv_fx),
                   yv4 = _mm_set1_ps(yv), lane = _mm_set_ps(3.0f, 2.0f, 1.0f, 0.0f);
      const std::uint8_t* p16 = row + 2 * static_cast<std::size_t>(u0);
      layerSse2<kFineHist>(
          r, nu, lo, hi, ref, fine, fine_scale, &j, &sx, &sy, &sz, &sr, &srr, &count, [](int) {},
          [&](int k, __m128* x, __m128* y, __m128* z)
          {
            const __m128i raw = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p16 + 2 * k));
            *z = _mm_mul_ps(_mm_cvtepi32_ps(_mm_unpacklo_epi16(raw, _mm_setzero_si128())), scale);
            const __m128 u = _mm_add_ps(_mm_set1_ps(static_cast<float>(u0 + k)), lane);
            *x = _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(u, cx), *z), inv_fx);
            *y = _mm_mul_ps(*z, yv4);
          });
    }
#endif
    for (; j < nu; ++j)
    {
      if (!(r[j] >= lo && r[j] <= hi)) continue;
      if (kFineHist) ++fine[1 + std::min(kFine - 1, static_cast<int>((r[j] - lo) * fine_scale))];
      const int u = u0 + j * ds;
      const float z = d.depth(row, u);
      sx += static_cast<double>((static_cast<float>(u) - c.cx) * z * d.inv_fx) - ref[0];
      sy += static_cast<double>(z * yv) - ref[1];
      sz += static_cast<double>(z) - ref[2];
      const double e = static_cast<double>(r[j]) - ref[3];
      sr += e;
      srr += e * e;
      ++count;
    }
  }
#if SP_BOX_DEPTH_SSE2
  if (kPacked && nu >= 4)
  {
    if (avx2)
    {
      double sums[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
      j = box_depth_avx2::layer(p, r, nu, lo, hi, ref, sums, &count, kFineHist ? fine : nullptr, kFine, fine_scale,
                                ahead, r_ahead);
      sx = sums[0];
      sy = sums[1];
      sz = sums[2];
      sr = sums[3];
      srr = sums[4];
    }
    layerSse2<kFineHist>(
        r, nu, lo, hi, ref, fine, fine_scale, &j, &sx, &sy, &sz, &sr, &srr, &count,
        [&](int k)
        {
          _mm_prefetch(reinterpret_cast<const char*>(p + 16 * k + ahead), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(r + k + r_ahead), _MM_HINT_T0);
        },
        [&](int k, __m128* x, __m128* y, __m128* z) { load4(p + 16 * k, x, y, z); });
  }
#else
  (void)ahead;
  (void)r_ahead;
  (void)avx2;
#endif
  for (; j < nu; ++j)
  {
    if (!(r[j] >= lo && r[j] <= hi)) continue;
    if (kFineHist) ++fine[1 + std::min(kFine - 1, static_cast<int>((r[j] - lo) * fine_scale))];
    const std::uint8_t* q = p + j * step;
    sx += static_cast<double>(loadFloat(q + xo)) - ref[0];
    sy += static_cast<double>(loadFloat(q + yo)) - ref[1];
    sz += static_cast<double>(loadFloat(q + zo)) - ref[2];
    const double d = static_cast<double>(r[j]) - ref[3];
    sr += d;
    srr += d * d;
    ++count;
  }
  s->x += sx;
  s->y += sy;
  s->z += sz;
  s->r += sr;
  s->rr += srr;
  s->count += count;
}

/// x, y, z into ref[0..2] of a sample of the grid (nu x nv samples from pixel (u0, v0), every ds-th) with
/// lo <= r <= hi, the first from the middle row on (then from the top): the point that layerRow's sums are
/// relative to.
void referencePoint(const CloudView& c, const float* ranges, int u0, int v0, int ds, int nu, int nv, float lo, float hi,
                    float* ref)
{
  const std::size_t total = static_cast<std::size_t>(nu) * nv;
  const std::size_t start = static_cast<std::size_t>(nv / 2) * nu;
  for (std::size_t k = 0; k < total; ++k)
  {
    const std::size_t at = k < total - start ? start + k : k - (total - start);
    if (!(ranges[at] >= lo && ranges[at] <= hi)) continue;
    const int i = static_cast<int>(at / nu), j = static_cast<int>(at % nu);
    if (c.isDepthImage())
    {
      const Eigen::Vector3f q = c.point((v0 + i * ds) * c.width + u0 + j * ds);
      ref[0] = q.x();
      ref[1] = q.y();
      ref[2] = q.z();
      return;
    }
    const std::uint8_t* q = c.data + static_cast<std::size_t>(v0 + i * ds) * c.row_step +
                            static_cast<std::size_t>(u0 + j * ds) * c.point_step;
    ref[0] = loadFloat(q + c.x_offset);
    ref[1] = loadFloat(q + c.y_offset);
    ref[2] = loadFloat(q + c.z_offset);
    return;
  }
}

/// Where the middle of `total` samples lies in a histogram of n bins, in bins from its start: the bin that
/// holds it, interpolated inside it.
double histogramMedian(const std::uint32_t* h, int n, std::uint32_t total)
{
  const double half = 0.5 * total;
  double below = 0.0;
  int b = 0;
  while (b + 1 < n && below + h[b] < half) below += h[b++];
  return b + (h[b] > 0 ? (half - below) / h[b] : 0.5);
}

/// Mean range, centroid and range standard deviation from sums relative to ref (x, y, z, r).
void finish(const Sums& s, const float* ref, DepthResult* out)
{
  out->n_points = s.count;
  if (s.count == 0) return;
  const double inv = 1.0 / s.count;
  out->position = Eigen::Vector3f(static_cast<float>(ref[0] + s.x * inv), static_cast<float>(ref[1] + s.y * inv),
                                  static_cast<float>(ref[2] + s.z * inv));
  const double mean = s.r * inv;
  out->distance = static_cast<float>(ref[3] + mean);
  out->spread = static_cast<float>(std::sqrt(std::max(0.0, s.rr * inv - mean * mean)));
}
}  // namespace

std::string BoxDepthConfig::validate() const
{
  if (downsample < 1 || downsample > 64) return "downsample: must be in [1, 64]";
  if (!(center_rate > 0.0 && center_rate <= 1.0)) return "center_rate: must be in (0, 1]";
  if (!(nearest_fraction > 0.0 && nearest_fraction <= 1.0)) return "nearest_fraction: must be in (0, 1]";
  if (!(bin_width > 0.0 && bin_width <= 1.0)) return "bin_width: must be in (0, 1] m";
  if (!(layer_fraction > 0.0 && layer_fraction < 1.0)) return "layer_fraction: must be in (0, 1)";
  if (min_points < 1) return "min_points: must be >= 1";
  return std::string();
}

const char* toString(DepthStatus status)
{
  switch (status)
  {
    case DepthStatus::kOk:
      return "ok";
    case DepthStatus::kClipped:
      return "clipped";
    case DepthStatus::kMaskSizeMismatch:
      return "mask_size_mismatch";
    case DepthStatus::kMaskEmpty:
      return "mask_empty";
    case DepthStatus::kOutsideImage:
      return "outside_image";
    case DepthStatus::kZeroSize:
      return "zero_size";
    case DepthStatus::kNoValidPoints:
      return "no_valid_points";
  }
  return "unknown";
}

BoxDepthEstimator::BoxDepthEstimator(const BoxDepthConfig& config)
{
  setConfig(config);
}

void BoxDepthEstimator::setConfig(const BoxDepthConfig& config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("box_depth", problem);
  config_ = config;
}

std::vector<DepthResult> BoxDepthEstimator::estimate(const CloudView& cloud, const LabelView* labels,
                                                     const std::vector<Detection2D>& detections)
{
  std::vector<DepthResult> results;
  results.reserve(detections.size());
  for (const Detection2D& d : detections) results.push_back(estimateOne(cloud, labels, d));
  return results;
}

DepthResult BoxDepthEstimator::estimateOne(const CloudView& cloud, const LabelView* labels, const Detection2D& d)
{
  DepthResult out;
  if (d.roi_width <= 0 || d.roi_height <= 0)
  {
    out.status = DepthStatus::kZeroSize;
    return out;
  }
  // 64-bit so a huge ROI cannot overflow before it is clipped.
  const long long bu1 = static_cast<long long>(d.roi_x) + d.roi_width;
  const long long bv1 = static_cast<long long>(d.roi_y) + d.roi_height;
  Rect box;
  box.u0 = std::max(0, d.roi_x);
  box.v0 = std::max(0, d.roi_y);
  box.u1 = static_cast<int>(std::min<long long>(cloud.width, bu1));
  box.v1 = static_cast<int>(std::min<long long>(cloud.height, bv1));
  if (box.width() <= 0 || box.height() <= 0)
  {
    out.status = DepthStatus::kOutsideImage;
    return out;
  }
  const bool clipped = box.u0 != d.roi_x || box.v0 != d.roi_y || box.u1 != bu1 || box.v1 != bv1;
  DepthStatus flag = clipped ? DepthStatus::kClipped : DepthStatus::kOk;

  const bool robust = config_.method == DepthMethod::kRobust;
  bool mask = false;
  if (robust && config_.use_masks && labels != nullptr && labels->data != nullptr)
  {
    if (labels->width != cloud.width || labels->height != cloud.height)
    {
      flag = DepthStatus::kMaskSizeMismatch;
    }
    else
    {
      for (int v = box.v0; v < box.v1 && !mask; v += config_.downsample)
        for (int u = box.u0; u < box.u1; u += config_.downsample)
          if (labels->at(u, v) == d.id)
          {
            mask = true;
            break;
          }
      if (!mask) flag = DepthStatus::kMaskEmpty;
    }
  }

  // One pass over the box reads the cloud in place into the range of every sample (NaN: not finite, or not
  // the detection's mask pixel). The paper's method samples the central region only; the robust one samples
  // the whole box but builds its histogram from the central region, the inner half counting more (the object
  // fills it; occluders and floor less so). With a mask every mask pixel of the box counts once.
  const Rect center = central(box, config_.center_rate);
  const Rect region = (mask || robust) ? box : center;
  const Rect inner = central(center, 0.5);
  Grid g;
  g.ds = config_.downsample;
  g.u0 = region.u0;
  g.v0 = region.v0;
  g.nu = (region.width() + g.ds - 1) / g.ds;
  g.nv = (region.height() + g.ds - 1) / g.ds;
  // Sample columns and rows [first, last) of the central region and its inner half (robust, box only).
  auto firstSample = [&](int pixel, int origin) { return (std::max(0, pixel - origin) + g.ds - 1) / g.ds; };
  const int center_idx[4] = {firstSample(center.u0, g.u0), firstSample(center.u1, g.u0), firstSample(center.v0, g.v0),
                             firstSample(center.v1, g.v0)};
  const int inner_idx[4] = {firstSample(inner.u0, g.u0), firstSample(inner.u1, g.u0), firstSample(inner.v0, g.v0),
                            firstSample(inner.v1, g.v0)};
  const std::size_t capacity = static_cast<std::size_t>(g.nu) * static_cast<std::size_t>(g.nv);
  if (ranges_.size() < capacity) ranges_.resize(capacity);  // grown, never shrunk
  const bool packed = packedXyz16(cloud) && g.ds == 1;
  const bool avx2 = packed && box_depth_avx2::available();
  const int label_bytes = mask ? labels->bytes_per_pixel : 0;
  // lo, hi: range limits of the samples the robust histogram counts (all of them for the paper's method).
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  int n = 0;
  for (int i = 0; i < g.nv; ++i)
  {
    const int v = g.v0 + i * g.ds;
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(v) * cloud.row_step;
    const std::uint8_t* label_row = mask ? labels->data + static_cast<std::size_t>(v) * labels->step : nullptr;
    float* r = ranges_.data() + static_cast<std::size_t>(i) * g.nu;
    // The next row's points, kPrefetchRows rows ahead (the row is one memory stream of its own).
    const std::ptrdiff_t ahead =
        i + kPrefetchRows < g.nv ? static_cast<std::ptrdiff_t>(cloud.row_step) * g.ds * kPrefetchRows : 0;
    if (packed && label_bytes == 0)
      n += rangesRow<true, 0>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    else if (packed && label_bytes == 1)
      n += rangesRow<true, 1>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    else if (packed)
      n += rangesRow<true, 2>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    else if (label_bytes == 0)
      n += rangesRow<false, 0>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    else if (label_bytes == 1)
      n += rangesRow<false, 1>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    else
      n += rangesRow<false, 2>(cloud, row, label_row, d.id, g.u0, g.nu, g.ds, r, ahead, avx2);
    if (!robust || mask)
      minMax(r, g.nu, &lo, &hi);
    else if (i >= center_idx[2] && i < center_idx[3])
      minMax(r + center_idx[0], center_idx[1] - center_idx[0], &lo, &hi);
  }
  out.used_mask = mask;
  if (n < config_.min_points)
  {
    out.status = DepthStatus::kNoValidPoints;
    out.n_points = n;
    return out;
  }
  mask_layer_ = mask;
  if (robust)
    this->robust(cloud, g, center_idx, inner_idx, n, lo, hi, &out);
  else
    paper(cloud, g, n, lo, hi, &out);
  out.status = out.n_points > 0 ? flag : DepthStatus::kNoValidPoints;
  out.valid = out.status != DepthStatus::kNoValidPoints;
  return out;
}

void BoxDepthEstimator::paper(const CloudView& cloud, const Grid& g, int n, float lo, float hi, DepthResult* out)
{
  const int k = std::max(1, std::min(n, static_cast<int>(std::ceil(config_.nearest_fraction * n))));
  const float* ranges = ranges_.data();
  const std::size_t total = static_cast<std::size_t>(g.nu) * g.nv;
  // The k-th nearest range: a histogram of kSelect bins over [lo, hi] finds the bin that holds it, then
  // nth_element over that bin's ranges only (the same value nth_element over all of them gives).
  float threshold = lo;
  if (hi > lo && n <= 2 * kSelect)
  {
    // Few samples (large ds, small boxes): nth_element over a compact copy is cheaper than the histogram.
    if (selected_.size() < static_cast<std::size_t>(n)) selected_.resize(n);
    std::size_t m = 0;
    for (std::size_t i = 0; i < total; ++i)
      if (ranges[i] == ranges[i]) selected_[m++] = ranges[i];
    std::nth_element(selected_.begin(), selected_.begin() + (k - 1), selected_.begin() + m);
    threshold = selected_[k - 1];
  }
  else if (hi > lo)
  {
    const float scale = (kSelect - 1) / (hi - lo);
    auto bin = [&](float r) -> int  // binRow's bin, -1 for NaN
    { return r >= lo ? std::min(kSelect - 1, static_cast<int>((r - lo) * scale)) : -1; };
    std::uint32_t counts[4][kSelect + 1];  // [c][0]: the NaNs; [c][1 + bin]
    std::fill(&counts[0][0], &counts[0][0] + 4 * (kSelect + 1), 0u);
    for (int i = 0; i < g.nv; ++i)
      binRow(ranges + static_cast<std::size_t>(i) * g.nu, g.nu, lo, scale, kSelect - 1, 1, &counts[0][0], kSelect + 1);
    for (int c = 0; c <= kSelect; ++c) counts[0][c] += counts[1][c] + counts[2][c] + counts[3][c];
    // Every valid sample is >= lo, so the k-th is found within the kSelect bins.
    const std::uint32_t* h = &counts[0][1];
    int b = 0;
    std::uint32_t below = 0;
    for (; below + h[b] < static_cast<std::uint32_t>(k); ++b) below += h[b];
    const std::uint32_t in_bin = h[b];
    if (selected_.size() < in_bin) selected_.resize(in_bin);
    std::size_t m = 0;
    for (std::size_t i = 0; i < total; ++i)
      if (bin(ranges[i]) == b) selected_[m++] = ranges[i];
    const std::size_t kth = static_cast<std::size_t>(k) - 1 - below;
    std::nth_element(selected_.begin(), selected_.begin() + kth, selected_.begin() + m);
    threshold = selected_[kth];
  }
  // Points below the k-th range are all in; ties at it fill up to k, in row order. The ranges are summed
  // relative to the k-th, x, y, z as they are (a search for one of the points to sum them relative to, as
  // robust() does, would cost more than the sums: they are a tenth of the samples, anywhere in the box).
  const float ref[4] = {0.0f, 0.0f, 0.0f, threshold};
  Sums s;
  const bool packed = packedXyz16(cloud) && g.ds == 1;
  const bool avx2_rows = packed && box_depth_avx2::available();
  for (int i = 0; i < g.nv; ++i)
  {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(g.v0 + i * g.ds) * cloud.row_step;
    const float* r = ranges + static_cast<std::size_t>(i) * g.nu;
    if (packed)
      layerRow<true, false>(cloud, row, g.u0, g.nu, g.ds, r, 0.0f, threshold, ref, &s, nullptr, 0.0f, 0, 0, avx2_rows);
    else
      layerRow<false, false>(cloud, row, g.u0, g.nu, g.ds, r, 0.0f, threshold, ref, &s, nullptr, 0.0f, 0, 0, false);
  }
  if (s.count > k)
  {
    // More ties than places (rare: equal float ranges): the first of them in row order, one by one.
    s = Sums();
    for (int i = 0; i < g.nv && s.count < k; ++i)
    {
      const std::uint8_t* row = cloud.data + static_cast<std::size_t>(g.v0 + i * g.ds) * cloud.row_step;
      const float* r = ranges + static_cast<std::size_t>(i) * g.nu;
      for (int j = 0; j < g.nu && s.count < k; ++j)
        layerRow<false, false>(cloud, row, g.u0 + j * g.ds, 1, g.ds, r + j, 0.0f, threshold, ref, &s, nullptr, 0.0f, 0,
                               0, false);
    }
  }
  finish(s, ref, out);
}

void BoxDepthEstimator::robust(const CloudView& cloud, const Grid& g, const int* center, const int* inner, int n,
                               float lo, float hi, DepthResult* out)
{
  if (hi < lo) return;  // nothing in the central region: no estimate
  // Bins of bin_width from the nearest sample, kBins of them at most: farther samples (a reflection, a
  // flying pixel) go to an overflow bin that no layer takes. (Bins widened to cover [lo, hi] let one such
  // sample make them so wide that the object and the wall behind it shared one.)
  const float width = static_cast<float>(config_.bin_width);
  const float inv_width = 1.0f / width;
  const float span = (hi - lo) * inv_width;  // +Inf when hi is (the square of a huge coordinate)
  const bool overflow = !(span < static_cast<float>(kBins));
  const int bins = overflow ? kBins : static_cast<int>(span) + 1;
  // With a mask the histogram counts every sample of the layer once, so its sub-bins give the median too
  // (n / 8 of them, 256 to kMaskSubBins: they are cleared and added up per detection, which costs more than it
  // gains for few samples); the box-only histogram is weighted and central, so the median needs its own.
  const int sub = mask_layer_ ? std::max(1, std::min(kMaskSubBins, std::max(kMinMedianBins, n / 8)) / bins) : 1;
  const float scale = inv_width * static_cast<float>(sub);
  const int top = overflow ? kBins * sub : bins * sub - 1;       // binRow's largest index; kBins * sub: overflow
  const std::size_t stride = static_cast<std::size_t>(top) + 2;  // + the dump of the NaNs
  const float* ranges = ranges_.data();
  // Weighted range histogram (integer weights: the sums are exact in any order).
  if (counts_.size() < 4 * stride) counts_.resize(4 * stride);
  std::uint32_t* counts = counts_.data();
  std::fill(counts, counts + 4 * stride, 0u);
  for (int i = 0; i < g.nv; ++i)
  {
    const float* r = ranges + static_cast<std::size_t>(i) * g.nu;
    if (mask_layer_)
    {
      binRow(r, g.nu, lo, scale, top, 1, counts, stride);
      continue;
    }
    if (i < center[2] || i >= center[3]) continue;
    const bool inner_row = i >= inner[2] && i < inner[3];
    binRow(r + center[0], inner[0] - center[0], lo, scale, top, 1, counts, stride);
    binRow(r + inner[0], inner[1] - inner[0], lo, scale, top, inner_row ? 3 : 1, counts, stride);
    binRow(r + inner[1], center[1] - inner[1], lo, scale, top, 1, counts, stride);
  }
  std::uint32_t* f = counts + 1;  // the four copies added up, sub-bin k at f[k]
  for (int k = 0; k <= top; ++k) f[k] += f[stride + k] + f[2 * stride + k] + f[3 * stride + k];
  float hist[kBins + 4];  // only the bins in use are cleared: kBins is 1024, most boxes span far fewer
  std::fill(hist, hist + bins + 4, 0.0f);
  float* h = hist + 2;  // two empty bins either side for the smoothing kernel
  for (int b = 0; b < bins; ++b)
  {
    std::uint32_t sum = 0;
    for (int k = b * sub; k < (b + 1) * sub; ++k) sum += f[k];
    h[b] = static_cast<float>(sum);
  }
  // Up to the farthest sample in range (with an overflow the bins go on, empty, beyond it).
  int used = bins;
  while (used > 1 && h[used - 1] == 0.0f) --used;
  float smooth[kBins];  // written for [0, used) before it is read
  int peak = 0;
  for (int b = 0; b < used; ++b)
  {
    smooth[b] = h[b - 2] + 2.0f * h[b - 1] + 3.0f * h[b] + 2.0f * h[b + 1] + h[b + 2];
    if (smooth[b] > smooth[peak]) peak = b;
  }
  // The layer around the mode: bins until the smoothed density drops below layer_fraction of the peak.
  // With a mask every pixel is the object's: keep its whole surface (a side face seen at a grazing angle
  // spreads thinly over many bins) and drop only what an empty gap separates (flying pixels, bleed).
  const float floor_value = mask_layer_ ? 0.5f : static_cast<float>(config_.layer_fraction) * smooth[peak];
  int b0 = peak, b1 = peak;
  while (b0 > 0 && smooth[b0 - 1] >= floor_value) --b0;
  while (b1 + 1 < used && smooth[b1 + 1] >= floor_value) ++b1;
  const float layer_lo = lo + b0 * width, layer_hi = lo + (b1 + 1) * width;

  // Every sample of the box in the layer: centroid, mean and spread of the range (x, y, z read again from
  // the cloud), and (fine_pass) a fine histogram of the layer for the median (no sort). The sums are relative
  // to the middle of the layer and to a point of it, for float blocks.
  const bool packed = packedXyz16(cloud) && g.ds == 1;
  const bool avx2 = packed && box_depth_avx2::available();
  float ref[4] = {0.0f, 0.0f, 0.0f, 0.5f * (layer_lo + layer_hi)};
  referencePoint(cloud, ranges, g.u0, g.v0, g.ds, g.nu, g.nv, layer_lo, layer_hi, ref);
  Sums s;
  std::uint32_t fine[4][kFine + 1];
  // The median from the sub-bins where they split the layer finely enough, else from a fine histogram of
  // the layer (box only; and with a mask when the box spans many bins and the layer few of them).
  const bool fine_pass = !mask_layer_ || (b1 + 1 - b0) * sub < kMinMedianBins;
  if (fine_pass) std::fill(&fine[0][0], &fine[0][0] + 4 * (kFine + 1), 0u);
  const float fine_scale = layer_hi > layer_lo ? kFine / (layer_hi - layer_lo) : 0.0f;
  for (int i = 0; i < g.nv; ++i)
  {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(g.v0 + i * g.ds) * cloud.row_step;
    const float* r = ranges + static_cast<std::size_t>(i) * g.nu;
    const bool more = i + kPrefetchRows < g.nv;
    const std::ptrdiff_t ahead = more ? static_cast<std::ptrdiff_t>(cloud.row_step) * g.ds * kPrefetchRows : 0;
    const std::ptrdiff_t r_ahead = more ? static_cast<std::ptrdiff_t>(g.nu) * kPrefetchRows : 0;
    if (packed && fine_pass)
      layerRow<true, true>(cloud, row, g.u0, g.nu, g.ds, r, layer_lo, layer_hi, ref, &s, &fine[0][0], fine_scale, ahead,
                           r_ahead, avx2);
    else if (packed)
      layerRow<true, false>(cloud, row, g.u0, g.nu, g.ds, r, layer_lo, layer_hi, ref, &s, nullptr, 0.0f, ahead, r_ahead,
                            avx2);
    else if (fine_pass)
      layerRow<false, true>(cloud, row, g.u0, g.nu, g.ds, r, layer_lo, layer_hi, ref, &s, &fine[0][0], fine_scale,
                            ahead, r_ahead, avx2);
    else
      layerRow<false, false>(cloud, row, g.u0, g.nu, g.ds, r, layer_lo, layer_hi, ref, &s, nullptr, 0.0f, ahead,
                             r_ahead, avx2);
  }
  finish(s, ref, out);
  if (s.count == 0) return;
  if (!fine_pass)
  {
    // The median of the layer's sub-bins, interpolated inside the one that holds the middle sample.
    const int k0 = b0 * sub, k1 = (b1 + 1) * sub;
    std::uint32_t total = 0;
    for (int k = k0; k < k1; ++k) total += f[k];
    out->distance = static_cast<float>(lo + (k0 + histogramMedian(f + k0, k1 - k0, total)) / scale);
    return;
  }
  if (fine_scale <= 0.0f) return;
  // The bin holding the middle point, interpolated inside it.
  for (int b = 0; b < kFine; ++b) fine[0][b + 1] += fine[1][b + 1] + fine[2][b + 1] + fine[3][b + 1];
  out->distance = static_cast<float>(layer_lo + histogramMedian(&fine[0][1], kFine, s.count) / fine_scale);
}

// ---------------------------------------------------------------- proximity alerts

const std::vector<std::string>& equipmentClasses()
{
  static const std::vector<std::string> classes = {"transformer",  "circuit_breaker", "oil_level_gauge",
                                                   "disconnector", "trench",          "robot_ramp"};
  return classes;
}

std::string ProximityConfig::validate() const
{
  for (const auto& c : clearance)
    if (!(c.second > 0.0 && std::isfinite(c.second))) return "alerts/" + c.first + "/clearance: must be > 0 m";
  if (!(hysteresis >= 0.0 && std::isfinite(hysteresis))) return "alert_hysteresis: must be >= 0 m";
  if (max_missed_frames < 1) return "alert_max_missed_frames: must be >= 1";
  return std::string();
}

ProximityMonitor::ProximityMonitor(const ProximityConfig& config)
{
  setConfig(config);
}

void ProximityMonitor::setConfig(const ProximityConfig& config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("proximity", problem);
  config_ = config;
}

double ProximityMonitor::clearanceOf(const std::string& class_name) const
{
  const auto it = config_.clearance.find(class_name);
  return it == config_.clearance.end() ? 0.0 : it->second;
}

bool ProximityMonitor::active(std::uint16_t id, const std::string& class_name) const
{
  const auto it = state_.find(std::make_pair(class_name, id));
  return it != state_.end() && it->second.active;
}

std::vector<ProximityEvent> ProximityMonitor::update(const std::vector<Detection2D>& detections,
                                                     const std::vector<DepthResult>& results)
{
  std::vector<ProximityEvent> events;
  for (auto& entry : state_) ++entry.second.missed;
  for (std::size_t i = 0; i < detections.size() && i < results.size(); ++i)
  {
    const Detection2D& d = detections[i];
    const double clearance = clearanceOf(d.class_name);
    if (clearance <= 0.0) continue;
    State& s = state_[std::make_pair(d.class_name, d.id)];
    s.missed = 0;  // seen, even without a distance
    if (!results[i].valid) continue;
    s.distance = results[i].distance;
    const bool enter = !s.active && s.distance < clearance;
    const bool leave = s.active && s.distance > clearance + config_.hysteresis;
    if (!enter && !leave) continue;
    s.active = enter;
    ProximityEvent e;
    e.id = d.id;
    e.class_name = d.class_name;
    e.distance = s.distance;
    e.clearance = static_cast<float>(clearance);
    e.active = enter;
    events.push_back(e);
  }
  for (auto it = state_.begin(); it != state_.end();)
  {
    if (it->second.missed < config_.max_missed_frames)
    {
      ++it;
      continue;
    }
    if (it->second.active)
    {
      ProximityEvent e;
      e.class_name = it->first.first;
      e.id = it->first.second;
      e.distance = it->second.distance;
      e.clearance = static_cast<float>(clearanceOf(e.class_name));
      e.lost = true;
      events.push_back(e);
    }
    it = state_.erase(it);
  }
  return events;
}

}  // namespace core
}  // namespace substation_perception
