/// \file
/// \brief Test fixture: organized clouds + label images of boxes and planes generated in code (exact
/// pinhole ray casting, optional depth noise sigma = k z^2 along the ray). Independent of the simulator
/// so the stage tests pin down the stages alone.
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/common/cloud_view.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace testing
{
/// \brief A box in the camera frame (T_cam_box = [R | t], dims along the box axes); id 0 = not labelled.
struct SynthBox
{
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d(0, 0, 2);
  Eigen::Vector3d dims = Eigen::Vector3d(0.8, 0.6, 2.0);
  std::uint16_t id = 1;
};

/// \brief An infinite plane n.p + d = 0 in the camera frame (a floor or a wall); id 0 = background.
struct SynthPlane
{
  Eigen::Vector3d n = Eigen::Vector3d(0, 0, -1);
  double d = 4.0;
  std::uint16_t id = 0;
};

/// \brief One frame: x y z rgb floats per pixel (NaN = no hit), labels, views onto them.
struct SynthFrame
{
  CameraIntrinsics camera;
  std::vector<float> points;
  std::vector<std::uint16_t> labels;

  CloudView cloud() const
  {
    CloudView v = CloudView::packedXyz(points.data(), camera.width, camera.height);
    return v;
  }
  LabelView labelView() const
  {
    LabelView v;
    v.data = reinterpret_cast<const std::uint8_t*>(labels.data());
    v.width = camera.width;
    v.height = camera.height;
    v.step = 2 * camera.width;
    v.bytes_per_pixel = 2;
    return v;
  }
  int index(int u, int v) const { return v * camera.width + u; }
  void setLabel(int u, int v, std::uint16_t id) { labels[index(u, v)] = id; }
  void setInvalid(int u, int v)
  {
    for (int k = 0; k < 3; ++k) points[4 * index(u, v) + k] = std::numeric_limits<float>::quiet_NaN();
  }
};

/// \brief Ray parameter (z of the hit, since rays have z = 1) of the nearest hit of a box, or +inf.
inline double hitBox(const SynthBox& b, const Eigen::Vector3d& ray)
{
  const Eigen::Vector3d o = b.R.transpose() * (-b.t), d = b.R.transpose() * ray;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
  {
    const double h = 0.5 * b.dims[k];
    if (std::abs(d[k]) < 1e-12)
    {
      if (std::abs(o[k]) > h) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-h - o[k]) / d[k], c = (h - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0 > 0.0 ? t0 : std::numeric_limits<double>::infinity();
}

/// \brief Renders boxes and planes. noise_k: depth sigma = noise_k * z^2 (m; 0.0026 is a D435 at 640 px).
inline SynthFrame render(const std::vector<SynthBox>& boxes, const std::vector<SynthPlane>& planes = {},
                         double noise_k = 0.0, std::uint64_t seed = 1,
                         const CameraIntrinsics& camera = CameraIntrinsics())
{
  SynthFrame f;
  f.camera = camera;
  const int n = camera.width * camera.height;
  f.points.assign(4 * static_cast<std::size_t>(n), std::numeric_limits<float>::quiet_NaN());
  f.labels.assign(static_cast<std::size_t>(n), 0);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int v = 0; v < camera.height; ++v)
  {
    for (int u = 0; u < camera.width; ++u)
    {
      const Eigen::Vector3d ray = camera.ray(u, v);
      double best = std::numeric_limits<double>::infinity();
      std::uint16_t id = 0;
      for (const SynthBox& b : boxes)
      {
        const double t = hitBox(b, ray);
        if (t < best)
        {
          best = t;
          id = b.id;
        }
      }
      for (const SynthPlane& p : planes)
      {
        const double den = p.n.dot(ray);
        if (std::abs(den) < 1e-12) continue;
        const double t = -p.d / den;
        if (t > 0.0 && t < best)
        {
          best = t;
          id = p.id;
        }
      }
      if (!std::isfinite(best)) continue;
      const double z = best + (noise_k > 0.0 ? noise_k * best * best * gauss(rng) : 0.0);
      float* out = &f.points[4 * (static_cast<std::size_t>(v) * camera.width + u)];
      out[0] = static_cast<float>(ray.x() * z);
      out[1] = static_cast<float>(ray.y() * z);
      out[2] = static_cast<float>(z);
      out[3] = 0.0f;
      f.labels[static_cast<std::size_t>(v) * camera.width + u] = id;
    }
  }
  return f;
}

/// \brief Rotation about an axis (degrees).
inline Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double deg)
{
  return Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
}

/// \brief A box standing upright (box z = camera -y, "up") with its -y face towards the camera, turned by
/// yaw_deg about the vertical and tilted by pitch_deg towards the camera (seen from above).
inline Eigen::Matrix3d uprightFacing(double yaw_deg, double pitch_deg = 0.0)
{
  Eigen::Matrix3d base;  // columns: box x -> camera x, box y -> camera z (away), box z -> camera -y (up)
  base << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return rot(Eigen::Vector3d::UnitX(), -pitch_deg) * rot(Eigen::Vector3d::UnitY(), yaw_deg) * base;
}

/// \brief Angle between two unit vectors (degrees), sign-insensitive when `unsigned_axis`.
inline double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool unsigned_axis = false)
{
  double c = a.normalized().dot(b.normalized());
  if (unsigned_axis) c = std::abs(c);
  return std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / M_PI;
}

}  // namespace testing
}  // namespace core
}  // namespace substation_perception
