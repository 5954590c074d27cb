/// \file
/// \brief Ray-casting renderer of a simulated scene into an organized cloud, colour and label image,
/// with a stereo RGB-D depth-noise model. ROS-free; the SimulatedCamera nodelet wraps it.
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/common/ground_truth_box.h"
#include "substation_perception/sim/scene.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Stereo depth noise (documented in doc/simulated_camera.md).
///
/// sigma_z(z) = z^2 * disparity_sigma_px / (fx * baseline_m): the error of a stereo depth
/// grows with the square of the range. Applied along the viewing ray.
struct DepthNoiseModel
{
  bool enabled = true;
  double baseline_m = 0.050;              ///< D435i stereo baseline
  double disparity_sigma_px = 0.08;       ///< subpixel disparity noise (RMS)
  double min_range_m = 0.2;               ///< closer hits are invalid (NaN)
  double max_range_m = 6.0;               ///< farther hits are invalid (NaN)
  double max_incidence_deg = 80.0;        ///< hits at a more grazing angle are invalid
  double dropout_probability = 0.005;     ///< random invalid pixels
  double flying_pixel_probability = 0.5;  ///< chance a pixel on a depth edge gets a blended depth
  double edge_jump_m = 0.05;              ///< depth step to a 4-neighbour on another surface that makes an edge

  std::string validate() const;
  /// \brief Standard deviation of the depth at range z (metres) for focal length fx (pixels).
  double sigma(double z, double fx) const { return z * z * disparity_sigma_px / (fx * baseline_m); }
};

/// \brief Result of casting a single ray (noise-free).
struct RayHit
{
  bool hit = false;
  double range = 0.0;       ///< distance along the (unit) ray
  Eigen::Vector3d point;    ///< hit point in the ray's frame
  Eigen::Vector3d normal;   ///< unit surface normal (facing the ray origin)
  int object_index = -1;    ///< index into Scene::objects, -1 = floor
  std::uint16_t label = 0;  ///< instance id of the hit object (0 = background)
};

/// \brief Caller-owned output buffers of one frame (width * height pixels each, row-major).
/// The nodelet points them straight into the message buffers it publishes, so there is no copy.
struct FrameBuffers
{
  float* points = nullptr;  ///< 4 floats per pixel: x, y, z (camera optical frame, NaN invalid), rgb packed as PCL does
  std::uint8_t* rgb = nullptr;      ///< 3 bytes per pixel (rgb8); may be null
  std::uint16_t* labels = nullptr;  ///< instance ids (0 = background), noise-free; may be null
};

/// \brief Casts one ray per pixel into a Scene and applies the DepthNoiseModel.
///
/// Not thread-safe: render() reuses per-instance scratch buffers so that it allocates nothing per frame.
/// Use one renderer per thread.
class SceneRenderer
{
public:
  /// \brief Throws ConfigError when the intrinsics or the noise model are invalid.
  SceneRenderer(const Scene& scene, const CameraIntrinsics& intrinsics, const DepthNoiseModel& noise,
                std::uint64_t seed = 1);

  /// \brief Noise-free ray from origin along unit direction dir, both in the map frame.
  RayHit castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;

  /// \brief Renders one frame seen from T_map_cam (optical frame). Deterministic for (seed, frame_index).
  void render(const Eigen::Isometry3d& T_map_cam, std::uint64_t frame_index, const FrameBuffers& out) const;

  /// \brief Ground truth of the catalog enclosures, with visibility taken from a rendered label image.
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> groundTruth(const Eigen::Isometry3d& T_map_cam,
                                                                                    const std::uint16_t* labels) const;

  const Scene& scene() const { return scene_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }

private:
  Scene scene_;
  CameraIntrinsics intrinsics_;
  DepthNoiseModel noise_;
  std::uint64_t seed_;

  // Per-pixel ray geometry and per-surface colour ramps, fixed at construction.
  std::vector<float> ray_x_;               ///< (u - cx) / fx per column
  std::vector<float> ray_y_;               ///< (v - cy) / fy per row
  std::vector<float> ray_inv_norm_;        ///< 1 / |(ray_x, ray_y, 1)| per pixel
  std::vector<std::uint32_t> color_ramp_;  ///< per object (floor last): packed sRGB at 256 lambert levels

  // Scratch of the frame being rendered (see the class comment).
  mutable std::vector<float> depth_;              ///< noise-free depth z of the nearest hit; +inf: none
  mutable std::vector<std::int32_t> hit_object_;  ///< index into scene_.objects; -1 floor, -2 nothing
  mutable std::vector<std::uint8_t> hit_face_;    ///< face code of the hit (raycast.h)
};

}  // namespace core
}  // namespace substation_perception
