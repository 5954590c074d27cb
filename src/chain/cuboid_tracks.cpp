#include "substation_perception/chain/cuboid_tracks.h"

namespace substation_perception
{
namespace core
{
CuboidEstimate CuboidTracks::estimate(std::uint16_t id, const std::string& class_name, double stamp_s,
                                      const std::vector<FaceRectangle>& faces, const Eigen::Vector3d* dimensions,
                                      const CuboidPoseConfig& config, const Eigen::Matrix3d* R_cam_fixed)
{
  const bool fixed = R_cam_fixed != nullptr;
  const auto it = tracks_.find(id);
  const bool usable = it != tracks_.end() && it->second.class_name == class_name && it->second.in_fixed == fixed &&
                      stamp_s - it->second.stamp_s <= timeout_s_;
  Eigen::Matrix3d reference;
  if (usable) reference = fixed ? Eigen::Matrix3d(*R_cam_fixed * it->second.rotation) : it->second.rotation;
  const CuboidEstimate e =
      estimateCuboid(faces, dimensions, config, usable ? &reference : nullptr, usable && it->second.decided);
  if (e.ok())
    tracks_[id] = Track{class_name, fixed ? Eigen::Matrix3d(R_cam_fixed->transpose() * e.rotation) : e.rotation,
                        stamp_s, e.decided, fixed};
  return e;
}

}  // namespace core
}  // namespace substation_perception
