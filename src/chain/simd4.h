/// \file
/// \brief Internal: 4 floats at a time, for the per-point passes of the chain. SSE2 (baseline on x86-64)
/// or a plain-C++ fallback elsewhere. GCC at -O2 vectorizes only loops of known trip count, so the hot
/// loops say what they mean instead of hoping for the auto-vectorizer.
#pragma once

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace substation_perception
{
namespace core
{
namespace detail
{
#if defined(__SSE2__)
struct F4
{
  __m128 v;
};
inline F4 load4(const float* p)
{
  return F4{_mm_loadu_ps(p)};
}
inline void store4(float* p, F4 a)
{
  _mm_storeu_ps(p, a.v);
}
inline F4 splat4(float x)
{
  return F4{_mm_set1_ps(x)};
}
inline F4 operator+(F4 a, F4 b)
{
  return F4{_mm_add_ps(a.v, b.v)};
}
inline F4 operator-(F4 a, F4 b)
{
  return F4{_mm_sub_ps(a.v, b.v)};
}
inline F4 operator*(F4 a, F4 b)
{
  return F4{_mm_mul_ps(a.v, b.v)};
}
inline F4 div4(F4 a, F4 b)
{
  return F4{_mm_div_ps(a.v, b.v)};
}
inline F4 abs4(F4 a)
{
  return F4{_mm_andnot_ps(_mm_set1_ps(-0.0f), a.v)};
}
inline F4 min4(F4 a, F4 b)
{
  return F4{_mm_min_ps(a.v, b.v)};
}
/// Lane-wise a < b as a mask (all bits set where true).
inline F4 less4(F4 a, F4 b)
{
  return F4{_mm_cmplt_ps(a.v, b.v)};
}
inline F4 and4(F4 a, F4 b)
{
  return F4{_mm_and_ps(a.v, b.v)};
}
/// mask ? a : b
inline F4 select4(F4 mask, F4 a, F4 b)
{
  return F4{_mm_or_ps(_mm_and_ps(mask.v, a.v), _mm_andnot_ps(mask.v, b.v))};
}
/// Bit l set where lane l of the mask is true.
inline int bits4(F4 mask)
{
  return _mm_movemask_ps(mask.v);
}
#else
struct F4
{
  float v[4];
};
inline F4 load4(const float* p)
{
  return F4{{p[0], p[1], p[2], p[3]}};
}
inline void store4(float* p, F4 a)
{
  for (int l = 0; l < 4; ++l) p[l] = a.v[l];
}
inline F4 splat4(float x)
{
  return F4{{x, x, x, x}};
}
#define SP_F4_BINARY(name, expr)               \
  inline F4 name(F4 a, F4 b)                   \
  {                                            \
    F4 r;                                      \
    for (int l = 0; l < 4; ++l) r.v[l] = expr; \
    return r;                                  \
  }
SP_F4_BINARY(operator+, a.v[l] + b.v[l])
SP_F4_BINARY(operator-, a.v[l] - b.v[l])
SP_F4_BINARY(operator*, a.v[l] * b.v[l])
SP_F4_BINARY(div4, a.v[l] / b.v[l])
SP_F4_BINARY(min4, a.v[l] < b.v[l] ? a.v[l] : b.v[l])
SP_F4_BINARY(less4, a.v[l] < b.v[l] ? 1.0f : 0.0f)
SP_F4_BINARY(and4, (a.v[l] != 0.0f && b.v[l] != 0.0f) ? 1.0f : 0.0f)
#undef SP_F4_BINARY
inline F4 abs4(F4 a)
{
  return F4{{a.v[0] < 0 ? -a.v[0] : a.v[0], a.v[1] < 0 ? -a.v[1] : a.v[1], a.v[2] < 0 ? -a.v[2] : a.v[2],
             a.v[3] < 0 ? -a.v[3] : a.v[3]}};
}
inline F4 select4(F4 mask, F4 a, F4 b)
{
  F4 r;
  for (int l = 0; l < 4; ++l) r.v[l] = mask.v[l] != 0.0f ? a.v[l] : b.v[l];
  return r;
}
inline int bits4(F4 mask)
{
  int b = 0;
  for (int l = 0; l < 4; ++l) b |= mask.v[l] != 0.0f ? 1 << l : 0;
  return b;
}
#endif

/// Number of set bits of a 4-bit lane mask (a table: without -mpopcnt, __builtin_popcount is a libgcc call).
inline int count4(int bits)
{
  static const signed char kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
  return kBits[bits & 15];
}

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
