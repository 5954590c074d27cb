/// \file
/// \brief Pinhole camera intrinsics (no distortion), as in a sensor_msgs/CameraInfo K matrix.
#pragma once

#include <Eigen/Core>

#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Pinhole intrinsics of a width x height image; REP-103 optical frame (x right, y down, z forward).
struct CameraIntrinsics
{
  int width = 640;
  int height = 480;
  // RealSense D435i colour stream at 640x480 (typical factory calibration).
  double fx = 615.0;
  double fy = 615.0;
  double cx = 319.5;
  double cy = 239.5;

  /// \brief Empty when usable, else a message naming the bad field.
  std::string validate() const;

  /// \brief Unit-less ray direction (z = 1) through pixel centre (u, v).
  Eigen::Vector3d ray(double u, double v) const { return Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0); }

  /// \brief Projects a point in the camera frame (z > 0) to pixel coordinates.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const
  {
    return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
  }
};

}  // namespace core
}  // namespace substation_perception
