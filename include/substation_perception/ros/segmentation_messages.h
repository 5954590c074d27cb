/// \file
/// \brief The segmenter front ends' output as a message: core::InstanceMasks -> InstanceSegmentation (MONO16 label
/// image in the camera's grid, one Detection per instance), and their ROS parameters (NetworkSegmenterConfig).
#pragma once

#include "substation_perception/segment/instance_masks.h"
#include "substation_perception/segment/network_segmenter.h"

#include <substation_perception/InstanceSegmentation.h>

#include <ros/node_handle.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>

#include <cstdint>

namespace substation_perception
{
/// \brief A fresh message: header, labels (MONO16, little endian, masks.width x masks.height, same header) and the
/// detections in order.
InstanceSegmentationPtr toMessage(const core::InstanceMasks& masks, const std_msgs::Header& header);

/// \brief Background of overlayImage: 8-bit rgb, bgr or grey pixels of the masks' size (data null: grey).
struct OverlayBackground
{
  const std::uint8_t* data = nullptr;
  int step = 0;        ///< bytes per row
  int pixel_step = 3;  ///< bytes per pixel (3 rgb/bgr, 1 grey, 16 for a PointCloud2's rgb field)
  bool bgr = false;    ///< byte order b, g, r (bgr8, and PCL's packed rgb read as bytes)
  bool grey = false;   ///< one byte a pixel
};

/// \brief The masks as a picture for rviz's Image display (`segmentation_image`, rgb8): each instance in its own
/// colour, half over the background, with its header.
sensor_msgs::ImagePtr overlayImage(const core::InstanceMasks& masks, const std_msgs::Header& header,
                                   const OverlayBackground& background = OverlayBackground());

/// \brief ~model (required), ~class_names_file, ~class_map (dict), ~layout, ~input_width, ~input_height,
/// ~score_threshold, ~nms_threshold, ~class_agnostic_nms, ~mask_threshold, ~max_detections. Throws
/// core::ConfigError naming the parameter (or the names file) when a value is missing or invalid.
core::NetworkSegmenterConfig readNetworkSegmenterConfig(const ros::NodeHandle& pnh);

}  // namespace substation_perception
