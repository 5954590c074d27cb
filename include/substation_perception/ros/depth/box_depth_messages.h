/// \file
/// \brief BoxDepth's messages built from core::BoxDepthEstimator / core::ProximityMonitor results: the distance of
/// each detection, the proximity alerts, the text markers; and the detections read from the message.
#pragma once

#include "substation_perception/common/detection.h"
#include "substation_perception/depth/box_depth.h"

#include <substation_perception/Detection.h>
#include <substation_perception/ObjectDistanceArray.h>
#include <substation_perception/ProximityAlert.h>

#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

namespace substation_perception
{
/// \brief The detection's box as the core reads it; offsets and sizes above 2^30 are clamped there, so that a
/// corrupt ROI cannot overflow int (the estimator clips the box to the image anyway).
core::Detection2D fromDepthDetectionMsg(const Detection& msg);

/// \brief "robust" or "paper"; parseDepthMethod is its inverse and throws core::ConfigError("~method", ...) on
/// anything else.
std::string depthMethodName(core::DepthMethod method);
core::DepthMethod parseDepthMethod(const std::string& name);

/// \brief One ObjectDistance: distance 0 when not valid; method "paper", "robust_mask" or "robust_box" (what the
/// robust method used); status the core's status text; clearance the class's alert clearance (0: none).
ObjectDistance toObjectDistanceMsg(const core::Detection2D& detection, const core::DepthResult& result,
                                   core::DepthMethod method, float clearance);

/// \brief An alert entering (active) or leaving (lost: the object is not seen any more), with the cloud's header.
ProximityAlertPtr toProximityAlertMsg(const core::ProximityEvent& event, const std_msgs::Header& header);

/// \brief DELETEALL, then one TEXT_VIEW_FACING marker "class 1.23 m" (ns box_depth, id the detection id) per valid
/// distance: white, red while its proximity alert is active (alert_active parallel to distances.objects).
visualization_msgs::MarkerArrayPtr makeDistanceMarkers(const ObjectDistanceArray& distances,
                                                       const std::vector<bool>& alert_active);

}  // namespace substation_perception
