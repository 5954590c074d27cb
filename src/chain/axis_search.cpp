#include "substation_perception/chain/axis_search.h"

#include "cloud_access.h"
#include "fast_random.h"
#include "substation_perception/common/config_error.h"
#include "thread_scratch.h"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <sstream>

namespace substation_perception
{
namespace core
{
const char* toString(Bound b)
{
  switch (b)
  {
    case Bound::kUnseen:
      return "unseen";
    case Bound::kEdge:
      return "edge";
    case Bound::kFold:
      return "fold";
    case Bound::kOccluded:
      return "occluded";
    case Bound::kBorder:
      return "border";
    case Bound::kFace:
      return "face";
  }
  return "?";
}

std::string AxisSearchConfig::validate() const
{
  if (!(edge_band_px > 0.0)) return "edge_band_px: must be positive";
  if (mask_erode_px < 0) return "mask_erode_px: must be >= 0";
  if (!(pixel_bias_px >= 0.0 && pixel_bias_px <= 1.0)) return "pixel_bias_px: must be in [0, 1]";
  if (point_stride < 0 || point_stride > 8) return "point_stride: must be in [0, 8] (0: from the inliers)";
  if (border_margin_px < 0) return "border_margin_px: must be >= 0";
  if (occlusion_probe_px < 1) return "occlusion_probe_px: must be >= 1";
  if (!(occlusion_margin_m > 0.0) || !(occlusion_margin_rel >= 0.0)) return "occlusion_margin: must be positive";
  if (!(cut_fraction > 0.0 && cut_fraction <= 1.0)) return "cut_fraction: must be in (0, 1]";
  return std::string();
}

namespace
{
Rectangle2D rectangleOf(const cv::RotatedRect& r)
{
  cv::Point2f p[4];
  r.points(p);
  const Eigen::Vector2d e01(p[1].x - p[0].x, p[1].y - p[0].y), e12(p[2].x - p[1].x, p[2].y - p[1].y);
  Rectangle2D out;
  out.center = Eigen::Vector2d(r.center.x, r.center.y);
  const bool first_longer = e01.norm() >= e12.norm();
  const Eigen::Vector2d a = first_longer ? e01 : e12;
  out.extents = Eigen::Vector2d(a.norm(), first_longer ? e12.norm() : e01.norm());
  out.axis_u = out.extents.x() > 0.0 ? Eigen::Vector2d(a / a.norm()) : Eigen::Vector2d::UnitX();
  return out;
}

std::vector<cv::Point2f> toCv(const std::vector<Eigen::Vector2f>& points)
{
  std::vector<cv::Point2f> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = cv::Point2f(points[i].x(), points[i].y());
  return out;
}

struct BoundaryPoint
{
  int u, v;
  Eigen::Vector3f p;  // camera frame
  Eigen::Vector2d q;  // plane coordinates
  double band;        // edge_band_px at this point's footprint (m)
};

/// Least-squares u = f * (x / z) + c over the boundary points (exact for a pinhole cloud).
bool fitFocal(const std::vector<BoundaryPoint>& b, bool horizontal, double& f, double& c)
{
  double sa = 0, su = 0, saa = 0, sau = 0;
  int lo = INT_MAX, hi = INT_MIN;
  for (const BoundaryPoint& p : b)
  {
    const double a = (horizontal ? p.p.x() : p.p.y()) / p.p.z();
    const int u = horizontal ? p.u : p.v;
    sa += a;
    su += u;
    saa += a * a;
    sau += a * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double n = static_cast<double>(b.size());
  const double var = saa - sa * sa / n;
  if (hi - lo < 3 || !(var > 0.0)) return false;
  f = (sau - sa * su / n) / var;
  c = (su - f * sa) / n;
  return std::isfinite(f) && f > 1.0;
}

/// Sides of a rectangle in plane coordinates: axis a, b = perp(a); s = {max x, min x, max y, min y}
/// with x = q.a, y = q.b.
struct Sides
{
  Eigen::Vector2d a = Eigen::Vector2d::UnitX();
  Eigen::Vector2d b = Eigen::Vector2d::UnitY();
  double s[4] = {0, 0, 0, 0};

  void setAxis(const Eigen::Vector2d& axis)
  {
    a = axis.normalized();
    b = Eigen::Vector2d(-a.y(), a.x());
  }
  double coord(int side, const Eigen::Vector2d& q) const { return side < 2 ? q.dot(a) : q.dot(b); }
  /// Nearest side within its band, -1 when none or when the point sits in a corner (two sides near);
  /// x, y: the point's coordinates along a and b (two dot products, not one per side test).
  int assign(const BoundaryPoint& p, double& distance, double& x, double& y) const
  {
    x = p.q.dot(a);
    y = p.q.dot(b);
    const double d0 = std::abs(x - s[0]), d1 = std::abs(x - s[1]), d2 = std::abs(y - s[2]), d3 = std::abs(y - s[3]);
    // Ties go to the lower side, as a first-wins scan over k = 0..3 would.
    const bool k01 = d1 < d0, k23 = d3 < d2;
    const double m01 = k01 ? d1 : d0, x01 = k01 ? d0 : d1, m23 = k23 ? d3 : d2, x23 = k23 ? d2 : d3;
    const bool first = m01 <= m23;
    const double best = first ? m01 : m23;
    const double second = std::min(first ? m23 : m01, first ? x01 : x23);
    const int side = first ? static_cast<int>(k01) : 2 + static_cast<int>(k23);
    distance = best;
    return best <= p.band && second > p.band ? side : -1;
  }
  int assign(const BoundaryPoint& p, double& distance) const
  {
    double x, y;
    return assign(p, distance, x, y);
  }
};

/// One refinement step: a joint least-squares fit of the supporting boundary points to four orthogonal
/// lines (small-angle rotation delta + the four offsets), then each side at the median of its points.
/// `side` and `coords` are scratch buffers. The loops read local copies of the sides and raw pointers: a
/// store to the signed-char side list may alias anything, so with references every field was reloaded per
/// point; that and one buffer for the four sides' coordinates instead of four push_back vectors made this
/// step ~20 % faster (rdtsc sections).
void refineSides(const std::vector<BoundaryPoint>& boundary, Sides& sides, std::vector<signed char>& side,
                 std::vector<double>& coords)
{
  const Eigen::Vector2d c = 0.5 * (sides.s[0] + sides.s[1]) * sides.a + 0.5 * (sides.s[2] + sides.s[3]) * sides.b;
  // Normal equations of u sides: x + delta * y = o_k, v sides: y - delta * x = o_k (x, y relative to c).
  // Each row has two non-zeros (delta and its side's offset), so the 5x5 system is accumulated directly.
  double a00 = 0.0, b0 = 0.0, a0k[4] = {0, 0, 0, 0}, akk[4] = {0, 0, 0, 0}, bk[4] = {0, 0, 0, 0};
  const std::size_t n = boundary.size();
  side.resize(n);
  signed char* const side_of = side.data();
  const BoundaryPoint* const points = boundary.data();
  const Sides current = sides;
  const double ca = c.dot(current.a), cb = c.dot(current.b);
  for (std::size_t i = 0; i < n; ++i)
  {
    double dist, qa, qb;
    const int k = current.assign(points[i], dist, qa, qb);
    side_of[i] = static_cast<signed char>(k);
    if (k < 0) continue;
    const double x = qa - ca, y = qb - cb;  // relative to c
    const double g = k < 2 ? y : -x;        // coefficient of delta
    const double rhs = k < 2 ? -x : -y;     // row: g * delta - o_k = rhs
    a00 += g * g;
    b0 += g * rhs;
    a0k[k] -= g;
    akk[k] += 1.0;
    bk[k] -= rhs;
  }
  // Eliminate the offsets: delta = (b0 - sum a0k bk / akk) / (a00 - sum a0k^2 / akk).
  double num = b0, den = a00;
  int supported = 0;
  for (int k = 0; k < 4; ++k)
  {
    if (akk[k] < 2.0) continue;
    ++supported;
    num -= a0k[k] * bk[k] / akk[k];
    den -= a0k[k] * a0k[k] / akk[k];
  }
  if (supported == 0 || !(den > 1e-12)) return;
  const double delta = num / den;
  if (!std::isfinite(delta) || std::abs(delta) > 0.2) return;  // refinement must stay a small correction
  Sides next = sides;
  next.setAxis(sides.a + delta * sides.b);
  // Side k's coordinates along the new axes in coords[k * n, k * n + count[k]).
  coords.resize(4 * n);
  double* const bucket = coords.data();
  std::size_t count[4] = {0, 0, 0, 0};
  const Sides moved = next;
  for (std::size_t i = 0; i < n; ++i)
  {
    const int k = side_of[i];
    if (k < 0) continue;
    bucket[k * n + count[k]++] = moved.coord(k, points[i].q);
  }
  for (int k = 0; k < 4; ++k)
  {
    if (count[k] >= 2)
    {
      double* v = bucket + k * n;
      std::nth_element(v, v + count[k] / 2, v + count[k]);
      next.s[k] = v[count[k] / 2];
      continue;
    }
    // An unsupported side stays where the extreme boundary point puts it.
    double extreme = k % 2 == 0 ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    for (const BoundaryPoint& p : boundary)
      extreme = k % 2 == 0 ? std::max(extreme, next.coord(k, p.q)) : std::min(extreme, next.coord(k, p.q));
    next.s[k] = extreme;
  }
  if (next.s[0] > next.s[1] && next.s[2] > next.s[3]) sides = next;
}
}  // namespace

Rectangle2D minAreaRectangle(const std::vector<Eigen::Vector2f>& points)
{
  if (points.empty()) return Rectangle2D();
  std::vector<cv::Point2f> hull;
  cv::convexHull(toCv(points), hull);
  return rectangleOf(cv::minAreaRect(hull));
}

Rectangle2D randomAxisSearch(const std::vector<Eigen::Vector2f>& points, int iterations, std::uint64_t seed)
{
  Rectangle2D best;
  if (points.empty()) return best;
  detail::FastRandom rng(seed);
  double best_area = std::numeric_limits<double>::infinity();
  for (int it = 0; it < std::max(1, iterations); ++it)
  {
    const double angle = rng.uniform() * M_PI / 2.0;  // an axis pair repeats every 90 degrees
    const Eigen::Vector2d a(std::cos(angle), std::sin(angle)), b(-a.y(), a.x());
    double lo_a = std::numeric_limits<double>::infinity(), hi_a = -lo_a, lo_b = lo_a, hi_b = -lo_a;
    for (const Eigen::Vector2f& p : points)
    {
      const double x = a.dot(p.cast<double>()), y = b.dot(p.cast<double>());
      lo_a = std::min(lo_a, x);
      hi_a = std::max(hi_a, x);
      lo_b = std::min(lo_b, y);
      hi_b = std::max(hi_b, y);
    }
    const double area = (hi_a - lo_a) * (hi_b - lo_b);
    if (area >= best_area) continue;
    best_area = area;
    const bool a_longer = hi_a - lo_a >= hi_b - lo_b;
    best.axis_u = a_longer ? a : b;
    best.extents = a_longer ? Eigen::Vector2d(hi_a - lo_a, hi_b - lo_b) : Eigen::Vector2d(hi_b - lo_b, hi_a - lo_a);
    best.center = 0.5 * (lo_a + hi_a) * a + 0.5 * (lo_b + hi_b) * b;
  }
  return best;
}

namespace
{
/// searchAxes' per-call buffers, kept per thread from call to call. Allocated per call, the boundary
/// (48 bytes per point, ~60-80 KB for a 640-wide cloud) and the refinement's coordinates (~50 KB) sit at
/// the top of the heap, so freeing them let glibc trim the heap and the next call page-fault it back in:
/// AxisSearch in bench_chain took 0.40 ms or 0.53-0.62 ms per frame depending only on malloc's layout
/// (GLIBC_TUNABLES top_pad / mmap_threshold), with 0 vs ~40-55 extra minor faults per frame (time -f %R)
/// and the whole difference in the boundary fill (rdtsc sections); instruction counts were identical.
struct AxisScratch
{
  std::vector<int> col_lo, col_hi, rows;
  std::vector<BoundaryPoint> boundary;
  std::vector<cv::Point2f> projected;
  std::vector<signed char> side_of;
  std::vector<double> coords;
};

/// The extremes of the inlier mask (PlaneSegmentation's inliers, organized indices): per visited row its
/// first and last inlier (rows: v, u_first, u_last), per column its first and last row (col_lo, col_hi:
/// INT_MAX / -1 where none). Returns the OR of the pixel offsets from the first inlier (the stride).
int scanInlierMask(const detail::PixelOf& pixel, int w, int n_cloud, const std::vector<int>& inl,
                   std::vector<int>& col_lo, std::vector<int>& col_hi, std::vector<int>& rows)
{
  // Inliers are ascending (PlaneSegmentation sorts them), so each row's inliers are contiguous: the first
  // and last of a run are the row extremes; a column's first and last visit are its extremes.
  const bool sorted = std::is_sorted(inl.begin(), inl.end());
  std::vector<int> sorted_copy;
  if (!sorted) sorted_copy.assign(inl.begin(), inl.end()), std::sort(sorted_copy.begin(), sorted_copy.end());
  const std::vector<int>& ordered = sorted ? inl : sorted_copy;
  // Sorted: invalid indices (< 0 or past the cloud) sit at either end.
  const int* idx = ordered.data();
  std::size_t i = 0, end = ordered.size();
  while (i < end && idx[i] < 0) ++i;
  while (end > i && idx[end - 1] >= n_cloud) --end;
  int offsets = 0;  // OR of the pixel offsets from the first inlier: the stride
  const int v_first = i < end ? pixel.row(idx[i]) : 0, u_first = i < end ? idx[i] - v_first * w : 0;
  int* const lo = col_lo.data();
  int* const hi = col_hi.data();
  while (i < end)
  {
    // One row's inliers: lo = min(lo, v) keeps a column's first visit (rows ascend), hi its last.
    const int v = pixel.row(idx[i]);
    const int row_start = v * w, row_end = row_start + w;
    const int u0 = idx[i] - row_start;
    offsets |= v - v_first;
    for (; i < end && idx[i] < row_end; ++i)
    {
      const int u = idx[i] - row_start;
      offsets |= u - u_first;
      lo[u] = std::min(lo[u], v);
      hi[u] = v;
    }
    rows.push_back(v);
    rows.push_back(u0);
    rows.push_back(idx[i - 1] - row_start);
  }
  return offsets;
}

/// Adds pixel (u, v) to the boundary when its point is usable.
inline void addBoundary(const detail::PointReader& reader, int u, int v, std::vector<BoundaryPoint>& boundary)
{
  const Eigen::Vector3f p = reader.pixel(u, v);
  if (detail::usable(p)) boundary.push_back(BoundaryPoint{u, v, p, Eigen::Vector2d::Zero(), 0.0});
}

/// Boundary pixels of the inlier mask: first and last inlier of every row, then of every column. Returns
/// how many of them are row extremes (they come first); `offsets`: see scanInlierMask.
std::size_t boundaryPixels(const CloudView& cloud, const detail::PointReader& reader, const std::vector<int>& inl,
                           AxisScratch& scratch, int& offsets)
{
  const int w = cloud.width, h = cloud.height, n_cloud = cloud.size();
  std::vector<int>& col_lo = scratch.col_lo;
  std::vector<int>& col_hi = scratch.col_hi;
  std::vector<int>& rows = scratch.rows;  // per visited row: v, u_first, u_last
  std::vector<BoundaryPoint>& boundary = scratch.boundary;
  col_lo.assign(static_cast<std::size_t>(w), INT_MAX);
  col_hi.assign(static_cast<std::size_t>(w), -1);
  rows.clear();
  rows.reserve(3 * static_cast<std::size_t>(h));
  boundary.clear();
  offsets = scanInlierMask(reader.pixelOf(), w, n_cloud, inl, col_lo, col_hi, rows);
  boundary.reserve(rows.size() / 3 * 2 + 2 * static_cast<std::size_t>(w));
  for (std::size_t r = 0; r < rows.size(); r += 3)
  {
    addBoundary(reader, rows[r + 1], rows[r], boundary);
    if (rows[r + 2] != rows[r + 1]) addBoundary(reader, rows[r + 2], rows[r], boundary);
  }
  // The row extremes alone span the hull of the inlier pixels (every pixel lies between its row's
  // extremes): the convex hull needs only them, half the boundary.
  const std::size_t n_row_extremes = boundary.size();
  for (int u = 0; u < w; ++u)
  {
    if (col_hi[u] < 0) continue;
    addBoundary(reader, u, col_lo[u], boundary);
    if (col_hi[u] != col_lo[u]) addBoundary(reader, u, col_hi[u], boundary);
  }
  return n_row_extremes;
}

/// The pixel stride of the inliers: the configured one, or (0) the largest power of two up to 8 that
/// divides every pixel offset.
int strideOf(const AxisSearchConfig& config, int offsets)
{
  int stride = config.point_stride;
  if (stride == 0)
  {
    stride = 1;
    while (stride < 8 && (offsets & (2 * stride - 1)) == 0) stride *= 2;
  }
  return stride;
}

/// Pinhole intrinsics (pixels) read off the organized cloud.
struct Intrinsics
{
  double fx = 0, cx = 0, fy = 0, cy = 0;
};

/// Intrinsics from the boundary points (x / z = (u - cx) / fx holds exactly for every pixel); an axis the
/// boundary cannot tell takes the other's focal length (or 525 for both) and its principal point from the
/// mean pixel and ray.
Intrinsics intrinsicsOf(const std::vector<BoundaryPoint>& boundary)
{
  Intrinsics k;
  double &fx = k.fx, &cx = k.cx, &fy = k.fy, &cy = k.cy;
  const bool have_fx = fitFocal(boundary, true, fx, cx);
  const bool have_fy = fitFocal(boundary, false, fy, cy);
  if (!have_fx && !have_fy)
  {
    fx = fy = 525.0;  // a face of a few pixels: any plausible focal length will do for its footprint
  }
  else if (!have_fx)
  {
    fx = fy;
  }
  else if (!have_fy)
  {
    fy = fx;
  }
  if (!have_fx || !have_fy)
  {
    // The principal point from the mean pixel and ray of the boundary, for the focal length in use.
    double su = 0, sv = 0, sa = 0, sb = 0;
    for (const BoundaryPoint& b : boundary)
    {
      su += b.u;
      sv += b.v;
      sa += b.p.x() / b.p.z();
      sb += b.p.y() / b.p.z();
    }
    const double nb = static_cast<double>(boundary.size());
    if (!have_fx) cx = (su - fx * sa) / nb;
    if (!have_fy) cy = (sv - fy * sb) / nb;
  }
  return k;
}

/// Plane coordinates: origin c0 at the face's centroid, orthonormal e1, e2 with e1 x e2 = n.
struct PlaneFrame
{
  Eigen::Vector3d n, e1, e2, c0;

