#include "upright_surface.h"

#include "simd4.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace substation_perception
{
namespace core
{
namespace detail
{
UprightSurface::UprightSurface(const SurfacePoints& points, const Eigen::Vector3d& up, int max_points)
  : origin_(points.origin), up_(up.normalized())
{
  a_ = up_.unitOrthogonal();
  b_ = up_.cross(a_);
  const Eigen::Vector3d camera = -origin_;
  const int step = std::max(1, points.n / std::max(1, max_points));
  m_ = (points.n + step - 1) / step;
  const int padded = (m_ + 3) / 4 * 4;
  for (std::vector<float>* v : {&va_, &vb_, &vu_, &w_}) v->assign(static_cast<std::size_t>(padded), 0.0f);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int i = 0, k = 0; i < points.n; i += step, ++k)
  {
    const Eigen::Vector3d p(points.x[i], points.y[i], points.z[i]);
    const Eigen::Vector3d v = camera - p;
    va_[k] = static_cast<float>(v.dot(a_));
    vb_[k] = static_cast<float>(v.dot(b_));
    vu_[k] = static_cast<float>(v.dot(up_));
    w_[k] = static_cast<float>((p.z() + origin_.z()) / points.t[i]);
    centre += p;
  }
  to_camera_ = camera - centre / std::max(1, m_);
}

void UprightSurface::pass(const double (&c)[3][3], double (&s)[3], int planes, bool refit, bool count, double& cost,
                          int (&counts)[3]) const
{
  const F4 one = splat4(1.0f), zero = splat4(0.0f), eps = splat4(1e-9f), none = splat4(-1.0f);
  F4 coeff[3][3], offset[3];
  for (int j = 0; j < planes; ++j)
  {
    for (int k = 0; k < 3; ++k) coeff[j][k] = splat4(static_cast<float>(c[j][k]));
    offset[j] = splat4(static_cast<float>(s[j]));
  }
  F4 cost4 = zero, num[3] = {zero, zero, zero}, den[3] = {zero, zero, zero};
  int cnt[3] = {0, 0, 0};
  const int padded = static_cast<int>(va_.size());
  for (int k = 0; k < padded; k += 4)
  {
    const F4 va = load4(&va_[k]), vb = load4(&vb_[k]), vu = load4(&vu_[k]), w = load4(&w_[k]);
    // The plane farthest along the ray: the largest s / g, compared as s_j g_best > s_best g_j (g > 0) without a
    // division; one division per point at the end.
    F4 best_s = zero, best_g = one, best_j = none;
    for (int j = 0; j < planes; ++j)
    {
      const F4 g = coeff[j][0] * va + coeff[j][1] * vb + coeff[j][2] * vu;  // n . (camera - p)
      const F4 farther = and4(less4(eps, g), less4(best_s * g, offset[j] * best_g));
      best_s = select4(farther, offset[j], best_s);
      best_g = select4(farther, g, best_g);
      best_j = select4(farther, splat4(static_cast<float>(j)), best_j);
    }
    const F4 best_inv = div4(one, best_g);
    const F4 best_t = best_s * best_inv;  // where that plane lies along the ray, the measured point at 1
    const F4 e = (best_t - one) * w;
    const F4 in = and4(less4(abs4(e), one), less4(none, best_j));
    cost4 = cost4 + select4(in, e * e, one);
    if (!refit && !count) continue;
    const F4 iw = best_inv * w;
    for (int j = 0; j < planes; ++j)
    {
      const F4 mine = and4(in, and4(less4(splat4(j - 0.5f), best_j), less4(best_j, splat4(j + 0.5f))));
      cnt[j] += count4(bits4(mine));
      if (!refit) continue;
      num[j] = num[j] + select4(mine, iw * w, zero);
      den[j] = den[j] + select4(mine, iw * iw, zero);
    }
  }
  const auto sum = [](F4 a)
  {
    float lanes[4];
    store4(lanes, a);
    return static_cast<double>(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
  };
  cost = sum(cost4) - (padded - m_);  // the padding lanes count as misses
  for (int j = 0; j < 3; ++j) counts[j] = j < planes ? cnt[j] : 0;
  if (!refit) return;
  // Least squares of (s w_ray - 1) z / t over each plane's inliers: s = sum(w_ray a^2) / sum(w_ray^2 a^2).
  for (int j = 0; j < planes; ++j)
  {
    const double d = sum(den[j]);
    if (d > 0.0) s[j] = sum(num[j]) / d;
  }
}

constexpr float kHuge = std::numeric_limits<float>::max();

SurfaceModel UprightSurface::at(double psi, int rounds, const double* start, bool count) const
{
  const double ta = to_camera_.dot(a_), tb = to_camera_.dot(b_), tu = to_camera_.dot(up_);
  const double co = std::cos(psi), si = std::sin(psi);
  const double s0 = co * ta + si * tb >= 0.0 ? 1.0 : -1.0, s1 = -si * ta + co * tb >= 0.0 ? 1.0 : -1.0;
  const double c[3][3] = {{s0 * co, s0 * si, 0.0}, {-s1 * si, s1 * co, 0.0}, {0.0, 0.0, tu >= 0.0 ? 1.0 : -1.0}};
  // Start: each plane through the points nearest the camera along its normal (their 5th percentile): the box's face
  // if the box has one there.
  double s[3];
  // (On at most 64 of the points: a start needs no more.)
  const int stride = std::max(1, (m_ + 63) / 64);
  for (int j = 0; j < 3; ++j)
  {
    if (start != nullptr)
    {
      s[j] = start[j];
      continue;
    }
    // The q+1 smallest kept sorted as they come (q <= 3): a fifth of the fit's time went to nth_element here.
    const float cx = static_cast<float>(c[j][0]), cy = static_cast<float>(c[j][1]), cz = static_cast<float>(c[j][2]);
    const int size = std::min(64, (m_ + stride - 1) / stride), q = size / 20;
    float low[4] = {kHuge, kHuge, kHuge, kHuge};
    for (int k = 0, taken = 0; taken < size; k += stride, ++taken)
    {
      float v = cx * va_[k] + cy * vb_[k] + cz * vu_[k];
      for (int r = 0; r <= q && v < low[q]; ++r)
        if (v < low[r]) std::swap(v, low[r]);
    }
    s[j] = size > 0 ? low[q] : 0.0;
  }
  SurfaceModel m;
  for (int r = 0; r <= rounds; ++r) pass(c, s, 3, r < rounds, count && r == rounds, m.cost, m.counts);
  m.planes = 3;
  for (int j = 0; j < 3; ++j)
  {
    m.n[j] = c[j][0] * a_ + c[j][1] * b_ + c[j][2] * up_;
    m.d[j] = s[j] + m.n[j].dot(origin_);  // s = n . camera + d, the camera at -origin
  }
  return m;
}

void UprightSurface::score(SurfaceModel& model) const
{
  double c[3][3], s[3];
  for (int j = 0; j < model.planes; ++j)
  {
    c[j][0] = model.n[j].dot(a_);
    c[j][1] = model.n[j].dot(b_);
    c[j][2] = model.n[j].dot(up_);
    s[j] = model.d[j] - model.n[j].dot(origin_);
  }
  pass(c, s, model.planes, false, true, model.cost, model.counts);
}

/// The yaw search: every kCoarseStep deg with kCoarseRounds refits of the offsets, then 1 deg steps with kFineRounds.
/// Against 6 deg on half the points, then +-2 deg with 3 rounds (eval_accuracy, upright): the bay's whole boxes 99.3 /
/// 97.4 -> 99.3 / 98.4 % (up to / beyond 4 m), far 89.0 -> 90.3 %, faces right 100 % in both. 12 deg gave 99.0 % beyond
/// 4 m but lost one of test_plane_segmentation's edge-on junction boxes, 15 deg 96.4 %; one coarse refit or 128 points
/// lost far views' faces (0.3-0.7 % reported whole and wrong).
constexpr int kCoarseStep = 9, kCoarseRounds = 2, kFineRounds = 2;

SurfaceModel UprightSurface::fit() const
{
  const double deg = M_PI / 180.0;
  double best_psi = 0.0;
  SurfaceModel start;
  start.cost = std::numeric_limits<double>::max();
  for (double psi = 0.0; psi < 90.0 * deg; psi += kCoarseStep * deg)
  {
    const SurfaceModel m = at(psi, kCoarseRounds, nullptr, false);
    if (m.cost < start.cost)
    {
      start = m;
      best_psi = psi;
    }
  }
  // The coarse fit's offsets start the fine ones (the planes turn by at most half a coarse step); from the coarse best,
  // 1 deg steps towards the lower cost while it falls.
  double s[3];
  for (int j = 0; j < 3; ++j) s[j] = start.d[j] - start.n[j].dot(origin_);
  SurfaceModel best = at(best_psi, kFineRounds, s);
  int k = 0;
  for (const int dir : {1, -1})
  {
    for (int step = 1; step <= (kCoarseStep + 1) / 2; ++step)
    {
      const SurfaceModel m = at(best_psi + (k + dir) * deg, kFineRounds, s);
      if (!(m.cost < best.cost)) break;
      best = m;
      k += dir;
    }
    if (k != 0) break;  // it moved one way: the other side is higher
  }
  return best;
}

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
