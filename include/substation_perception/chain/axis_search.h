/// \file
/// \brief AxisSearch: the minimum-area rectangle of a face's inliers in plane coordinates (the exact
/// optimum via cv::convexHull + cv::minAreaRect), its axes, extents, key points and corners.
#pragma once

#include "substation_perception/chain/fit_status.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/common/cloud_view.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Parameters of AxisSearch.
struct AxisSearchConfig
{
  /// Refine the sides of the minimum-area rectangle by a joint least-squares fit of the boundary points
  /// to four orthogonal lines (the optimum rectangle rests on the few outermost, noisiest points; the
  /// line fit uses every boundary pixel and gives the orientation to a fraction of a pixel).
  bool refine_edges = true;
  double edge_band_px = 3.0;  ///< a boundary point supports a side when within this many pixels of it
  /// The erosion the mask had (MaskCropConfig::erode_px; the pipeline copies it). Its boundary shift
  /// (erode_px pixels at the side's depth and slant) is added back to every side not on the image border.
  int mask_erode_px = 2;
  /// The outermost pixel centre lies on average half a pixel inside the true edge: added back likewise.
  double pixel_bias_px = 0.5;
  /// The segment kept every point_stride-th row and column (MaskCropConfig::stride): the outermost kept
  /// pixel lies point_stride * pixel_bias_px inside the edge, and each inlier stands for point_stride^2
  /// pixels of the fill ratio. 0 (default): read it off the inliers (the largest power of two, <= 8, that
  /// divides every inlier's pixel offset from the first).
  int point_stride = 0;
  int border_margin_px = 1;  ///< boundary pixels this close to the image border make a side "cut"
  /// A boundary pixel is occluded when the point a few pixels beyond it (mask_erode_px +
  /// occlusion_probe_px, outwards) is closer than it by max(occlusion_margin_m, occlusion_margin_rel * z).
  int occlusion_probe_px = 2;
  double occlusion_margin_m = 0.02;
  double occlusion_margin_rel = 0.02;
  double cut_fraction = 0.3;  ///< a side is cut when this fraction of its boundary pixels is cut or occluded

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
};

/// \brief An oriented rectangle in 2D: centre, unit axis of the longer side, side lengths [long, short].
struct Rectangle2D
{
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d axis_u = Eigen::Vector2d::UnitX();  ///< along extents[0]; the other axis is (-y, x)
  Eigen::Vector2d extents = Eigen::Vector2d::Zero();
  double area() const { return extents.x() * extents.y(); }
};

/// \brief The exact minimum-area enclosing rectangle (convex hull, then rotating calipers in OpenCV).
Rectangle2D minAreaRectangle(const std::vector<Eigen::Vector2f>& points);

/// \brief The paper's reference method: draw random orthogonal axis pairs, take the enclosing rectangle
/// along each, keep the one of minimum area. Only for comparison (tests, eval): it can only match or lose.
Rectangle2D randomAxisSearch(const std::vector<Eigen::Vector2f>& points, int iterations, std::uint64_t seed);

/// \brief Sides of a FaceRectangle, in the order of key_points.
enum FaceSide
{
  kSideUPlus = 0,
  kSideUMinus = 1,
  kSideVPlus = 2,
  kSideVMinus = 3
};

/// \brief What lies beyond a side of a face rectangle (or of the box along one of its directions), i.e. whether
/// the box ends there. Values as the messages' BOUND_* constants.
enum class Bound : std::uint8_t
{
  kUnseen = 0,    ///< nothing of the box was seen towards it (box directions only)
  kEdge = 1,      ///< a true edge: background farther behind, the box ends here
  kFold = 2,      ///< the box's neighbouring face (seen at a slant) goes on from here: the box ends here
  kOccluded = 3,  ///< something nearer hides what lies beyond: the box may go on behind it
  kBorder = 4,    ///< cut by the image border: the box may go on outside the image
  kFace = 5,      ///< a measured face plane (box directions only)
};

/// \brief True for the bounds that fix the box's extent (its end was seen).
inline bool boundIsEnd(Bound b)
{
  return b == Bound::kEdge || b == Bound::kFold || b == Bound::kFace;
}

/// \brief "edge", "fold", "occluded", "border", "face" or "unseen".
const char* toString(Bound b);

/// \brief The rectangle of one face in the camera frame. Maps onto the Rectangle message.
struct FaceRectangle
{
  FitStatus status = FitStatus::kOk;
  std::string message;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();    ///< crossing of the two axes, on the plane
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX();   ///< unit, along the longer side
  Eigen::Vector3d axis_v = Eigen::Vector3d::UnitY();   ///< unit, normal x axis_u
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();  ///< unit, towards the camera
  Eigen::Vector2d extents = Eigen::Vector2d::Zero();   ///< side lengths along axis_u, axis_v (m), [0] >= [1]
  /// The paper's 5 key points: centre + extents/2 along +u, -u, +v, -v (axis end points), then the centre.
  std::array<Eigen::Vector3d, 5> key_points;
  /// Corners (+u+v, -u+v, -u-v, +u-v): counter-clockwise seen from the camera side of the normal.
  std::array<Eigen::Vector3d, 4> corners;
  /// Per side (FaceSide order): what lies beyond it; side_cut = occluded or at the image border, so the side is
  /// not the object's edge; and how many boundary pixels support the side.
  std::array<Bound, 4> side_bound = {{Bound::kEdge, Bound::kEdge, Bound::kEdge, Bound::kEdge}};
  std::array<bool, 4> side_cut = {{false, false, false, false}};
  std::array<int, 4> side_support = {{0, 0, 0, 0}};
  double edge_rms = 0.0;  ///< RMS distance of the supporting boundary points to their sides (m)
  /// Inliers per pixel of the rectangle's image: n_inliers / (area of the rectangle projected into the
  /// image, in pixels), with the intrinsics read off the organized cloud. About 1 for a whole face, lower
  /// with holes (dropouts, an occluder in front) or when stray inliers stretch the rectangle.
  double fill_ratio = 0.0;
  std::vector<Eigen::Vector3d> hull;  ///< convex hull of the face's boundary points, projected onto the plane
  int n_inliers = 0;                  ///< inliers of the face
  double plane_rms = 0.0;             ///< their RMS distance to the plane (m)
  double pixel_size_m = 0.0;          ///< footprint of one pixel at the centre's depth (m), for the covariance
  double fx = 0.0, fy = 0.0;          ///< focal lengths read off the cloud (pixels): u = fx x / z + cx holds per pixel

  bool ok() const { return status == FitStatus::kOk; }
  double area() const { return extents.x() * extents.y(); }
};

/// \brief Minimum-area rectangle of a face. The boundary pixels of the inlier mask (the first and last
/// inlier of every row and column of the organized cloud) hold every convex-hull vertex, so only they
/// are projected. Bad input gives a status; throws ConfigError for an invalid config.
FaceRectangle searchAxes(const CloudView& cloud, const PlaneFace& face, const AxisSearchConfig& config);

}  // namespace core
}  // namespace substation_perception
