/// \file
/// \brief SimulatedCamera's grouped parameters (~noise/*, ~segmentation/*) read into the simulator's models.
#pragma once

#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/segmentation.h"

#include <ros/node_handle.h>

namespace substation_perception
{
/// \brief ~noise/enabled, baseline, disparity_sigma_px, min_range, max_range, max_incidence_deg,
/// dropout_probability, flying_pixel_probability, edge_jump (defaults: the model's).
core::DepthNoiseModel readDepthNoiseModel(const ros::NodeHandle& pnh);

/// \brief ~segmentation/erode_px, dilate_px, shift_u_px, shift_v_px, drop_probability, false_positives (defaults
/// 0: a perfect segmentation). Throws core::ConfigError("~segmentation", ...) when invalid.
core::SegmentationDegradation readSegmentationDegradation(const ros::NodeHandle& pnh);

}  // namespace substation_perception
