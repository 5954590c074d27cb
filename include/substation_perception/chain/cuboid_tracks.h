/// \file
/// \brief CuboidTracks: per instance id, the last pose's rotation and whether it rested on a decided face, so that the
/// next frames keep its canonical equivalent and, where their sides fit several faces, its face (evidence over
/// frames; CuboidPose's track).
#pragma once

#include "substation_perception/chain/cuboid_pose.h"

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
class CuboidTracks
{
public:
  explicit CuboidTracks(double timeout_s = 1.0) : timeout_s_(timeout_s) {}

  /// \brief estimateCuboid() with the id's track as its reference, then the track updated from a usable result.
  /// R_cam_fixed: the rotation of a fixed frame (tf's ~up_frame) in this camera frame; the tracks are kept in that
  /// frame so that they follow the camera's turns. nullptr: kept in the camera frame. A track of another class, older
  /// than the timeout or kept in the other kind of frame is not used.
  CuboidEstimate estimate(std::uint16_t id, const std::string& class_name, double stamp_s,
                          const std::vector<FaceRectangle>& faces, const Eigen::Vector3d* dimensions,
                          const CuboidPoseConfig& config, const Eigen::Matrix3d* R_cam_fixed);

  void clear() { tracks_.clear(); }

private:
  struct Track
  {
    std::string class_name;
    Eigen::Matrix3d rotation;  ///< R_cam_box, or R_fixed_box when in_fixed
    double stamp_s;
    bool decided;  ///< the rotation rests on a face the sides decided (in that frame or an earlier one)
    bool in_fixed;
  };

  double timeout_s_;
  std::map<std::uint16_t, Track> tracks_;
};

}  // namespace core
}  // namespace substation_perception
