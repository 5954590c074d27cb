/// \file
/// \brief PlaneSegmentation: the visible faces of one segment as planes (own fast RANSAC + robust
/// refit), up to three mutually near-orthogonal planes for a box seen on its corner.
#pragma once

#include "substation_perception/chain/fit_status.h"
#include "substation_perception/common/cloud_view.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Parameters of PlaneSegmentation (ROS: ~distance_threshold, ~max_iterations, ...).
struct PlaneSegmentationConfig
{
  /// Inlier band (m) at threshold_range_m; it grows with z^2 beyond it, like stereo depth noise:
  /// threshold(z) = distance_threshold * max(1, (z / threshold_range_m)^2).
  double distance_threshold = 0.005;
  double threshold_range_m = 1.0;
  bool threshold_grows_with_range = true;
  int max_iterations = 300;    ///< RANSAC hypotheses per plane at most
  int min_iterations = 20;     ///< ... and at least
  double probability = 0.999;  ///< adaptive termination: P(an all-inlier sample was drawn)
  int sample_size = 256;       ///< hypotheses are scored on this many random points (MSAC)
  int refit_iterations = 5;    ///< iteratively reweighted (Tukey, 1/sigma(z)^2) least-squares refits ...
  /// ... on this many random points of the plane (0: all points). The normal of a thousand points is
  /// already far more precise than the edges that fix the rest of the pose; touching each point once is
  /// what keeps the chain inside its time budget.
  int refit_sample_size = 1024;
  /// Scale of the Tukey weights of the refit, relative to the inlier band. The band itself is tight
  /// (~2 sigma of D435 noise) to keep strips of the neighbouring face out of the inliers; a refit
  /// truncated that tightly creeps towards its start (a 3-point hypothesis), so it weighs points up to
  /// refit_band_scale bands away.
  double refit_band_scale = 1.5;
  /// The refit takes the depth noise to lie along the view ray (a depth camera's), not equal in every direction
  /// (orthogonal regression): the plane of a face whose noise is as large as the face itself stays the face.
  bool noise_along_ray = true;
  /// Once the faces are found, each one's plane once more from the points it owns as the regression of 1/z on the
  /// pixel's ray: the maximum-likelihood plane under stereo noise (doc/cuboid_fitting.md).
  bool final_inverse_depth_refit = true;
  /// Up in the camera frame (unit) when the boxes stand upright, zero when unknown (fitCuboids sets it from
  /// CuboidPose's up when ~upright). With it, a segment whose dominant plane is neither level nor vertical (a small
  /// far box seen on its corner and top fits inside one band) is fitted as the box's visible surface itself.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  /// Use up for that surface fit (it costs ~0.1 ms a segment it runs on; doc/cuboid_fitting.md).
  bool upright_surface = true;
  int max_planes = 3;                         ///< 1 disables the search for side faces
  int min_inliers = 30;                       ///< every plane needs this many inliers ...
  double min_face_fraction = 0.04;            ///< ... and a second / third plane this fraction of the segment
  double orthogonality_tolerance_deg = 12.0;  ///< extra planes must be within this of 90 deg to the others
  std::uint64_t seed = 42;                    ///< RANSAC is deterministic for a given seed and input

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
  /// \brief The inlier band at depth z.
  double threshold(double z) const
  {
    if (!threshold_grows_with_range) return distance_threshold;
    const double s = z / threshold_range_m;
    return s > 1.0 ? distance_threshold * s * s : distance_threshold;
  }
};

/// \brief One plane n.p + offset = 0 (n unit, towards the camera: offset > 0) with its inliers.
/// Maps onto pcl_msgs/ModelCoefficients [n, offset] plus indices.
struct PlaneFace
{
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< weighted centroid of the inliers (on the plane)
  std::vector<int> inliers;                            ///< organized indices, ascending
  double inlier_ratio = 0.0;                           ///< inliers / points of the segment
  double rms = 0.0;                                    ///< RMS point-to-plane distance of the inliers (m)

  double distance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
};

/// \brief All planes of one segment, the largest first.
struct PlaneSegmentationResult
{
  FitStatus status = FitStatus::kOk;
  std::string message;
  std::vector<PlaneFace> faces;
  int n_points = 0;    ///< points of the segment
  int iterations = 0;  ///< RANSAC hypotheses drawn, all planes together

  bool ok() const { return status == FitStatus::kOk; }
};

/// \brief Fits the faces of a segment (indices into the organized cloud, e.g. MaskCropResult::indices).
/// The first plane is the dominant face. Further planes are searched among the remaining points and kept
/// only when near-orthogonal to the planes found and on the correct side of them for a convex box (a floor
/// under the box is rejected) and where the rays see them (a plane made of a far face's noise crosses it); then
/// every point goes to the face its ray sees (the plane farthest along it) and the planes are refit.
/// Throws ConfigError for an invalid config; bad input gives a status.
PlaneSegmentationResult segmentPlanes(const CloudView& cloud, const std::vector<int>& indices,
                                      const PlaneSegmentationConfig& config);

}  // namespace core
}  // namespace substation_perception
