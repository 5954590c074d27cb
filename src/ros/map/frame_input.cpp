#include "substation_perception/ros/map/frame_input.h"

#include "substation_perception/ros/common/conversions.h"

#include <ros/console.h>

#include <boost/bind/bind.hpp>

namespace substation_perception
{
void MapFrameInput::start(ros::NodeHandle& nh, bool depth_input, double period, tf2_ros::Buffer& tf,
                          const std::string& map_frame, const std::string& logger, const Insert& insert)
{
  period_ = period;
  logger_ = logger;
  insert_ = insert;
  // Queues of 2: a slow map drops frames rather than lagging behind.
  if (!depth_input)
  {
    points_.subscribe(nh, "points", 2, tf, map_frame,
                      boost::bind(&MapFrameInput::onCloud, this, boost::placeholders::_1), logger);
    return;
  }
  // The camera_info changes only with the camera's mode: the newest one goes with each depth image.
  info_sub_ = nh.subscribe("camera_info", 2, &MapFrameInput::onCameraInfo, this);
  depth_.subscribe(nh, "depth", 2, tf, map_frame, boost::bind(&MapFrameInput::onDepth, this, boost::placeholders::_1),
                   logger);
}

void MapFrameInput::shutdown()
{
  points_.shutdown();
  depth_.shutdown();
  info_sub_.shutdown();
}

void MapFrameInput::onCloud(const sensor_msgs::PointCloud2ConstPtr& msg)
{
  if (!due(msg->header.stamp)) return;
  core::CloudView view;
  insert("points", msg->header, makeCloudView(*msg, &view), view);
}

void MapFrameInput::onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg)
{
  boost::mutex::scoped_lock lock(mutex_);
  camera_info_ = msg;
}

void MapFrameInput::onDepth(const sensor_msgs::ImageConstPtr& msg)
{
  if (!due(msg->header.stamp)) return;
  sensor_msgs::CameraInfoConstPtr info;
  {
    boost::mutex::scoped_lock lock(mutex_);
    info = camera_info_;
  }
  if (!info)
    return insert("depth", msg->header, "no camera_info received yet on " + info_sub_.getTopic(), core::CloudView());
  core::CloudView view;
  insert("depth", msg->header, makeDepthView(*msg, *info, &view), view);
}

bool MapFrameInput::due(const ros::Time& stamp)
{
  boost::mutex::scoped_lock lock(mutex_);
  if (!last_stamp_.isZero() && stamp >= last_stamp_ && (stamp - last_stamp_).toSec() < period_) return false;
  last_stamp_ = stamp;
  return true;
}

void MapFrameInput::insert(const std::string& topic, const std_msgs::Header& header, const std::string& problem,
                           const core::CloudView& view)
{
  if (problem.empty()) return insert_(topic, header, view);
  if (throttle_.pass(topic + ": " + problem))
    ROS_WARN_NAMED(logger_, "%s: %s: not inserted", topic.c_str(), problem.c_str());
}

}  // namespace substation_perception
