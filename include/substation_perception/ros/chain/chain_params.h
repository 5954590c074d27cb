/// \file
/// \brief Reads the chain's ROS parameters into the core's config structs (one function per struct),
/// so the stage nodelets and the FitCuboids server share names, defaults and validation.
/// Every function throws core::ConfigError naming the parameter when a value is invalid.
#pragma once

#include "substation_perception/chain/axis_search.h"
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/chain/frame_crop.h"
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/io/catalog.h"

#include <ros/node_handle.h>

namespace substation_perception
{
/// ~erode_px, ~min_points, ~depth_gating, ~depth_gap, ~depth_gap_rel, ~max_depth_spread
core::MaskCropConfig readMaskCropConfig(const ros::NodeHandle& pnh);
/// ~use_detection_roi, ~gate_by_catalog
core::FrameCropOptions readFrameCropOptions(const ros::NodeHandle& pnh);
/// ~distance_threshold, ~threshold_grows_with_range, ~max_iterations, ~max_planes, ~min_inliers,
/// ~orthogonality_tolerance_deg, ~seed
core::PlaneSegmentationConfig readPlaneSegmentationConfig(const ros::NodeHandle& pnh);
/// ~refine_edges, ~edge_band_px, ~erode_px (the mask erosion MaskCrop applied)
core::AxisSearchConfig readAxisSearchConfig(const ros::NodeHandle& pnh);
/// ~partial_tolerance, ~symmetry_tolerance
core::CuboidPoseConfig readCuboidPoseConfig(const ros::NodeHandle& pnh);
/// ~catalog_file (required when `required`; empty catalog otherwise)
core::Catalog readCatalog(const ros::NodeHandle& pnh, bool required);

}  // namespace substation_perception
