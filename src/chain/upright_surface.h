/// \file
/// \brief Internal to PlaneSegmentation: the visible surface of an upright box as one model. Two vertical faces at
/// right angles (yaw psi about up) and the level face the camera sees, each ray's depth the farthest of their planes
/// along it (a ray enters a convex box through the last face plane it crosses). Fitted where a small far box fits
/// inside one inlier band and the greedy search takes one plane across its faces.
#pragma once

#include <Eigen/Geometry>

#include <vector>

namespace substation_perception
{
namespace core
{
namespace detail
{
/// The segment's points as PlaneSegmentation gathered them: relative to `origin` (the camera sits at -origin), each
/// with its inlier band t (about 2 sigma of the depth noise at its range).
struct SurfacePoints
{
  const float *x = nullptr, *y = nullptr, *z = nullptr, *t = nullptr;
  int n = 0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

/// Up to three planes n . p + d = 0 (workspace coordinates, normals towards the camera) and how well they explain
/// the points: cost = the sum over points of min(e^2, 1), e the depth error in bands (MSAC); counts: inliers each.
struct SurfaceModel
{
  Eigen::Vector3d n[3];
  double d[3] = {0.0, 0.0, 0.0};
  int planes = 0;
  double cost = 0.0;
  int counts[3] = {0, 0, 0};
};

class UprightSurface
{
public:
  /// At most max_points of the points (an even stride), up the unit up vector.
  UprightSurface(const SurfacePoints& points, const Eigen::Vector3d& up, int max_points);

  int size() const { return m_; }  ///< points it holds
  /// The cost of given planes (their counts too), on this instance's points.
  void score(SurfaceModel& model) const;
  /// The best surface about up: a coarse yaw search, then 1 deg steps. It only has to tell which face each point is
  /// on: the faces' planes are then refitted from their own points.
  SurfaceModel fit() const;

private:
  /// The model at yaw psi (radians), offsets from `start` (the camera's distances to the planes; nullptr: each
  /// plane through the points nearest the camera along it) and `rounds` least-squares refits.
  /// count: the last pass counts each plane's inliers too.
  SurfaceModel at(double psi, int rounds, const double* start = nullptr, bool count = true) const;
  /// One pass: the cost, with count each plane's inliers, with refit the offsets that minimise the squared depth
  /// errors of the inliers.
  void pass(const double (&c)[3][3], double (&s)[3], int planes, bool refit, bool count, double& cost,
            int (&counts)[3]) const;

  // Per point, the vector to the camera in the basis (a, b, up) and z / t (depth error per unit of the ray
  // parameter, in bands); padded to 4 with points that never count.
  std::vector<float> va_, vb_, vu_, w_;
  int m_ = 0;
  Eigen::Vector3d origin_, up_, a_, b_, to_camera_;
};

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
