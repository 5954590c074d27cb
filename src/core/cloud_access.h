/// \file
/// \brief Internal: fast in-place reads of an organized cloud by index, without a division per point.
#pragma once

#include "substation_perception/core/cloud_view.h"

#include <Eigen/Core>

#include <cmath>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace substation_perception
{
namespace core
{
namespace detail
{
/// Organized index -> (u, v). A double multiply instead of an integer division (about 5x cheaper
/// in the per-inlier loops); exact for index < 2^31 because of the +0.5.
class PixelOf
{
public:
  explicit PixelOf(int width) : width_(width), inv_width_(1.0 / width) {}
  int row(int index) const { return static_cast<int>((index + 0.5) * inv_width_); }
  void operator()(int index, int& u, int& v) const
  {
    v = row(index);
    u = index - v * width_;
  }

private:
  int width_;
  double inv_width_;
};

/// Reads x, y, z of a CloudView point by organized index. Clouds whose rows are packed
/// (row_step == width * point_step, as drivers publish them) need no row arithmetic at all.
class PointReader
{
public:
  explicit PointReader(const CloudView& cloud)
    : cloud_(cloud), pixel_(cloud.width > 0 ? cloud.width : 1), dense_(cloud.row_step == cloud.width * cloud.point_step)
  {
  }

  const std::uint8_t* pointBytes(int index) const
  {
    if (dense_) return cloud_.data + static_cast<std::size_t>(index) * cloud_.point_step;
    int u, v;
    pixel_(index, u, v);
    return pixelBytes(u, v);
  }
  const std::uint8_t* pixelBytes(int u, int v) const
  {
    return cloud_.data + static_cast<std::size_t>(v) * cloud_.row_step +
           static_cast<std::size_t>(u) * cloud_.point_step;
  }

  static float readFloat(const std::uint8_t* p)
  {
    float f;
    std::memcpy(&f, p, sizeof(float));
    return f;
  }
  Eigen::Vector3f fromBytes(const std::uint8_t* p) const
  {
    return Eigen::Vector3f(readFloat(p + cloud_.x_offset), readFloat(p + cloud_.y_offset),
                           readFloat(p + cloud_.z_offset));
  }
  Eigen::Vector3f point(int index) const { return fromBytes(pointBytes(index)); }
  Eigen::Vector3f pixel(int u, int v) const { return fromBytes(pixelBytes(u, v)); }
  float z(int index) const { return readFloat(pointBytes(index) + cloud_.z_offset); }

  const CloudView& cloud() const { return cloud_; }
  const PixelOf& pixelOf() const { return pixel_; }

private:
  const CloudView& cloud_;
  PixelOf pixel_;
  bool dense_;
};

/// True when all of p is finite and z is in front of the camera.
inline bool usable(const Eigen::Vector3f& p)
{
  // x + y + z is NaN or Inf when any coordinate is (and a - a is 0 only for a finite a); a NaN fails the
  // comparisons. z < 1e6 rejects absurd depths (flying pixels blended with "no return"). & instead of &&
  // keeps it branch-free: invalid pixels are common and unpredictable.
  const float sum = p.x() + p.y() + p.z();
  return (p.z() > 0.0f) & (p.z() < 1e6f) & (sum - sum == 0.0f);
}

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
