/// \file
/// \brief CuboidPose: face rectangles + catalog dimensions -> which face of the known box is visible, the
/// 6-DoF box pose (Eigen::umeyama on model <-> camera key points), covariance and fit quality.
#pragma once

#include "substation_perception/chain/axis_search.h"
#include "substation_perception/chain/fit_status.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Parameters of CuboidPose.
struct CuboidPoseConfig
{
  /// Reference directions in the camera frame for the canonical box frame (see canonicalRotation()).
  /// Default: up = -y (optical frame, camera held level), right = +x.
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d right = Eigen::Vector3d::UnitX();
  /// Catalog dimensions within this relative difference count as equal: the box then has the extra
  /// symmetries of a square section (a 0.5 mm difference cannot be told apart by a depth camera).
  double symmetry_tolerance_rel = 0.01;
  /// A side shorter than (1 - this) of its catalog side is not the whole side: the result is partial.
  double partial_tolerance_rel = 0.1;
  /// A second / third face is used only when the best face assignment explains every side within
  /// this relative mismatch; otherwise the pose rests on the dominant face alone.
  double max_multi_face_mismatch_rel = 0.3;
  /// Enclosures stand upright: the catalog z (height) is along `up`, which must then be the true up in the camera
  /// frame (from tf: CuboidPose's ~up_frame). The faces are matched only with box z on the fit axis nearest up,
  /// and the pose is turned so that its z lies exactly along up (its tilt is then up's uncertainty, up_sigma_deg).
  /// Where no fit axis is within upright_tolerance_deg of up (a tilted box, a wrong up), the prior is not used.
  bool upright = false;
  double upright_tolerance_deg = 35.0;
  double up_sigma_deg = 0.5;  ///< of `up` (a level robot base, an IMU)
  /// The covariance's systematic terms, which no number of points averages away: an edge is off by about
  /// edge_sigma_px pixels (mask and depth edges, flying pixels), a face plane's offset by plane_offset_sigma_rel of
  /// its point RMS. Calibrated on the simulator (doc/cuboid_fitting.md, "Covariance"); 0 leaves the statistical
  /// terms alone, which cover the true error in half the fits or fewer.
  double edge_sigma_px = 1.5;
  double plane_offset_sigma_rel = 0.1;
  double catalog_sigma_m = 0.002;  ///< standard deviation of the true box edges around the catalog
  double min_sigma_m = 0.0005;     ///< covariance floors (translation, rotation)
  double min_sigma_rad = 0.0005;

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
};

/// \brief The fitted cuboid of one instance. Maps onto the Cuboid message (pose with covariance, dims,
/// fit quality). For a class without catalog dimensions the pose is the face frame (x = the longer side,
/// y, z = normal towards the camera, origin = rectangle centre) and dimensions = [long, short, 0].
struct CuboidEstimate
{
  FitStatus status = FitStatus::kOk;
  std::string message;
  bool known_class = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< T_cam_box translation: the box centre
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< T_cam_box rotation: box axes in the camera frame
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();    ///< catalog [x, y, z] (or measured face sides)
  /// Visible faces by their outward normal in the box frame, e.g. "-y" or "-y,+x"; "measured" for a
  /// class without catalog dimensions.
  std::string face;
  int faces_used = 0;
  bool partial = false;  ///< some matched side is shorter than the catalog side (cut / occluded)
  /// How the faces seen bound the box towards +x, -x, +y, -y, +z, -z of the box frame: a face plane, a true edge or
  /// a fold (the box ends there: measured), occluded or at the image border (the extent there is the catalog's),
  /// or unseen. Where several faces bound the same direction, the most telling bound is kept.
  std::array<Bound, 6> box_bounds = {
      {Bound::kUnseen, Bound::kUnseen, Bound::kUnseen, Bound::kUnseen, Bound::kUnseen, Bound::kUnseen}};
  /// Another face or orientation explains the sides nearly as well: face_margin (the difference of their worst
  /// relative side mismatches) under twice the sides' noise at this range. Not set for partial fits.
  bool ambiguous = false;
  double face_margin = 0.0;
  /// The sides told this face and orientation apart from every other (face_margin over the sides' noise): a whole
  /// fit, or a partial one whose cut sides fit no other face. What CuboidPose's track keeps as evidence.
  bool decided = false;
  /// The sides did not decide, and the face and orientation were taken from the instance's decided earlier pose
  /// (the `reference` with reference_decided): time resolved what this frame alone could not.
  bool face_from_track = false;
  double dimension_mismatch = 0.0;  ///< max |measured - catalog| over whole sides (cut sides: the excess only), m
  double fill_ratio = 0.0;          ///< of the dominant face (AxisSearch)
  double rms_residual = 0.0;        ///< point-to-plane RMS over the faces used (m)
  int n_inliers = 0;                ///< inliers of the faces used
  /// Row-major 6x6 covariance of (x, y, z, rot_x, rot_y, rot_z) in the camera frame, as in
  /// geometry_msgs/PoseWithCovariance (rotation about the fixed camera axes).
  std::array<double, 36> covariance;

  CuboidEstimate() { covariance.fill(0.0); }
  bool ok() const { return status == FitStatus::kOk; }
  /// \brief T_cam_box as an isometry.
  Eigen::Isometry3d pose() const
  {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = rotation;
    t.translation() = position;
    return t;
  }
};

/// \brief The proper rotations that map a box of these dimensions onto itself (4, 8 or 24), as
/// matrices S with T_cam_box * S an equivalent pose. Dimensions within tolerance_rel count as equal.
std::vector<Eigen::Matrix3d> boxSymmetries(const Eigen::Vector3d& dimensions, double tolerance_rel);

/// \brief The canonical one among the equivalent rotations rotation * S. Rule: the box z axis points
/// most upward (max z . up); among those with the same z axis, the x axis points most along right + up.
/// With `reference` (e.g. last frame's pose of a tracked box): the equivalent closest to it instead.
Eigen::Matrix3d canonicalRotation(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& dimensions,
                                  const CuboidPoseConfig& config, const Eigen::Matrix3d* reference = nullptr);

/// \brief Estimates the cuboid from the rectangles of one instance's faces (the dominant face first;
/// extra faces must be near-orthogonal to it, as PlaneSegmentation returns them). `dimensions` is the
/// catalog entry, nullptr for an unknown class. `reference`: the instance's earlier rotation in this camera frame
/// (CuboidPose's track), which picks the canonical equivalent; with reference_decided (that rotation rested on a
/// decided face), it also picks the face where this frame's sides fit several (a cut or occluded face, a near-cubic
/// box at range) and lies within 45 deg of one of them. Throws ConfigError for an invalid config.
CuboidEstimate estimateCuboid(const std::vector<FaceRectangle>& faces, const Eigen::Vector3d* dimensions,
                              const CuboidPoseConfig& config, const Eigen::Matrix3d* reference = nullptr,
                              bool reference_decided = false);

}  // namespace core
}  // namespace substation_perception
