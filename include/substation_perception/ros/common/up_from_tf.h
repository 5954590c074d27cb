/// \file
/// \brief Up in a camera's frame from tf: the +z of a frame that is level (map, odom, base_footprint), for the stages
/// that use gravity (the DepthSegmenter's floor test, CuboidPose's upright enclosures).
#pragma once

#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/common/keyed_throttle.h"

#include <std_msgs/Header.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Core>

#include <memory>
#include <string>

namespace substation_perception
{
class UpFromTf
{
public:
  /// \brief Listens to tf when up_frame is not empty; `user` starts the warnings ("CuboidPose").
  void start(const std::string& up_frame, const std::string& user);
  bool enabled() const { return !up_frame_.empty(); }
  const std::string& frame() const { return up_frame_; }

  /// \brief Up (unit) in header.frame_id, or zero without ~up_frame or when tf lacks the transform (one throttled
  /// warning naming both frames and what is done without it: `without`). Never waits for tf: the stamp's
  /// transform when tf has it, else the newest (up turns little between the two).
  Eigen::Vector3d at(const std_msgs::Header& header, const char* without);
  /// \brief The rotation of up_frame in header.frame_id (R_cam_fixed), as at() finds it; false (with the same
  /// throttled warning) without ~up_frame or the transform.
  bool rotation(const std_msgs::Header& header, const char* without, Eigen::Matrix3d* R_cam_fixed);
  /// \brief One tf lookup for a frame's fit: for upright enclosures (pose->upright with ~up_frame) pose->up from it, a
  /// frame tf cannot place fitted without the prior (upright cleared); without ~up_frame pose->up stays the camera
  /// held level. R_cam_fixed (optional) gets up_frame's rotation in the camera frame. True when tf placed the frame.
  bool applyTo(const std_msgs::Header& header, core::CuboidPoseConfig* pose, Eigen::Matrix3d* R_cam_fixed = nullptr);

private:
  std::string up_frame_, user_;
  std::unique_ptr<tf2_ros::Buffer> buffer_;
  std::unique_ptr<tf2_ros::TransformListener> listener_;
  KeyedThrottle throttle_;
};

}  // namespace substation_perception
