/// \file
/// \brief The camera frame a stage reads its points from: an organized PointCloud2, or a driver's depth image with
/// its camera_info (`~depth_input`), viewed in place either way.
#pragma once

#include "substation_perception/ros/common/conversions.h"

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>

#include <cstdint>
#include <string>

namespace substation_perception
{
struct CameraFrame
{
  sensor_msgs::PointCloud2ConstPtr cloud;  ///< set, or depth and info
  sensor_msgs::ImageConstPtr depth;
  sensor_msgs::CameraInfoConstPtr info;

  const std_msgs::Header& header() const { return cloud ? cloud->header : depth->header; }
  std::uint32_t width() const { return cloud ? cloud->width : depth->width; }
  std::uint32_t height() const { return cloud ? cloud->height : depth->height; }
  /// \brief "cloud" or "depth", and the message's address (debug logs show that stages share one message).
  const char* kind() const { return cloud ? "cloud" : "depth"; }
  const void* address() const
  {
    return cloud ? static_cast<const void*>(cloud.get()) : static_cast<const void*>(depth.get());
  }
  /// \brief The topic the points come from, for messages.
  const char* topic() const { return cloud ? "points" : "depth"; }
  /// \brief The view of the points, no copy: "" on success, else the problem (without the topic).
  std::string view(core::CloudView* v) const
  {
    return cloud ? makeCloudView(*cloud, v) : makeDepthView(*depth, *info, v);
  }
};

}  // namespace substation_perception
