/// \file
/// \brief Why a cuboid-fitting stage produced no (or only a partial) result.
///
/// The core never logs: every stage result carries a FitStatus and a human-readable message, and
/// the nodelet or tool prints e.g. "instance 3: all-invalid segment: 812 mask pixels, none finite".
#pragma once

#include <cstdint>

namespace substation_perception
{
namespace core
{
/// \brief Outcome of a stage for one instance; kOk is the only success.
enum class FitStatus : std::uint8_t
{
  kOk = 0,
  kInvalidInput,  ///< cloud or label view unusable (not organized, no data, bad config)
  kSizeMismatch,  ///< label image and cloud differ in size
  kDuplicateId,   ///< the instance id was already listed for this frame
  kIdMissing,     ///< no pixel of the label image carries the id
  kFullMask,      ///< the mask covers the whole image (a segmenter failure, not an object)
  kEmptyMask,     ///< no mask pixel survived erosion
  kAllInvalid,    ///< every point under the mask is NaN/Inf
  kTooFewPoints,  ///< fewer points than min_points after depth gating / RANSAC
  kNoPlane,       ///< no plane with enough inliers
  kDegenerate,    ///< the face rectangle or pose is degenerate (collinear points, zero extent)
  kNotUpright,    ///< upright enclosures: no side of the measured face is near up (a bad plane, or a tilted box)
};

/// \brief Short stable name of a status, e.g. "all_invalid" (snake case, for logs and JSON).
const char* toString(FitStatus status);

}  // namespace core
}  // namespace substation_perception
