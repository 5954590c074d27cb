/// \file
/// \brief Model-free instance segmentation of box-like objects from an organized cloud alone: smooth planar
/// regions, large or unbounded planes (floor, walls) removed, adjacent orthogonal faces of one box grouped, and
/// each instance named by the catalog class whose face sizes match (doc/depth_segmenter.md).
#pragma once

#include "substation_perception/common/cloud_view.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/segment/instance_masks.h"

#include <memory>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief The colour registered to the cloud, pixel for pixel (e.g. a PointCloud2's packed rgb field: data at the
/// field's offset, row_step and point_step of the cloud, bgr byte order as PCL packs it; or an rgb8, bgr8 or mono8
/// image). Optional.
struct CloudColour
{
  const std::uint8_t* data = nullptr;  ///< the first pixel's colour bytes
  int row_step = 0;
  int pixel_step = 3;
  bool bgr = false;   ///< byte order b, g, r
  bool grey = false;  ///< one byte of grey a pixel

  float greyAt(const std::uint8_t* p) const
  {
    if (grey) return p[0];
    return bgr ? 0.114f * p[0] + 0.587f * p[1] + 0.299f * p[2] : 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
  }
  /// \brief The packed rgb field of a packedXyz buffer (4 floats a point, rgb in the 4th, as the simulator writes).
  static CloudColour packedRgb(const float* points, int width)
  {
    CloudColour c;
    c.data = reinterpret_cast<const std::uint8_t*>(points) + 12;
    c.row_step = 16 * width;
    c.pixel_step = 16;
    c.bgr = true;
    return c;
  }
};

struct DepthSegmenterConfig
{
  int cell_px = 3;  ///< the cloud is read on a grid of cell_px x cell_px blocks (2: slower, no better)
  /// Half-size of the normal window (cells) up to 1.2 m, to 3.6 m and beyond: the stereo noise grows with range^2,
  /// so the window grows with range; but a wide window blurs the faces of small boxes (a white box at 3.5 m is 16
  /// cells wide). Measured in eval_segmentation: {1, 2, 4} from 2.5 m had recall 84.3 %, precision 87.6 %; these
  /// 90.0 / 91.4 % (89.3 / 91.5 % on 53 other frames); radius 2 beyond 4 m fragments faces (precision 78 %).
  int normal_radius_cells[3] = {1, 2, 3};
  double normal_radius_ranges_m[2] = {1.2, 3.6};
  double depth_jump_rel = 0.04;          ///< neighbours further apart in depth than this fraction of it are not joined
  double max_normal_angle_deg = 10.0;    ///< neighbours' normals within this angle join one region
  double plane_distance_m = 0.008;       ///< a neighbour's offset from the region's tangent plane, at 1 m...
  double plane_distance_per_m2 = 0.005;  ///< ...plus this times range^2 (the stereo noise grows with range^2)
  int min_face_cells = 35;               ///< smaller planar regions are not faces (35 cells of 3x3 px)
  /// Faces farther than this are not proposed: beyond it the depth noise hides the curvature of a tank or a pipe
  /// (a facet of a 0.7 m tank 0.25 m wide bulges 1 cm, the noise at 5 m is 2 cm) and such facets pass for boxes.
  double max_range_m = 4.5;
  double max_rms_ratio = 0.5;       ///< a face's plane residual may be this times the plane distance (else curved)
  double background_margin = 1.25;  ///< a region with a side above this times the catalog's largest dimension,
                                    ///< or a plane it lies in, is background (floor, wall, rows of panels)
  double horizontal_tolerance_deg = 15.0;  ///< with `up` known: a face this close to horizontal is floor or a top
  double orthogonal_tolerance_deg = 25.0;  ///< adjacent faces this close to 90 deg (and convex) are one box
  double class_tolerance = 0.15;           ///< largest relative side error of a catalog match; worse is `unknown`
  double min_face_coverage = 0.15;  ///< a partly seen face must show this share of the catalog face's area (0.4: class
                                    ///< right where the view tells 84.4 %, 0.15: 87.2 %, precision alike)
  /// A face's sides are pulled in from their outermost rim cell by this many sigmas of the spread depth noise gives
  /// the rim across the plane, less one cell (0: not at all; an outline side never past its cells' median)
  double outline_noise_sigmas = 2.0;
  double side_slack_cells = 1.5;  ///< a side may be off by this many cells (at its range) before it counts
  /// With colour: a plane that is no catalog face is cut where a line of colour edges crosses it from side to side
  /// (the seams between flush panels of a row); a cell is on an edge where the grey changes by this much.
  double colour_edge_grey = 6.0;
  double colour_edge_fill = 0.5;   ///< share of a line's cells that must be on an edge
  bool publish_unknown = true;     ///< box-like instances that match no class are published as `unknown`...
  int min_unknown_pixels = 3000;   ///< ...when they have at least this many pixels
  int rim_growth_px = 2;           ///< labels grow this far into unlabelled pixels on the same surface
  int min_instance_pixels = 1500;  ///< instances with fewer labelled pixels are dropped
  /// An instance gets a class only when one of its faces shows this many rim cells of its own outline (something
  /// behind it, a fold away from the camera, a seam, no return): not only the border, occluders and concave edges.
  int min_outline_cells = 12;
  std::string validate() const;
};