  PlaneFrame(const Eigen::Vector3d& normal, const Eigen::Vector3d& centroid) : n(normal), c0(centroid)
  {
    int least = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(n[k]) < std::abs(n[least])) least = k;
    e1 = n.cross(Eigen::Vector3d::Unit(least)).normalized();
    e2 = n.cross(e1);
  }
  /// A plane direction in 3D.
  Eigen::Vector3d to3(const Eigen::Vector2d& q) const { return e1 * q.x() + e2 * q.y(); }
};

/// Plane coordinates and edge band of every boundary point; `projected`: the row extremes' plane
/// coordinates (the hull's input).
void projectBoundary(std::vector<BoundaryPoint>& boundary, std::size_t n_row_extremes, const PlaneFrame& frame,
                     double f_mean, int stride, const AxisSearchConfig& config, std::vector<cv::Point2f>& projected)
{
  const Eigen::Vector3d& n = frame.n;
  projected.resize(n_row_extremes);
  for (std::size_t i = 0; i < boundary.size(); ++i)
  {
    BoundaryPoint& b = boundary[i];
    const Eigen::Vector3d d = b.p.cast<double>() - frame.c0;
    b.q = Eigen::Vector2d(d.dot(frame.e1), d.dot(frame.e2));
    if (i < n_row_extremes) projected[i] = cv::Point2f(static_cast<float>(b.q.x()), static_cast<float>(b.q.y()));
    // Footprint of a pixel on the plane, stretched by the slant (clamped at 70 deg).
    const double cos_incidence = std::max(0.35, std::abs(n.dot(b.p.cast<double>().normalized())));
    b.band = config.edge_band_px * stride * b.p.z() / f_mean / cos_incidence;
  }
}

/// Convex hull of the projected points, as points.
std::vector<cv::Point2f> hullOf(const std::vector<cv::Point2f>& projected)
{
  std::vector<int> hull_index;
  cv::convexHull(projected, hull_index);
  std::vector<cv::Point2f> hull(hull_index.size());
  for (std::size_t i = 0; i < hull_index.size(); ++i) hull[i] = projected[hull_index[i]];
  return hull;
}

/// The sides of the minimum-area rectangle.
Sides sidesOf(const Rectangle2D& optimum)
{
  Sides sides;
  sides.setAxis(optimum.axis_u);
  const double cu = optimum.center.dot(sides.a), cv_ = optimum.center.dot(sides.b);
  sides.s[0] = cu + 0.5 * optimum.extents.x();
  sides.s[1] = cu - 0.5 * optimum.extents.x();
  sides.s[2] = cv_ + 0.5 * optimum.extents.y();
  sides.s[3] = cv_ - 0.5 * optimum.extents.y();
  return sides;
}

/// Per side, at its midpoint: the image-space outward normal, how many pixels one metre outwards moves the
/// side, and the pixel step of the probes (the normal rounded to an axis).
struct SideImage
{
  Eigen::Vector2d step[4];
  double px_per_m[4];
  Eigen::Vector2d image_normal[4];
};

SideImage sideImageOf(const Sides& sides, const PlaneFrame& frame, double fx, double fy)
{
  SideImage out;
  const Eigen::Vector2d outward2[4] = {sides.a, -sides.a, sides.b, -sides.b};
  for (int k = 0; k < 4; ++k)
  {
    // Image-space normal of side k at its midpoint and how many pixels one metre outwards moves it.
    const double mid_other = k < 2 ? 0.5 * (sides.s[2] + sides.s[3]) : 0.5 * (sides.s[0] + sides.s[1]);
    const Eigen::Vector2d mid2 = k < 2 ? Eigen::Vector2d(sides.s[k] * sides.a + mid_other * sides.b)
                                       : Eigen::Vector2d(mid_other * sides.a + sides.s[k] * sides.b);
    const Eigen::Vector3d p = frame.c0 + frame.to3(mid2);
    Eigen::Matrix<double, 2, 3> jac;
    jac << fx / p.z(), 0.0, -fx * p.x() / (p.z() * p.z()), 0.0, fy / p.z(), -fy * p.y() / (p.z() * p.z());
    const Eigen::Vector2d g_out = jac * frame.to3(outward2[k]);
    const Eigen::Vector2d g_along = jac * frame.to3(k < 2 ? sides.b : sides.a);
    Eigen::Vector2d m(-g_along.y(), g_along.x());
    m = m.norm() > 0.0 ? Eigen::Vector2d(m.normalized()) : Eigen::Vector2d(g_out.normalized());
    if (m.dot(g_out) < 0.0) m = -m;
    out.image_normal[k] = m;
    out.px_per_m[k] = std::max(1e-6, m.dot(g_out));
    out.step[k] = std::abs(m.x()) >= std::abs(m.y()) ? Eigen::Vector2d(m.x() > 0 ? 1 : -1, 0)
                                                     : Eigen::Vector2d(0, m.y() > 0 ? 1 : -1);
  }
  return out;
}

/// Pixels without depth the occlusion probe steps over to the first valid one beyond.
constexpr int kInvalidBandPx = 4;

/// Per side, how many of its supporting boundary pixels lie at the image border, are occluded, or look
/// onto a fold.
struct SideEvidence
{
  int border[4] = {0, 0, 0, 0}, occluded[4] = {0, 0, 0, 0}, fold[4] = {0, 0, 0, 0};
};

/// Which boundary pixels support which side (out.side_support, out.edge_rms), and per boundary pixel a
/// probe a few pixels outwards tells what lies beyond the side: the image border (cut), something closer
/// (occluded: cut), a surface just behind the plane (a fold: the neighbouring face of the same box, where
/// the mask was not eroded), or background (the mask's outer edge, eroded).
SideEvidence probeSides(const CloudView& cloud, const detail::PointReader& reader,
                        const std::vector<BoundaryPoint>& boundary, const Sides& sides, const SideImage& image,
                        const Eigen::Vector3d& n, double face_offset, double f_mean, int stride,
                        const AxisSearchConfig& config, FaceRectangle& out)
{
  const int w = cloud.width, h = cloud.height;
  SideEvidence ev;
  int *const border = ev.border, *const occluded = ev.occluded, *const fold = ev.fold;
  const Eigen::Vector2d* const step = image.step;
  double sum_d2 = 0.0;
  int n_support = 0;
  // The outermost kept pixel of a strided segment can lie stride - 1 pixels short of the mask's edge (and of the
  // image border): a probe that does not reach that far lands on the face itself, and every row of a side misses
  // the occluder alike.
  const int probe = config.mask_erode_px + config.occlusion_probe_px + stride - 1;
  const int fold_probe = config.mask_erode_px + 3 * config.occlusion_probe_px;
  const int margin = config.border_margin_px + stride - 1;
  const Eigen::Vector3f nf = n.cast<float>();
  const float offset = static_cast<float>(face_offset);
  const auto inImage = [&](int u, int v) { return u >= 0 && v >= 0 && u < w && v < h; };
  for (const BoundaryPoint& b : boundary)
  {
    double dist;
    const int k = sides.assign(b, dist);
    if (k < 0) continue;
    ++out.side_support[k];
    sum_d2 += dist * dist;
    ++n_support;
    if (b.u <= margin || b.v <= margin || b.u >= w - 1 - margin || b.v >= h - 1 - margin)
    {
      ++border[k];
      continue;
    }
    const int su = static_cast<int>(step[k].x()), sv = static_cast<int>(step[k].y());
    // The first valid pixel from the probe on: a depth camera leaves a band without depth along an occluder's edge
    // (the stereo shadow, mixed pixels), a few pixels wide.
    bool nearer = false;
    for (int d = probe; d <= probe + kInvalidBandPx && inImage(b.u + su * d, b.v + sv * d); ++d)
    {
      const Eigen::Vector3f q = reader.pixel(b.u + su * d, b.v + sv * d);
      if (!detail::usable(q)) continue;
      const double margin_m = std::max(config.occlusion_margin_m, config.occlusion_margin_rel * b.p.z());
      nearer = q.z() < b.p.z() - margin_m;
      break;
    }
    if (nearer)
    {
      ++occluded[k];
      continue;
    }
    if (inImage(b.u + su * fold_probe, b.v + sv * fold_probe))
    {
      // A fold puts the probe behind the plane by at least its distance in pixels times the pixel size
      // (the neighbouring face recedes from the edge); a coplanar neighbour box or noise keeps it near 0.
      const Eigen::Vector3f q = reader.pixel(b.u + su * fold_probe, b.v + sv * fold_probe);
      const float behind = -(nf.dot(q) + offset);
      const float expected = static_cast<float>(fold_probe * b.p.z() / f_mean);
      if (detail::usable(q) && behind > 0.5f * expected && behind < 0.3f) ++fold[k];
    }
  }
  out.edge_rms = n_support > 0 ? std::sqrt(sum_d2 / n_support) : 0.0;
  return ev;
}

/// Marks the cut sides (out.side_cut) and moves every side not at the image border outwards by the mask
/// erosion (except at a fold) and the half-pixel discretisation, converted to metres along the plane.
void restoreEdges(const SideEvidence& ev, const SideImage& image, int stride, const AxisSearchConfig& config,
                  Sides& sides, FaceRectangle& out)
{
  for (int k = 0; k < 4; ++k)
  {
    const int support = out.side_support[k];
    out.side_cut[k] = support > 0 && ev.border[k] + ev.occluded[k] >= config.cut_fraction * support;
    const bool folded = support > 0 && 2 * ev.fold[k] >= support;
    out.side_bound[k] = out.side_cut[k] ? (ev.border[k] >= ev.occluded[k] ? Bound::kBorder : Bound::kOccluded)
                                        : (folded ? Bound::kFold : Bound::kEdge);
    if (support > 0 && ev.border[k] >= config.cut_fraction * support) continue;  // nothing to add at the border
    // Add back the erosion (square kernel: r * (|m_x| + |m_y|) pixels along the image normal), except at a
    // fold, and the half-pixel discretisation, converted to metres along the plane.
    const Eigen::Vector2d& m = image.image_normal[k];
    const double shift_px = (folded ? 0.0 : config.mask_erode_px * (std::abs(m.x()) + std::abs(m.y()))) +
                            stride * config.pixel_bias_px * std::max(std::abs(m.x()), std::abs(m.y()));
    sides.s[k] += (k % 2 == 0 ? 1.0 : -1.0) * shift_px / image.px_per_m[k];
  }
}

/// The 3D rectangle from the sides (axis_u along the longer side, side_cut and side_support reordered to
/// match), its key points, corners and hull. Returns the shorter side's length.
double writeRectangle(const Sides& sides, const PlaneFrame& frame, const std::vector<cv::Point2f>& hull, double f_mean,
                      FaceRectangle& out)
{
  double lu = sides.s[0] - sides.s[1], lv = sides.s[2] - sides.s[3];
  Eigen::Vector2d a2 = sides.a, b2 = sides.b;
  int map[4] = {0, 1, 2, 3};  // new side -> old side
  if (lv > lu)
  {
    // u' = b, v' = -a keeps (u', v', n) right-handed; +u' = old +v, -u' = old -v, +v' = old -u, -v' = old +u.
    std::swap(lu, lv);
    const Eigen::Vector2d old_a = a2;
    a2 = b2;
    b2 = -old_a;
    map[0] = 2;
    map[1] = 3;
    map[2] = 1;
    map[3] = 0;
  }
  const std::array<bool, 4> cut = out.side_cut;
  const std::array<Bound, 4> bound = out.side_bound;
  const std::array<int, 4> support = out.side_support;
  for (int k = 0; k < 4; ++k)
  {
    out.side_cut[k] = cut[map[k]];
    out.side_bound[k] = bound[map[k]];
    out.side_support[k] = support[map[k]];
  }
  const Eigen::Vector3d& c0 = frame.c0;
  const Eigen::Vector2d center2 = 0.5 * (sides.s[0] + sides.s[1]) * sides.a + 0.5 * (sides.s[2] + sides.s[3]) * sides.b;
  out.center = c0 + frame.to3(center2);
  out.axis_u = frame.to3(a2).normalized();
  out.axis_v = frame.n.cross(out.axis_u).normalized();
  out.extents = Eigen::Vector2d(lu, lv);
  const Eigen::Vector3d hu = 0.5 * lu * out.axis_u, hv = 0.5 * lv * out.axis_v;
  out.key_points = {{out.center + hu, out.center - hu, out.center + hv, out.center - hv, out.center}};
  out.corners = {{out.center + hu + hv, out.center - hu + hv, out.center - hu - hv, out.center + hu - hv}};
  out.hull.resize(hull.size());
  for (std::size_t i = 0; i < hull.size(); ++i) out.hull[i] = c0 + frame.to3(Eigen::Vector2d(hull[i].x, hull[i].y));
  out.pixel_size_m = out.center.z() / f_mean;
  return lv;
}

/// Inliers per pixel of the rectangle's image (its corners projected with the intrinsics read off the
/// cloud; shoelace area). 1 for a face whose every pixel is an inlier.
double fillRatio(const FaceRectangle& out, const Intrinsics& intr, int stride, std::size_t n_inliers)
{
  const double fx = intr.fx, fy = intr.fy, cx = intr.cx, cy = intr.cy;
  double area_px = 0.0;
  for (int k = 0; k < 4; ++k)
  {
    const Eigen::Vector3d& a = out.corners[k];
    const Eigen::Vector3d& b = out.corners[(k + 1) % 4];
    if (!(a.z() > 0.0) || !(b.z() > 0.0)) continue;
    const double ua = fx * a.x() / a.z() + cx, va = fy * a.y() / a.z() + cy;
    const double ub = fx * b.x() / b.z() + cx, vb = fy * b.y() / b.z() + cy;
    area_px += ua * vb - ub * va;
  }
  area_px = 0.5 * std::abs(area_px);
  const double per_inlier = static_cast<double>(stride) * stride;
  return area_px > 0.0 ? per_inlier * n_inliers / area_px : 0.0;
}

/// out with a failure status.
FaceRectangle failed(FaceRectangle out, FitStatus status, const char* message)
{
  out.status = status;
  out.message = message;
  return out;
}
}  // namespace

FaceRectangle searchAxes(const CloudView& cloud, const PlaneFace& face, const AxisSearchConfig& config)
{
  const std::string config_problem = config.validate();
  if (!config_problem.empty()) throw ConfigError("axis_search", config_problem);
  FaceRectangle out;
  out.normal = face.normal;
  out.n_inliers = static_cast<int>(face.inliers.size());
  out.plane_rms = face.rms;
  const std::string cloud_problem = cloud.validate();
  if (!cloud_problem.empty())
  {
    out.status = FitStatus::kInvalidInput;
    out.message = "cloud: " + cloud_problem;
    return out;
  }
  if (face.inliers.size() < 3 || !(std::abs(face.normal.norm() - 1.0) < 1e-3))
    return failed(out, FitStatus::kDegenerate, "face has fewer than 3 inliers or no unit normal");

  const detail::PointReader reader(cloud);
  AxisScratch& scratch = detail::threadScratch<AxisScratch>();
  const std::vector<BoundaryPoint>& boundary = scratch.boundary;
  int offsets = 0;
  const std::size_t n_row_extremes = boundaryPixels(cloud, reader, face.inliers, scratch, offsets);
  const int stride = strideOf(config, offsets);
  if (boundary.size() < 3) return failed(out, FitStatus::kDegenerate, "face has fewer than 3 valid boundary pixels");

  const Intrinsics intr = intrinsicsOf(boundary);
  out.fx = intr.fx;
  out.fy = intr.fy;

  // The minimum-area rectangle of the boundary's hull in plane coordinates, its sides refined to the edges.
  const PlaneFrame frame(face.normal, face.centroid);
  const double f_mean = 0.5 * (intr.fx + intr.fy);
  projectBoundary(scratch.boundary, n_row_extremes, frame, f_mean, stride, config, scratch.projected);
  const std::vector<cv::Point2f> hull = hullOf(scratch.projected);
  const Rectangle2D optimum = rectangleOf(cv::minAreaRect(hull));
  if (!(optimum.extents.y() > 0.0)) return failed(out, FitStatus::kDegenerate, "face inliers are collinear");
  Sides sides = sidesOf(optimum);
  if (config.refine_edges)
    for (int it = 0; it < 2; ++it)
      refineSides(boundary, sides, scratch.side_of, scratch.coords);  // the second rarely moves it

  // Which boundary pixels support which side; cut (image border) / occluded ones; edge residual; then the
  // sides moved out by what the mask erosion took.
  const SideImage image = sideImageOf(sides, frame, intr.fx, intr.fy);
  const SideEvidence evidence =
      probeSides(cloud, reader, boundary, sides, image, frame.n, face.offset, f_mean, stride, config, out);
  restoreEdges(evidence, image, stride, config, sides, out);

  const double lv = writeRectangle(sides, frame, hull, f_mean, out);
  out.fill_ratio = fillRatio(out, intr, stride, face.inliers.size());
  if (!(lv > 0.0) || !out.center.allFinite())
  {
    out.status = FitStatus::kDegenerate;
    out.message = "degenerate rectangle after edge refinement";
  }
  return out;
}

}  // namespace core
}  // namespace substation_perception
