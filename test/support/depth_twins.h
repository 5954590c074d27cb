/// \file
/// \brief A 4-float cloud's depths as a driver's 16UC1 depth image (mm), and the XYZ cloud back-projected from those
/// millimetres (what depth_image_proc publishes): the two inputs the depth-image tests and bench compare.
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/common/cloud_view.h"

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace substation_perception
{
namespace core
{
struct DepthTwins
{
  CameraIntrinsics camera;
  std::vector<std::uint16_t> mm;  ///< 16UC1, 0 = no return
  std::vector<float> cloud;       ///< x, y, z, pad a pixel from mm (NaN where 0)

  CloudView u16() const
  {
    return CloudView::depthImage(mm.data(), camera.width, camera.height, 2 * camera.width,
                                 CloudView::Encoding::depth_u16, static_cast<float>(camera.fx),
                                 static_cast<float>(camera.fy), static_cast<float>(camera.cx),
                                 static_cast<float>(camera.cy));
  }
  CloudView xyz() const { return CloudView::packedXyz(cloud.data(), camera.width, camera.height); }
};

/// \brief `points`: x, y, z, pad (4 floats) a pixel of camera's grid.
inline DepthTwins makeDepthTwins(const float* points, const CameraIntrinsics& camera)
{
  DepthTwins t;
  t.camera = camera;
  const std::size_t n = static_cast<std::size_t>(camera.width) * camera.height;
  t.mm.resize(n);
  for (std::size_t i = 0; i < n; ++i) t.mm[i] = toMillimetres(points[4 * i + 2]);
  t.cloud.assign(4 * n, std::numeric_limits<float>::quiet_NaN());
  const CloudView depth = t.u16();
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3f p = depth.point(static_cast<int>(i));
    std::memcpy(&t.cloud[4 * i], p.data(), 3 * sizeof(float));
  }
  return t;
}

}  // namespace core
}  // namespace substation_perception
