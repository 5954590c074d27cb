/// \file
/// \brief What the EnclosureMap inserts into its octree: the organized cloud `points`, or (~depth_input) a driver's
/// depth image `depth` with the newest `camera_info`, each once tf can place it in the map frame, at most one frame
/// every `period` seconds of stamp time, viewed in place. Unreadable frames get one throttled warning per kind.
///
/// Threading: callbacks run on the node handle's queue; the rate limit and the camera_info share one mutex.
#pragma once

#include "substation_perception/common/cloud_view.h"
#include "substation_perception/ros/common/keyed_throttle.h"
#include "substation_perception/ros/common/tf_filtered_subscriber.h"

#include <ros/node_handle.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <tf2_ros/buffer.h>

#include <boost/function.hpp>
#include <boost/thread/mutex.hpp>

#include <string>

namespace substation_perception
{
class MapFrameInput
{
public:
  /// \brief The frame to insert: its topic (for messages), header and in-place view.
  using Insert = boost::function<void(const std::string& topic, const std_msgs::Header&, const core::CloudView&)>;

  /// \brief Subscribes `points`, or `depth` and `camera_info` (depth_input), on nh; `logger` names the warnings.
  void start(ros::NodeHandle& nh, bool depth_input, double period, tf2_ros::Buffer& tf, const std::string& map_frame,
             const std::string& logger, const Insert& insert);
  void shutdown();

private:
  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg);
  void onDepth(const sensor_msgs::ImageConstPtr& msg);
  void onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg);
  /// A full 640x480 insertion costs far more than a 30 Hz frame: at most one a period, so the map never starves the
  /// rest of the manager.
  bool due(const ros::Time& stamp);
  void insert(const std::string& topic, const std_msgs::Header& header, const std::string& problem,
              const core::CloudView& view);

  double period_ = 0.5;
  std::string logger_;
  Insert insert_;
  KeyedThrottle throttle_;
  TfFilteredSubscriber<sensor_msgs::PointCloud2> points_;
  TfFilteredSubscriber<sensor_msgs::Image> depth_;
  ros::Subscriber info_sub_;
  boost::mutex mutex_;
  ros::Time last_stamp_;                         ///< of the last frame inserted (mutex_)
  sensor_msgs::CameraInfoConstPtr camera_info_;  ///< the newest (mutex_)
};

}  // namespace substation_perception
