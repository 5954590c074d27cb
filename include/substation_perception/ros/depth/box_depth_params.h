/// \file
/// \brief BoxDepth's ROS parameters read into the core's configs, and what ~reconfigure may change in them.
#pragma once

#include "substation_perception/depth/box_depth.h"

#include <substation_perception/BoxDepthReconfigureConfig.h>

#include <ros/node_handle.h>

#include <string>
#include <vector>

namespace substation_perception
{
/// \brief The estimator's and the proximity monitor's configs, changed together by ~reconfigure.
struct BoxDepthSettings
{
  core::BoxDepthConfig depth;
  core::ProximityConfig proximity;
  /// \brief "" when both are valid, else the estimator's problem, else the monitor's.
  std::string validate() const;
};

/// \brief ~method, ~downsample, ~center_rate, ~nearest_fraction, ~use_masks, ~bin_width, ~min_points,
/// ~alert_hysteresis, ~alert_max_missed_frames, ~alert_known_classes and the table ~alerts/<class>/clearance
/// (or ~alerts/<class>: metres). Throws core::ConfigError naming the parameter. Classes of the table that are not
/// in ~alert_known_classes are left out and appended to *ignored (a typo must neither pass silently nor stop
/// the node: the caller warns).
BoxDepthSettings readBoxDepthSettings(const ros::NodeHandle& pnh, std::vector<std::string>* ignored);

/// \brief "cls 1.50 m, other 0.80 m" ("" when no class has a clearance), for the start-up line.
std::string clearanceTable(const core::ProximityConfig& proximity);

/// \brief The reconfigure fields showing `settings` (pushed to the server at start).
BoxDepthReconfigureConfig toReconfigureFields(const BoxDepthSettings& settings);

/// \brief Applies the reconfigurable fields to *settings; throws core::ConfigError on an unknown method.
void applyReconfigure(const BoxDepthReconfigureConfig& fields, BoxDepthSettings* settings);

}  // namespace substation_perception
