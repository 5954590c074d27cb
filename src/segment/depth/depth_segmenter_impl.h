/// \file
/// \brief The DepthSegmenter's inside (private to segment/depth/): the faces it measures and the steps that measure,
/// split, group and label them, each in its own file (face_measure, face_splits, face_grouping, instance_labels).
#pragma once

#include "planar_regions.h"
#include "substation_perception/segment/depth_segmenter.h"

#include <opencv2/core/types.hpp>

#include <algorithm>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace depth_segmenter_detail
{
/// A face: a planar region that survived, with its measured rectangle and how its rim ends.
struct Face
{
  int region = -1;
  MeasuredFace size;
  bool background = false;
  int group = -1;
  cv::RotatedRect rect;    ///< in the plane's (axis_long, axis_short) coordinates
  cv::Point2f axis_2d[2];  ///< the rectangle's long and short directions in those coordinates
  bool end_cut[2][2] = {{false, false}, {false, false}};  ///< [axis][towards -axis_2d, +axis_2d] cut or occluded
  int outline_cells = 0;  ///< rim cells neither cut nor occluded nor at a concave edge: the object's own outline

  /// The side along axis_2d[axis] (m): 0 the long one, 1 the short one.
  double side(int axis) const { return axis == 0 ? size.long_side : size.short_side; }
  double area() const { return size.long_side * size.short_side; }
};

inline int findRoot(std::vector<int>& parent, int i)
{
  while (parent[static_cast<std::size_t>(i)] != i)
  {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}
}  // namespace depth_segmenter_detail
using depth_segmenter_detail::Face;
using depth_segmenter_detail::findRoot;

struct DepthSegmenter::Impl
{
  DepthSegmenterConfig config;
  Catalog catalog;
  double max_side = 0.0;                         ///< longest side a face of the catalog has, times the margin
  double max_face_area = 0.0;                    ///< largest face area of the catalog, times the margin squared
  Eigen::Vector3d up = Eigen::Vector3d::Zero();  ///< the world's up in the camera frame for this call (zero: unknown)
  PlanarRegionFinder finder;
  std::vector<PlanarRegion> regions;
  std::vector<int> region_of;
  std::vector<cv::Point2f> projected;
  std::vector<int> cut_flags;
  std::vector<int> side_of;        ///< per projected rim cell: the rectangle side it lies on
  std::vector<float> side_coords;  ///< scratch of trimToOutline
  std::vector<int> rim_cells;      ///< the grid cell of each projected rim cell

  Impl(const DepthSegmenterConfig& c, const Catalog& cat) : config(c), catalog(cat), finder(c)
  {
    for (const auto& entry : catalog.classes())
    {
      const Eigen::Vector3d d = entry.second;
      max_side = std::max(max_side, d.maxCoeff());
      max_face_area = std::max({max_face_area, d.x() * d.y(), d.x() * d.z(), d.y() * d.z()});
    }
    max_side *= config.background_margin;
    max_face_area *= config.background_margin * config.background_margin;
  }

  /// What a cell of region r meets across its rim: nothing (inside), the border or an occluder (cut), a concave
  /// edge (floor, wall behind), or its own outline (something behind, a fold away, a seam, no return).
  enum class Rim
  {
    none,
    cut,
    concave,
    outline
  };
  Rim rimAt(int r, int cell) const;
  /// A cell's coordinates in its region's plane (axis_long, axis_short from the centroid), along its ray.
  cv::Point2f planeCoords(const PlanarRegion& region, int cell) const;
  Face measure(int r);
  /// Pulls each side of the rectangle in by the spread depth noise gives its rim cells (see the .cpp).
  void trimToOutline(Face& face, const PlanarRegion& region, const cv::Point2f& along_w, const cv::Point2f& along_h,
                     const bool side_cut[4], float cell_m);
  /// Both for a face that is no catalog face: a row of panels with flush fronts shows as one plane without a depth
  /// step between them (doc/depth_segmenter.md). With colour, it is cut along lines of colour edges that cross
  /// it (the seams)...
  bool splitByColour(const Face& face);
  /// ...else, when it is k catalog widths long and one catalog height across, into k panels.
  bool splitRow(const Face& face);
  void splitAlong(const Face& face, const cv::Point2f& dir, const std::vector<double>& cuts);
  double along(const Face& face, int cell, const cv::Point2f& dir) const;
  /// Horizontal faces that are alone in their group (no side face joined at a convex edge) are floor, or the
  /// floor's pieces between boxes: they leave their group. Returns how many.
  int dropFloor(std::vector<Face>& faces, const Eigen::Vector3d& up);
  void groupFaces(std::vector<Face>& faces);
  std::vector<int> countTouching(const std::vector<int>& node_of_region, std::size_t n) const;
  void absorbSeams(DepthSegmenterStats& stats);
  InstanceMasks label(const CloudView& cloud, std::vector<Face>& faces, DepthSegmenterStats& stats);
  void growIntoRims(const CloudView& cloud, InstanceMasks& out);
  std::vector<int> frontier, next_frontier;
};

}  // namespace core
}  // namespace substation_perception
