/// \file
/// \brief The segmenter front ends' output as a message: core::InstanceMasks -> InstanceSegmentation (MONO16 label
/// image in the camera's grid, one Detection per instance), and their ROS parameters (NetworkSegmenterConfig).
#pragma once

#include "substation_perception/segment/depth_segmenter.h"
#include "substation_perception/segment/instance_masks.h"
#include "substation_perception/segment/network_segmenter.h"

#include <substation_perception/InstanceSegmentation.h>

#include <ros/node_handle.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>

#include <cstdint>

namespace substation_perception
{
/// \brief A fresh message: header, labels (MONO16, little endian, masks.width x masks.height, same header) and the
/// detections in order.
InstanceSegmentationPtr toMessage(const core::InstanceMasks& masks, const std_msgs::Header& header);

/// \brief The masks as a picture for rviz's Image display (`segmentation_image`, rgb8): each instance in its own
/// colour, half over `background` (pixels of the masks' size; none: grey), with its header.
sensor_msgs::ImagePtr overlayImage(const core::InstanceMasks& masks, const std_msgs::Header& header,
                                   const core::CloudColour& background = core::CloudColour());

/// \brief The packed `rgb` (or `rgba`) field of an organized cloud as colour, when it has one (else data null).
core::CloudColour cloudColour(const sensor_msgs::PointCloud2& cloud);

/// \brief ~model (required), ~class_names_file, ~class_map (dict), ~layout, ~input_width, ~input_height,
/// ~score_threshold, ~nms_threshold, ~class_agnostic_nms, ~mask_threshold, ~max_detections. Throws
/// core::ConfigError naming the parameter (or the names file) when a value is missing or invalid.
core::NetworkSegmenterConfig readNetworkSegmenterConfig(const ros::NodeHandle& pnh);

}  // namespace substation_perception
