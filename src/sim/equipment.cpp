/// \file
/// \brief splitEquipment(): equipment detections, label image and ground-truth distances (equipment.h).
#include "substation_perception/sim/equipment.h"

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
std::vector<const SceneObject*> equipmentObjects(const Scene& scene)
{
  std::vector<const SceneObject*> result;
  for (const SceneObject& o : scene.objects)
    if (o.instance_id > 0 && o.equipment) result.push_back(&o);
  return result;
}

std::vector<EquipmentTruth, Eigen::aligned_allocator<EquipmentTruth>> splitEquipment(
    const SceneRenderer& renderer, const Eigen::Isometry3d& T_map_cam, std::uint16_t* labels,
    std::uint16_t* equipment_labels, int truth_stride, double max_incidence_deg)
{
  const double min_cos = std::cos(max_incidence_deg * M_PI / 180.0);
  const Scene& scene = renderer.scene();
  const CameraIntrinsics& K = renderer.intrinsics();
  std::vector<int> slot_of_id;
  std::vector<EquipmentTruth, Eigen::aligned_allocator<EquipmentTruth>> truth;
  for (const SceneObject* o : equipmentObjects(scene))
  {
    if (slot_of_id.size() <= o->instance_id) slot_of_id.resize(o->instance_id + 1u, -1);
    slot_of_id[o->instance_id] = static_cast<int>(truth.size());
    EquipmentTruth t;
    t.detection.id = o->instance_id;
    t.detection.class_name = o->class_name;
    t.name = o->name;
    truth.push_back(t);
  }
  const std::size_t n = static_cast<std::size_t>(K.width) * K.height;
  if (equipment_labels != nullptr) std::fill(equipment_labels, equipment_labels + n, std::uint16_t(0));
  if (truth.empty() || labels == nullptr) return {};

  std::vector<int> u0(truth.size(), K.width), u1(truth.size(), -1), v0(truth.size(), K.height), v1(truth.size(), -1);
  std::vector<std::vector<float>> ranges(truth.size());
  std::vector<int> hits(truth.size(), 0);
  const int stride = std::max(1, truth_stride);
  for (int v = 0; v < K.height; ++v)
  {
    std::uint16_t* row = labels + static_cast<std::size_t>(v) * K.width;
    for (int u = 0; u < K.width; ++u)
    {
      const std::uint16_t id = row[u];
      if (id == 0 || id >= slot_of_id.size() || slot_of_id[id] < 0) continue;
      const std::size_t s = static_cast<std::size_t>(slot_of_id[id]);
      row[u] = 0;
      if (equipment_labels != nullptr) equipment_labels[static_cast<std::size_t>(v) * K.width + u] = id;
      EquipmentTruth& t = truth[s];
      ++t.visible_pixels;
      u0[s] = std::min(u0[s], u);
      u1[s] = std::max(u1[s], u);
      v0[s] = std::min(v0[s], v);
      v1[s] = std::max(v1[s], v);
      if (u % stride != 0 || v % stride != 0) continue;
      const Eigen::Vector3d dir_cam = K.ray(u, v).normalized();
      const RayHit hit = renderer.castRay(T_map_cam.translation(), T_map_cam.linear() * dir_cam);
      // Surfaces the camera cannot measure (grazing incidence: NaN in the cloud) are not part of the truth either.
      if (!hit.hit || hit.label != id || std::abs(hit.normal.dot(T_map_cam.linear() * dir_cam)) < min_cos) continue;
      ranges[s].push_back(static_cast<float>(hit.range));
      t.centroid += hit.range * dir_cam;
      ++hits[s];
    }
  }
  std::vector<EquipmentTruth, Eigen::aligned_allocator<EquipmentTruth>> visible;
  for (std::size_t s = 0; s < truth.size(); ++s)
  {
    if (truth[s].visible_pixels == 0) continue;
    EquipmentTruth t = truth[s];
    t.detection.roi_x = u0[s];
    t.detection.roi_y = v0[s];
    t.detection.roi_width = u1[s] - u0[s] + 1;
    t.detection.roi_height = v1[s] - v0[s] + 1;
    if (hits[s] > 0)
    {
      std::vector<float>& r = ranges[s];
      std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
      t.distance = r[r.size() / 2];
      t.centroid /= hits[s];
    }
    visible.push_back(t);
  }
  std::sort(visible.begin(), visible.end(),
            [](const EquipmentTruth& a, const EquipmentTruth& b) { return a.detection.id < b.detection.id; });
  return visible;
}

}  // namespace core
}  // namespace substation_perception
