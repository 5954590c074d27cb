/// \file
/// \brief The DepthSegmenter nodelet's parameters (doc/depth_segmenter.md), read into core::DepthSegmenterConfig.
#pragma once

#include "substation_perception/segment/depth_segmenter.h"

#include <ros/node_handle.h>

namespace substation_perception
{
/// \brief ~cell_px, ~normal_radius_cells (3 ints), ~normal_radius_ranges (2 doubles), ~depth_jump_rel,
/// ~max_normal_angle_deg, ~plane_distance, ~plane_distance_per_m2, ~min_face_cells, ~background_margin,
/// ~orthogonal_tolerance_deg, ~horizontal_tolerance_deg, ~class_tolerance, ~publish_unknown,
/// ~min_unknown_pixels, ~min_instance_pixels, ~rim_growth_px, ~min_outline_cells. Throws core::ConfigError naming the
/// parameter.
core::DepthSegmenterConfig readDepthSegmenterConfig(const ros::NodeHandle& pnh);

}  // namespace substation_perception
