/// \file
/// \brief EnclosureMap's periodic outputs: the confirmed enclosures (CuboidArray, one tf frame each, markers),
/// the occupied voxels (markers and cloud of centres, built only when someone listens) and the inspection path.
/// All latched, so rviz started late sees the last state.
///
/// Threading: publish() reads the state without locking: the caller holds state.mutex.
#pragma once

#include "substation_perception/ros/common/keyed_throttle.h"
#include "substation_perception/ros/map/params.h"
#include "substation_perception/ros/map/services.h"

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <std_msgs/Header.h>
#include <tf2_ros/transform_broadcaster.h>

#include <memory>
#include <string>

namespace substation_perception
{
class MapPublishers
{
public:
  /// \brief Advertises enclosures, enclosure_markers, occupied_cells_vis_array, octomap_point_cloud_centers,
  /// inspection_path and inspection_path_marker on nh. `logger` names the warnings (the nodelet's getName()).
  void advertise(ros::NodeHandle& nh, const std::string& logger);

  /// \brief One round of outputs stamped with `header` (the map frame, now).
  void publish(const MapState& state, const EnclosureMapParams& params, const std_msgs::Header& header);

private:
  std::string logger_;
  KeyedThrottle throttle_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  ros::Publisher enclosure_pub_, enclosure_marker_pub_, voxel_marker_pub_, voxel_cloud_pub_, path_pub_,
      path_marker_pub_;
};

}  // namespace substation_perception
