/// \file
/// \brief Internal: fast in-place reads of an organized cloud by index, without a division per point.
#pragma once

#include "substation_perception/common/cloud_view.h"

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

/// Reads x, y, z of a CloudView point by organized index, from a cloud or a depth image alike. Clouds whose rows
/// are packed (row_step == width * point_step, as drivers publish them) need no row arithmetic at all; a depth
/// image's point is made from (u, v, depth) with the intrinsics' inverses (one branch a point, the same for the
/// whole frame, so predicted).
/// The layout is copied, not referenced: through a reference every int store of a caller's loop (an index
/// written to an output) may alias the CloudView's int fields, and the compiler reloads all of them per point.
class PointReader
{
public:
  explicit PointReader(const CloudView& cloud)
    : cloud_(&cloud),
      data_(cloud.data),
      point_step_(static_cast<std::size_t>(cloud.point_step)),
      row_step_(static_cast<std::size_t>(cloud.row_step)),
      xo_(cloud.x_offset),
      yo_(cloud.y_offset),
      zo_(cloud.z_offset),
      pixel_(cloud.width > 0 ? cloud.width : 1),
      dense_(cloud.row_step == cloud.width * cloud.point_step),
      encoding_(cloud.encoding),
      scale_(cloud.depth_scale),
      inv_fx_(cloud.fx > 0.0f ? 1.0f / cloud.fx : 0.0f),
      inv_fy_(cloud.fy > 0.0f ? 1.0f / cloud.fy : 0.0f),
      cx_(cloud.cx),
      cy_(cloud.cy)
  {
  }
  bool depthImage() const { return encoding_ != CloudView::Encoding::xyz_float32; }

  const std::uint8_t* pointBytes(int index) const
  {
    if (dense_) return data_ + static_cast<std::size_t>(index) * point_step_;
    int u, v;
    pixel_(index, u, v);
    return pixelBytes(u, v);
  }
  const std::uint8_t* pixelBytes(int u, int v) const
  {
    return data_ + static_cast<std::size_t>(v) * row_step_ + static_cast<std::size_t>(u) * point_step_;
  }

  static float readFloat(const std::uint8_t* p)
  {
    float f;
    std::memcpy(&f, p, sizeof(float));
    return f;
  }
  /// The depth (m) in a depth image's pixel bytes; NaN where invalid (0 in 16UC1; NaN, inf, <= 0 in 32FC1).
  float depthFromBytes(const std::uint8_t* p) const
  {
    return decodeDepth(p, encoding_ == CloudView::Encoding::depth_u16, scale_);
  }
  /// The point whose bytes start at p, at pixel (u, v) (the pixel makes a depth image's x and y).
  Eigen::Vector3f fromBytes(const std::uint8_t* p, int u, int v) const
  {
    if (depthImage())
    {
      const float z = depthFromBytes(p);
      return Eigen::Vector3f((static_cast<float>(u) - cx_) * z * inv_fx_, (static_cast<float>(v) - cy_) * z * inv_fy_,
                             z);
    }
    return Eigen::Vector3f(readFloat(p + xo_), readFloat(p + yo_), readFloat(p + zo_));
  }
  Eigen::Vector3f point(int index) const
  {
    if (!depthImage()) return fromBytes(pointBytes(index), 0, 0);
    int u, v;
    pixel_(index, u, v);
    return fromBytes(pixelBytes(u, v), u, v);
  }
  Eigen::Vector3f pixel(int u, int v) const { return fromBytes(pixelBytes(u, v), u, v); }
  float z(int index) const
  {
    const std::uint8_t* p = pointBytes(index);
    return depthImage() ? depthFromBytes(p) : readFloat(p + zo_);
  }

  const CloudView& cloud() const { return *cloud_; }
  const PixelOf& pixelOf() const { return pixel_; }

private:
  const CloudView* cloud_;
  const std::uint8_t* data_;
  std::size_t point_step_, row_step_;
  int xo_, yo_, zo_;
  PixelOf pixel_;
  bool dense_;
  CloudView::Encoding encoding_;
  float scale_, inv_fx_, inv_fy_, cx_, cy_;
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
