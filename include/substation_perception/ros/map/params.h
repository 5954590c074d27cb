/// \file
/// \brief EnclosureMap's ROS parameters (octomap_server's names where they exist: resolution, sensor_model/*),
/// read and checked in one place.
#pragma once

#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/ros/map/services.h"

#include <ros/node_handle.h>

#include <string>

namespace substation_perception
{
/// \brief Everything EnclosureMap reads at start; the defaults are the parameters' defaults.
struct EnclosureMapParams
{
  core::OccupancyMapConfig map;            ///< ~resolution, ~sensor_model/*, ~cloud_decimation
  core::EnclosureRegistryConfig registry;  ///< ~confirm_sightings, ~tentative_timeout, ~association/*
  MapServicesConfig services;              ///< ~map_frame, ~map_directory, ~map_name, ~inspection/*
  bool insert_cloud = true;                ///< ~insert_cloud: subscribe to points at all
  bool depth_input = false;                ///< ~depth_input: insert `depth` (+ the latest `camera_info`), not points
  double cloud_insert_period = 0.5;        ///< ~cloud_insert_period (s of stamp time between insertions)
  bool use_partial = false;                ///< ~use_partial: map cuboids cut by the border or hidden too
  bool insert_enclosures = true;           ///< ~insert_enclosures: stamp confirmed boxes into the octree
  bool load_on_start = true;               ///< ~load_on_start
  double autosave_period = 30.0;           ///< ~autosave_period (s; <= 0: none)
  bool autosave_on_shutdown = true;        ///< ~autosave_on_shutdown
  double publish_period = 1.0;             ///< ~publish_period (s)
  bool hide_enclosure_voxels = true;       ///< ~hide_enclosure_voxels: the voxel markers leave out the boxes
  bool publish_tf = true;                  ///< ~publish_tf
  std::string tf_prefix = "enclosure_";    ///< ~tf_prefix
  int queue_size = 10;                     ///< ~queue_size
  int inspection_id = 0;                   ///< ~inspection_id: publish the path around this enclosure (0: none)
};

/// \brief Reads the parameters; throws core::ConfigError naming the one that is invalid (the map and registry
/// configs are checked when the map is built).
EnclosureMapParams readEnclosureMapParams(const ros::NodeHandle& pnh);

}  // namespace substation_perception
