/// \file
/// \brief The enclosure map's core objects as messages: the confirmed enclosures as a CuboidArray with one tf frame
/// each, a registry entry as an Enclosure message, an inspection path as nav_msgs/Path.
#pragma once

#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/inspection_path.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/Enclosure.h>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Path.h>
#include <std_msgs/Header.h>

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace substation_perception
{
/// \brief An enclosure as a Cuboid (score 1, dimensions known, face: the face seen most often).
Cuboid toCuboidMsg(const core::Enclosure& enclosure);

/// \brief The confirmed enclosures of the registry, in registry order, with `header` (the map frame).
CuboidArrayPtr makeEnclosureArray(const core::EnclosureRegistry& registry, const std_msgs::Header& header);

/// \brief One frame "<tf_prefix><id>" per confirmed enclosure, child of header.frame_id.
std::vector<geometry_msgs::TransformStamped> makeEnclosureFrames(const core::EnclosureRegistry& registry,
                                                                 const std_msgs::Header& header,
                                                                 const std::string& tf_prefix);

/// \brief A registry entry with its sightings (first / last seen clamped at time 0).
Enclosure toEnclosureMsg(const core::Enclosure& enclosure);

/// \brief A fitted cuboid seen from T_map_sensor as an observation in the map frame: pose and covariance
/// (position and rotation blocks) rotated into the map frame. False when the position is not finite or the
/// quaternion not of unit norm (within 1e-3): such a cuboid is not observed.
bool toEnclosureObservation(const Cuboid& cuboid, const Eigen::Isometry3d& T_map_sensor, double stamp,
                            core::EnclosureObservation* observation);

/// \brief The inspection path around enclosure `id` (core::inspectionPath), each pose with `header`; false and
/// *error ("no enclosure 7", or why the request is invalid) otherwise. *face: the face used.
bool makeInspectionPath(const core::EnclosureRegistry& registry, std::uint32_t id,
                        const core::InspectionPathRequest& request, const std_msgs::Header& header,
                        nav_msgs::Path* path, std::string* face, std::string* error);

}  // namespace substation_perception
