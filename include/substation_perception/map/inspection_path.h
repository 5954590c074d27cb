/// \file
/// \brief The inspection path around one face of an enclosure: poses along the face's periphery at a standoff,
/// each looking at the face, as a closed loop (what a partial-discharge sensor on a manipulator follows).
#pragma once

#include "substation_perception/map/enclosure_registry.h"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
struct InspectionPathRequest
{
  std::string face;        ///< "+x" ... "-z"; empty: the face seen most often
  double standoff = 0.10;  ///< distance in front of the face plane (m)
  double step = 0.10;      ///< maximum spacing of consecutive poses along the periphery (m)
  /// The periphery runs this far inside the face edges (m): a sensor close to an edge sees the seam.
  double inset = 0.0;
};

/// \brief The path, or an error text when the request is invalid (unknown face, standoff < 0, step <= 0,
/// inset too large). Poses: origin on the loop; x axis along the inward face normal (looking at the face);
/// z axis as close to map +z as the face allows (the enclosure's z axis for top / bottom faces). The loop runs
/// counter-clockwise seen from outside, starts at a corner and ends with that first pose again.
struct InspectionPath
{
  std::string error;
  std::string face;  ///< the face used
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> poses;
  bool ok() const { return error.empty(); }
};

InspectionPath inspectionPath(const Enclosure& enclosure, const InspectionPathRequest& request);

}  // namespace core
}  // namespace substation_perception
