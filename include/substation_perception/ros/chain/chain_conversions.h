/// \file
/// \brief Core <-> message conversions of the cuboid chain's intermediate results (indices and geometry).
#pragma once

#include "substation_perception/chain/axis_search.h"
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/common/detection.h"

#include <substation_perception/Cuboid.h>
#include <substation_perception/Detection.h>
#include <substation_perception/FacePlane.h>
#include <substation_perception/FaceRectangle.h>
#include <substation_perception/Segment.h>

#include <vector>

namespace substation_perception
{
core::Detection2D fromDetectionMsg(const Detection& msg);

/// \brief The Segment of a crop result (status "" when ok, else "<status>: <message>").
Segment toSegmentMsg(const Detection& detection, const core::MaskCropResult& crop);

FacePlane toFacePlaneMsg(const core::PlaneFace& face);
core::PlaneFace fromFacePlaneMsg(const FacePlane& msg);

FaceRectangle toFaceRectangleMsg(const core::FaceRectangle& rect);
core::FaceRectangle fromFaceRectangleMsg(const FaceRectangle& msg);

/// \brief The fitted cuboid as a message; header-less (the array carries the header).
Cuboid toCuboidMsg(const core::CuboidEstimate& estimate, std::uint16_t id, const std::string& class_name, float score,
                   std::uint32_t n_points);

/// \brief "" when ok, else "<status name>: <message>".
std::string statusText(core::FitStatus status, const std::string& message);

std::vector<int> toIndices(const std::vector<std::uint32_t>& indices);
std::vector<std::uint32_t> toIndexMsg(const std::vector<int>& indices);

}  // namespace substation_perception
