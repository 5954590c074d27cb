/// \file
/// \brief Equipment of a simulated scene (the `equipment:` list, doc/simulated_camera.md) for BoxDepth:
/// its detections, a label image of its own, and the ground-truth distance of each visible object.
#pragma once

#include "substation_perception/common/detection.h"
#include "substation_perception/sim/renderer.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief What the camera sees of one equipment object in a frame.
struct EquipmentTruth
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  Detection2D detection;  ///< id, class, score 1, ROI of its visible label pixels
  std::string name;       ///< the scene object's name
  int visible_pixels = 0;
  /// Ground-truth distance: the median noise-free range of the object's visible pixels (sampled every
  /// truth_stride pixels): the true range of the middle of what the camera sees of it.
  double distance = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< noise-free centroid of those hits (camera frame)
};

/// \brief The equipment objects of a scene (instance_id > 0, equipment = true).
std::vector<const SceneObject*> equipmentObjects(const Scene& scene);

/// \brief Moves the equipment ids out of a rendered label image: `labels` keeps the enclosures only
/// (so the cuboid chain never sees equipment), `equipment_labels` (may be null; same size) gets the
/// equipment only. Returns one entry per visible equipment object, ordered by id. The ground truth
/// casts one noise-free ray per truth_stride-th pixel of each object, leaving out hits at a more grazing
/// incidence than max_incidence_deg (the noise model makes them invalid).
std::vector<EquipmentTruth, Eigen::aligned_allocator<EquipmentTruth>> splitEquipment(
    const SceneRenderer& renderer, const Eigen::Isometry3d& T_map_cam, std::uint16_t* labels,
    std::uint16_t* equipment_labels, int truth_stride = 2, double max_incidence_deg = 80.0);

}  // namespace core
}  // namespace substation_perception
