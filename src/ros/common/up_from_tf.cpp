#include "substation_perception/ros/common/up_from_tf.h"

#include <ros/console.h>
#include <tf2_eigen/tf2_eigen.h>

namespace substation_perception
{
void UpFromTf::start(const std::string& up_frame, const std::string& user)
{
  up_frame_ = up_frame;
  user_ = user;
  if (up_frame_.empty()) return;
  buffer_.reset(new tf2_ros::Buffer(ros::Duration(10.0)));
  listener_.reset(new tf2_ros::TransformListener(*buffer_));
}

bool UpFromTf::rotation(const std_msgs::Header& header, const char* without, Eigen::Matrix3d* R_cam_fixed)
{
  if (!buffer_) return false;
  const ros::Time when = buffer_->canTransform(header.frame_id, up_frame_, header.stamp) ? header.stamp : ros::Time();
  try
  {
    *R_cam_fixed = tf2::transformToEigen(buffer_->lookupTransform(header.frame_id, up_frame_, when)).linear();
    return true;
  }
  catch (const tf2::TransformException& e)
  {
    if (throttle_.pass("tf"))
      ROS_WARN("%s: no transform %s -> %s (%s): %s this frame", user_.c_str(), up_frame_.c_str(),
               header.frame_id.c_str(), e.what(), without);
    return false;
  }
}

Eigen::Vector3d UpFromTf::at(const std_msgs::Header& header, const char* without)
{
  Eigen::Matrix3d r;
  return rotation(header, without, &r) ? Eigen::Vector3d(r.col(2).normalized()) : Eigen::Vector3d::Zero();
}

bool UpFromTf::applyTo(const std_msgs::Header& header, core::CuboidPoseConfig* pose, Eigen::Matrix3d* R_cam_fixed)
{
  if (!enabled() || (!pose->upright && R_cam_fixed == nullptr)) return false;
  Eigen::Matrix3d r;
  const bool found =
      rotation(header, pose->upright ? "fitted without the upright prior" : "tracks in the camera frame", &r);
  if (pose->upright)
  {
    pose->upright = found;
    if (found) pose->up = r.col(2).normalized();
  }
  if (found && R_cam_fixed != nullptr) *R_cam_fixed = r;
  return found;
}

}  // namespace substation_perception
