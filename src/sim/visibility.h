/// \file
/// \brief The nearest surface seen through every pixel of a frame (private to the core).
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/sim/scene.h"

#include <Eigen/Geometry>

#include <cstdint>

namespace substation_perception
{
namespace core
{
namespace visibility
{
constexpr std::int32_t kHitFloor = -1;
constexpr std::int32_t kHitNone = -2;

/// \brief Per-pixel buffers (width * height each) the pass writes.
struct HitBuffers
{
  float* depth = nullptr;          ///< depth z (optical axis) of the nearest hit; +inf where none
  std::int32_t* object = nullptr;  ///< index into Scene::objects, kHitFloor or kHitNone
  std::uint8_t* face = nullptr;    ///< face code of the hit (raycast.h); floor: 0
};

/// \brief Casts the ray through every pixel centre of the camera at T_map_cam (optical frame) and keeps the
/// nearest hit. Noise-free; allocates only a small per-object table.
void castPixelRays(const Scene& scene, const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& T_map_cam,
                   const HitBuffers& out);

}  // namespace visibility
}  // namespace core
}  // namespace substation_perception
