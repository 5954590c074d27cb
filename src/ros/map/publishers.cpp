#include "substation_perception/ros/map/publishers.h"

#include "substation_perception/ros/map/markers.h"
#include "substation_perception/ros/map/messages.h"

#include <ros/console.h>

#include <boost/make_shared.hpp>

namespace substation_perception
{
void MapPublishers::advertise(ros::NodeHandle& nh, const std::string& logger)
{
  logger_ = logger;
  tf_.reset(new tf2_ros::TransformBroadcaster());
  voxel_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("occupied_cells_vis_array", 1, true);
  voxel_cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("octomap_point_cloud_centers", 1, true);
  enclosure_pub_ = nh.advertise<CuboidArray>("enclosures", 1, true);
  enclosure_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("enclosure_markers", 1, true);
  path_pub_ = nh.advertise<nav_msgs::Path>("inspection_path", 1, true);
  path_marker_pub_ = nh.advertise<visualization_msgs::Marker>("inspection_path_marker", 1, true);
}

void MapPublishers::publish(const MapState& state, const EnclosureMapParams& params, const std_msgs::Header& header)
{
  const core::OccupancyMap& map = state.map;
  CuboidArrayPtr enclosures = makeEnclosureArray(state.registry, header);
  if (params.publish_tf && !enclosures->cuboids.empty())
    tf_->sendTransform(makeEnclosureFrames(state.registry, header, params.tf_prefix));
  if (enclosure_marker_pub_.getNumSubscribers() > 0)
    enclosure_marker_pub_.publish(makeEnclosureMarkers(*enclosures, state.registry, map.resolution()));
  enclosure_pub_.publish(enclosures);

  const bool markers = voxel_marker_pub_.getNumSubscribers() > 0, cloud = voxel_cloud_pub_.getNumSubscribers() > 0;
  if (markers || cloud)
  {
    const std::vector<core::OccupiedVoxel> voxels = map.occupiedVoxels();
    if (markers)
    {
      const HiddenBoxes hidden =
          params.hide_enclosure_voxels ? enclosureBoxesToHide(state.registry, map.resolution()) : HiddenBoxes();
      voxel_marker_pub_.publish(makeVoxelMarkers(voxels, map.treeDepth(), map.resolution(), hidden, header));
    }
    if (cloud) voxel_cloud_pub_.publish(makeVoxelCloud(voxels, header));
  }

  if (params.inspection_id <= 0) return;
  nav_msgs::PathPtr path = boost::make_shared<nav_msgs::Path>();
  std::string face, error;
  if (!makeInspectionPath(state.registry, static_cast<std::uint32_t>(params.inspection_id), params.services.inspection,
                          header, path.get(), &face, &error))
  {
    if (throttle_.pass("inspection: " + error)) ROS_WARN_NAMED(logger_, "inspection path: %s", error.c_str());
    return;
  }
  path_marker_pub_.publish(makePathMarker(*path));
  path_pub_.publish(path);
}

}  // namespace substation_perception
