// A simulated frame of a scene file for the BoxDepth tests and benchmark: rendered cloud, the
// equipment label image, detections and ground truth (equipment.h).
#pragma once

#include "substation_perception/depth/box_depth.h"
#include "substation_perception/sim/equipment.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <cstdint>
#include <string>
#include <vector>

namespace box_depth_test
{
namespace core = substation_perception::core;

struct Frame
{
  core::CameraIntrinsics intrinsics;
  std::vector<float> points;
  std::vector<std::uint16_t> labels;            ///< enclosures only
  std::vector<std::uint16_t> equipment_labels;  ///< equipment only
  std::vector<core::EquipmentTruth, Eigen::aligned_allocator<core::EquipmentTruth>> truth;
  std::vector<core::Detection2D> detections;

  core::CloudView cloud() const
  {
    core::CloudView v = core::CloudView::packedXyz(points.data(), intrinsics.width, intrinsics.height);
    return v;
  }
  core::LabelView mask() const
  {
    core::LabelView v;
    v.data = reinterpret_cast<const std::uint8_t*>(equipment_labels.data());
    v.width = intrinsics.width;
    v.height = intrinsics.height;
    v.step = 2 * intrinsics.width;
    v.bytes_per_pixel = 2;
    return v;
  }
  const core::EquipmentTruth* find(const std::string& name) const
  {
    for (const auto& t : truth)
      if (t.name == name) return &t;
    return nullptr;
  }
};

/// Renders frame `frame_index` of a scene file at time t with the default D435i-like noise model.
inline Frame renderScene(const std::string& scene_file, std::uint64_t seed = 1, std::uint64_t frame_index = 0,
                         double t = 0.0)
{
  Frame f;
  const core::Scene scene = core::loadScene(scene_file);
  core::SceneRenderer renderer(scene, f.intrinsics, core::DepthNoiseModel(), seed);
  const std::size_t n = static_cast<std::size_t>(f.intrinsics.width) * f.intrinsics.height;
  f.points.assign(4 * n, 0.0f);
  f.labels.assign(n, 0);
  f.equipment_labels.assign(n, 0);
  core::FrameBuffers buffers;
  buffers.points = f.points.data();
  buffers.labels = f.labels.data();
  const Eigen::Isometry3d T_map_cam = scene.camera_path.poseAt(t);
  renderer.render(T_map_cam, frame_index, buffers);
  f.truth = core::splitEquipment(renderer, T_map_cam, f.labels.data(), f.equipment_labels.data(), 1);
  for (const auto& t : f.truth) f.detections.push_back(t.detection);
  return f;
}

}  // namespace box_depth_test
