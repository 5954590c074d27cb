/// \file
/// \brief Conversions between the ROS-free core and ROS messages, and in-place views of incoming messages.
#pragma once

#include "substation_perception/common/cloud_view.h"
#include "substation_perception/common/detection.h"
#include "substation_perception/common/ground_truth_box.h"

#include <substation_perception/Cuboid.h>
#include <substation_perception/Detection.h>

#include <geometry_msgs/Pose.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <Eigen/Geometry>

#include <string>

namespace substation_perception
{
/// \brief A view of the cloud's x/y/z bytes, no copy. Empty string on success, else the problem
/// ("cloud is not organized", "field 'z' missing", "x is not FLOAT32", ...). The view is valid while msg lives.
std::string makeCloudView(const sensor_msgs::PointCloud2& msg, core::CloudView* view);

/// \brief A view of a depth image (16UC1 / mono16 millimetres, 0 = invalid; 32FC1 metres, NaN / inf invalid) with
/// the pinhole of its camera_info (K; the image must be rectified, as drivers' image_raw of aligned or registered
/// depth is), no copy. Empty string on success, else the problem (encoding, K of zeros, sizes that differ, ...).
/// The view is valid while msg lives.
std::string makeDepthView(const sensor_msgs::Image& msg, const sensor_msgs::CameraInfo& info, core::CloudView* view);

/// \brief A view of a mono8/mono16 label image, no copy. Empty string on success, else the problem.
std::string makeLabelView(const sensor_msgs::Image& msg, core::LabelView* view);

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& pose);
Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose);

/// \brief Ground truth of a box as a Cuboid message, its pose in the camera (camera_frame) or map frame.
Cuboid toCuboidMsg(const core::GroundTruthBox& box, bool camera_frame);

Detection toDetectionMsg(const core::Detection2D& detection);

}  // namespace substation_perception