/// \brief What one call found (for diagnostics, benchmarks and tests).
struct DepthSegmenterStats
{
  int regions = 0;            ///< planar regions of at least min_face_cells
  int background_planes = 0;  ///< of them, removed as floor/wall/unbounded
  int seams = 0;              ///< of them, blurred edges given back to the faces on either side
  int curved = 0;             ///< of them, removed as not planar or as facets of a curved surface
  int too_far = 0;            ///< of them, beyond max_range_m
  int floor = 0;              ///< of them, removed as horizontal planes that are no box's top (needs `up`)
  int rows_split = 0;         ///< planes split into panels of a row (flush fronts) by the catalog's widths...
  int colour_splits = 0;      ///< ...and by lines of colour edges
  int faces = 0;              ///< faces left
  int instances = 0;          ///< published instances
  int unknown = 0;            ///< of them, matching no catalog class
  int valid_cells = 0;
  double ms = 0.0;          ///< the whole call, and its parts:
  double grid_ms = 0.0;     ///< the grid and its normals
  double regions_ms = 0.0;  ///< growing the planar regions
  double faces_ms = 0.0;    ///< measuring, splitting and grouping the faces
  double labels_ms = 0.0;   ///< classes and the label image
};

/// \brief Holds its scratch buffers (nothing is allocated per frame once warm); one instance per thread.
class DepthSegmenter
{
public:
  /// \brief Throws ConfigError when the configuration is invalid or the catalog is empty.
  DepthSegmenter(const DepthSegmenterConfig& config, const Catalog& catalog);
  ~DepthSegmenter();
  DepthSegmenter(const DepthSegmenter&) = delete;
  DepthSegmenter& operator=(const DepthSegmenter&) = delete;

  /// \brief Labels in the cloud's pixel grid; ids 1..n by decreasing size; class and match score per detection.
  /// An invalid view or a cloud without valid points gives an all-background result of the cloud's size.
  /// `up` is the direction opposite gravity in the cloud's frame when known (from tf), else zero: with it, a
  /// horizontal plane that is no box's top (not joined to a side face at a convex edge) is floor.
  InstanceMasks segment(const CloudView& cloud, DepthSegmenterStats* stats = nullptr,
                        const Eigen::Vector3d& up = Eigen::Vector3d::Zero(), const CloudColour& colour = CloudColour());

  const DepthSegmenterConfig& config() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// \brief Best catalog class for an instance's measured faces (sides in metres, longer first; a side whose end
/// is cut by the image border or hidden behind something nearer is a lower bound): its name (kUnknownClass beyond
/// tolerance), the worst relative side error and a score in (0, 1] that falls to 0.14 at the tolerance. Exposed for
/// tests.
struct ClassMatch
{
  std::string class_name = kUnknownClass;
  bool known() const { return class_name != kUnknownClass; }
  double error = 1e9;
  float score = 0.0f;
};
struct MeasuredFace
{
  double long_side = 0.0, short_side = 0.0;
  bool long_partial = false;   ///< the long side is a lower bound (one of its ends is cut or occluded)
  bool short_partial = false;  ///< the short side is a lower bound
  double slack = 0.0;          ///< how far (m) each side's end may be off from the grid alone (a cell or two)
  /// How the face stands, when the world's up is known. The catalog's boxes are upright (z is their height), so a
  /// vertical face is a front or a side (its vertical side a height), a horizontal one a top.
  enum class Orientation
  {
    any,        ///< up unknown, or the face oblique: every face of every class is tried
    long_up,    ///< vertical, its long side vertical
    short_up,   ///< vertical, its short side vertical
    horizontal  ///< a top (or a bottom seen from below)
  } orientation = Orientation::any;
};
/// A face must cover at least `min_coverage` of the catalog face it is taken for (a fragment fits in every
/// larger face). A partial side's shortfall costs a quarter of its relative size, at most a third of `tolerance`.
ClassMatch matchCatalogClass(const std::vector<MeasuredFace>& faces, const Catalog& catalog, double tolerance,
                             double min_coverage = 0.15);

}  // namespace core
}  // namespace substation_perception
