/// \file
/// \brief SceneRenderer::groundTruth(): the catalog enclosures' poses in the camera frame, and what the
/// camera sees of them (pixel count and bounding box from the label image, cut by the image border).
#include "substation_perception/sim/renderer.h"

#include <algorithm>

namespace substation_perception
{
namespace core
{
std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> SceneRenderer::groundTruth(
    const Eigen::Isometry3d& T_map_cam, const std::uint16_t* labels) const
{
  const CameraIntrinsics& K = intrinsics_;
  const Eigen::Isometry3d T_cam_map = T_map_cam.inverse();
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> truth;
  std::vector<int> slot_of_id;
  for (const SceneObject& o : scene_.objects)
  {
    if (o.instance_id == 0 || o.equipment) continue;  // equipment truth: equipment.cpp
    GroundTruthBox box;
    box.instance_id = o.instance_id;
    box.class_name = o.class_name;
    box.dimensions = o.dimensions;
    box.T_map_box = o.T_map_object;
    box.T_cam_box = T_cam_map * o.T_map_object;
    const Eigen::Vector3d half = 0.5 * o.dimensions;
    for (int c = 0; c < 8 && !box.cut_by_border; ++c)
    {
      const Eigen::Vector3d p =
          box.T_cam_box * Eigen::Vector3d((c & 1) ? half.x() : -half.x(), (c & 2) ? half.y() : -half.y(),
                                          (c & 4) ? half.z() : -half.z());
      if (p.z() <= 0.0)
      {
        box.cut_by_border = true;  // behind the camera plane: the projection is unbounded
        break;
      }
      const Eigen::Vector2d px = K.project(p);
      // The image covers [-0.5, W - 0.5] x [-0.5, H - 0.5]: pixel centres are at integer coordinates.
      box.cut_by_border = px.x() < -0.5 || px.x() > K.width - 0.5 || px.y() < -0.5 || px.y() > K.height - 0.5;
    }
    if (slot_of_id.size() <= o.instance_id) slot_of_id.resize(o.instance_id + 1u, -1);
    slot_of_id[o.instance_id] = static_cast<int>(truth.size());
    truth.push_back(box);
  }
  if (labels == nullptr) return truth;
  std::vector<int> u_min(truth.size(), K.width), u_max(truth.size(), -1), v_min(truth.size(), K.height),
      v_max(truth.size(), -1);
  for (int v = 0; v < K.height; ++v)
  {
    const std::uint16_t* row = labels + static_cast<std::size_t>(v) * K.width;
    for (int u = 0; u < K.width; ++u)
    {
      const std::uint16_t id = row[u];
      if (id == 0 || id >= slot_of_id.size() || slot_of_id[id] < 0) continue;
      const std::size_t s = static_cast<std::size_t>(slot_of_id[id]);
      ++truth[s].visible_pixels;
      u_min[s] = std::min(u_min[s], u);
      u_max[s] = std::max(u_max[s], u);
      v_min[s] = std::min(v_min[s], v);
      v_max[s] = std::max(v_max[s], v);
    }
  }
  for (std::size_t s = 0; s < truth.size(); ++s)
  {
    if (truth[s].visible_pixels == 0) continue;
    truth[s].roi_x = u_min[s];
    truth[s].roi_y = v_min[s];
    truth[s].roi_width = u_max[s] - u_min[s] + 1;
    truth[s].roi_height = v_max[s] - v_min[s] + 1;
  }
  return truth;
}

}  // namespace core
}  // namespace substation_perception
