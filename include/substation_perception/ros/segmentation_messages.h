/// \file
/// \brief The segmenter front ends' output as a message: core::InstanceMasks -> InstanceSegmentation (MONO16 label
/// image in the camera's grid, one Detection per instance), and their ROS parameters (NetworkSegmenterConfig).
#pragma once

#include "substation_perception/segment/instance_masks.h"
#include "substation_perception/segment/network_segmenter.h"

#include <substation_perception/InstanceSegmentation.h>

#include <ros/node_handle.h>
#include <std_msgs/Header.h>

namespace substation_perception
{
/// \brief A fresh message: header, labels (MONO16, little endian, masks.width x masks.height, same header) and the
/// detections in order.
InstanceSegmentationPtr toMessage(const core::InstanceMasks& masks, const std_msgs::Header& header);

/// \brief ~model (required), ~class_names_file, ~class_map (dict), ~layout, ~input_width, ~input_height,
/// ~score_threshold, ~nms_threshold, ~class_agnostic_nms, ~mask_threshold, ~max_detections. Throws
/// core::ConfigError naming the parameter (or the names file) when a value is missing or invalid.
core::NetworkSegmenterConfig readNetworkSegmenterConfig(const ros::NodeHandle& pnh);

}  // namespace substation_perception
