/// \file
/// \brief Ray-solid intersections in the solid's own frame (private to the core; inline for the render loop).
///
/// The ray is o + t * d with d not necessarily unit, so t is in units of d: the renderer passes the
/// camera ray scaled to z = 1 and gets the depth directly.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace substation_perception
{
namespace core
{
namespace raycast
{
constexpr double kMiss = std::numeric_limits<double>::infinity();

/// \brief Face codes: box 2 * axis + (1 when the normal is +axis); cylinder below.
enum CylinderFace
{
  kCylinderSide = 0,
  kCylinderTop = 1,
  kCylinderBottom = 2
};

/// \brief Slab test against the box |p_i| <= h_i. Returns the entry t (> 0), or kMiss when the ray misses or
/// starts inside the box (a camera inside a solid sees nothing of it).
inline double intersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h, int* face)
{
  double t_near = -kMiss;
  double t_far = kMiss;
  int axis = 0;
  for (int a = 0; a < 3; ++a)
  {
    // d[a] == 0 gives +-inf here, so the slab holds the ray everywhere or nowhere, as it should.
    const double inv = 1.0 / d[a];
    double t0 = (-h[a] - o[a]) * inv;
    double t1 = (h[a] - o[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near)
    {
      t_near = t0;
      axis = a;
    }
    if (t1 < t_far) t_far = t1;
  }
  if (t_near > t_far || t_near <= 0.0) return kMiss;
  *face = 2 * axis + (d[axis] < 0.0 ? 1 : 0);
  return t_near;
}

/// \brief Outward unit normal of a box face code, in the box frame.
inline Eigen::Vector3d boxFaceNormal(int face)
{
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[face / 2] = (face & 1) ? 1.0 : -1.0;
  return n;
}

/// \brief Cylinder of radius r about the local z axis, |z| <= hz: side (analytic quadratic) and caps.
inline double intersectCylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double hz, int* face)
{
  double best = kMiss;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-18)
  {
    const double b = o.x() * d.x() + o.y() * d.y();
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0.0)
    {
      const double t = (-b - std::sqrt(disc)) / a;
      if (t > 0.0 && std::abs(o.z() + t * d.z()) <= hz)
      {
        best = t;
        *face = kCylinderSide;
      }
    }
  }
  // Only the cap on the origin's side can be an entry; from within the slab the side is always hit first.
  if (d.z() != 0.0 && std::abs(o.z()) > hz)
  {
    const double cap = o.z() > 0.0 ? hz : -hz;
    const double t = (cap - o.z()) / d.z();
    if (t > 0.0 && t < best)
    {
      const double x = o.x() + t * d.x();
      const double y = o.y() + t * d.y();
      if (x * x + y * y <= r * r)
      {
        best = t;
        *face = cap > 0.0 ? kCylinderTop : kCylinderBottom;
      }
    }
  }
  return best;
}

/// \brief Outward unit normal of a cylinder at local point p on face `face`.
inline Eigen::Vector3d cylinderNormal(const Eigen::Vector3d& p, int face)
{
  if (face == kCylinderTop) return Eigen::Vector3d::UnitZ();
  if (face == kCylinderBottom) return -Eigen::Vector3d::UnitZ();
  const double n = std::sqrt(p.x() * p.x() + p.y() * p.y());
  return n > 0.0 ? Eigen::Vector3d(p.x() / n, p.y() / n, 0.0) : Eigen::Vector3d::UnitX();
}

}  // namespace raycast
}  // namespace core
}  // namespace substation_perception
