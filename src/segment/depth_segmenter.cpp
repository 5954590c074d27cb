#include "substation_perception/segment/depth_segmenter.h"

#include "planar_regions.h"
#include "substation_perception/common/config_error.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>

namespace substation_perception
{
namespace core
{
std::string DepthSegmenterConfig::validate() const
{
  if (cell_px < 1 || cell_px > 4) return "cell_px must be in [1, 4]";
  if (normal_radius_cells[0] < 1 || normal_radius_cells[1] < normal_radius_cells[0] ||
      normal_radius_cells[2] < normal_radius_cells[1] || normal_radius_cells[2] > 16)
    return "normal_radius_cells must be increasing, in [1, 16]";
  if (!(normal_radius_ranges_m[0] > 0.0 && normal_radius_ranges_m[1] > normal_radius_ranges_m[0]))
    return "normal_radius_ranges_m must be increasing and > 0";
  if (!(depth_jump_rel > 0.0 && depth_jump_rel < 1.0)) return "depth_jump_rel must be in (0, 1)";
  if (!(max_normal_angle_deg > 0.0 && max_normal_angle_deg < 45.0)) return "max_normal_angle_deg must be in (0, 45)";
  if (!(plane_distance_m > 0.0) || plane_distance_per_m2 < 0.0) return "plane distances must be > 0 and >= 0";
  if (min_face_cells < 4) return "min_face_cells must be >= 4";
  if (!(max_range_m > 0.0)) return "max_range_m must be > 0";
  if (!(max_rms_ratio > 0.0)) return "max_rms_ratio must be > 0";
  if (!(background_margin >= 1.0)) return "background_margin must be >= 1";
  if (!(orthogonal_tolerance_deg > 0.0 && orthogonal_tolerance_deg < 45.0))
    return "orthogonal_tolerance_deg must be in (0, 45)";
  if (!(class_tolerance > 0.0 && class_tolerance < 1.0)) return "class_tolerance must be in (0, 1)";
  if (!(min_face_coverage >= 0.0 && min_face_coverage <= 1.0)) return "min_face_coverage must be in [0, 1]";
  if (!(side_slack_cells >= 0.0)) return "side_slack_cells must be >= 0";
  if (!(colour_edge_grey > 0.0) || !(colour_edge_fill > 0.0 && colour_edge_fill <= 1.0))
    return "colour_edge_grey must be > 0 and colour_edge_fill in (0, 1]";
  if (min_instance_pixels < 1 || min_unknown_pixels < 1)
    return "min_instance_pixels and min_unknown_pixels must be >= 1";
  return std::string();
}

namespace
{
/// A face: a planar region that survived, with its measured rectangle and how its rim ends.
struct Face
{
  int region = -1;
  MeasuredFace size;
  double area = 0.0;
  bool background = false;
  int group = -1;
  cv::RotatedRect rect;           ///< in the plane's (axis_long, axis_short) coordinates
  cv::Point2f axis_2d[2];         ///< the rectangle's long and short directions in those coordinates
  double length[2] = {0.0, 0.0};  ///< its long and short sides (m)
  bool end_cut[2][2] = {{false, false}, {false, false}};  ///< [axis][towards -axis_2d, +axis_2d] cut or occluded
};

int findRoot(std::vector<int>& parent, int i)
{
  while (parent[static_cast<std::size_t>(i)] != i)
  {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}
}  // namespace

struct DepthSegmenter::Impl
{
  DepthSegmenterConfig config;
  Catalog catalog;
  double max_side = 0.0;       ///< longest side a face of the catalog has, times the margin
  double max_face_area = 0.0;  ///< largest face area of the catalog, times the margin squared
  PlanarRegionFinder finder;
  std::vector<PlanarRegion> regions;
  std::vector<int> region_of;
  std::vector<cv::Point2f> projected;
  std::vector<int> cut_flags;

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

  Face measure(int r);
  /// A row of identical panels with flush fronts shows as one plane without a depth step between them: a face
  /// that is k catalog widths long and one catalog height across is split into k panels (doc/depth_segmenter.md).
  bool splitRow(const Face& face);
  /// With colour: a face that is no catalog face is cut along lines of colour edges that cross it (the seams
  /// between flush panels, which show no depth step).
  bool splitByColour(const Face& face);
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

DepthSegmenter::DepthSegmenter(const DepthSegmenterConfig& config, const Catalog& catalog)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("depth_segmenter", problem);
  if (catalog.empty()) throw ConfigError("catalog", "is empty: the depth segmenter names instances by catalog class");
  impl_.reset(new Impl(config, catalog));
}

DepthSegmenter::~DepthSegmenter() = default;

const DepthSegmenterConfig& DepthSegmenter::config() const
{
  return impl_->config;
}

Face DepthSegmenter::Impl::measure(int r)
{
  const DepthGrid& g = finder.grid();
  const PlanarRegion& region = regions[static_cast<std::size_t>(r)];
  Face face;
  face.region = r;
  // Its rim: cells on the grid border or next to something nearer (an occluder) mean the face goes on beyond
  // what is seen there. The rim cells alone fix the rectangle (the hull is on the rim).
  const int offsets[4] = {1, -1, g.width, -g.width};
  projected.clear();
  cut_flags.clear();
  for (int cell : region.cells)
  {
    const int u = cell % g.width, v = cell / g.width;
    bool on_rim = false, cut = false;
    if (u == 0 || v == 0 || u + 1 == g.width || v + 1 == g.height)
      on_rim = cut = true;
    else
      for (int k = 0; k < 4; ++k)
      {
        const int n = cell + offsets[k];
        if (region_of[static_cast<std::size_t>(n)] == r) continue;
        on_rim = true;
        cut = g.valid[static_cast<std::size_t>(n)] &&
              g.points[static_cast<std::size_t>(n)].z() <
                  g.points[static_cast<std::size_t>(cell)].z() * (1.0 - config.depth_jump_rel);
        break;
      }
    if (!on_rim) continue;
    const Eigen::Vector3d d = g.points[static_cast<std::size_t>(cell)].cast<double>() - region.centroid;
    projected.emplace_back(static_cast<float>(d.dot(region.axis_long)), static_cast<float>(d.dot(region.axis_short)));
    cut_flags.push_back(cut ? 1 : 0);
  }
  face.rect = cv::minAreaRect(projected);
  // The rim cells' centres sit half a cell inside the outline, but the rims also collect flying pixels on the
  // plane: adding the cell's footprint made sides ~3 % long and the classes worse (eval_segmentation), so not.
  const bool width_is_long = face.rect.size.width >= face.rect.size.height;
  face.size.long_side = std::max(face.rect.size.width, face.rect.size.height);
  face.size.short_side = std::min(face.rect.size.width, face.rect.size.height);
  face.size.slack = g.focal_px > 0.0 ? config.side_slack_cells * g.cell_px * region.mean_range / g.focal_px : 0.0;
  face.area = face.size.long_side * face.size.short_side;
  // Which of the rectangle's four sides each cut rim cell lies on: a side is cut when a sixth of its cells are.
  const double angle = face.rect.angle * M_PI / 180.0;
  const cv::Point2f along_w(static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle)));
  const cv::Point2f along_h(-along_w.y, along_w.x);
  int cells_on[4] = {0, 0, 0, 0}, cut_on[4] = {0, 0, 0, 0};  // -w, +w ends, -h, +h ends
  for (std::size_t k = 0; k < projected.size(); ++k)
  {
    const cv::Point2f q = projected[k] - face.rect.center;
    const float sw = q.dot(along_w) / (0.5f * face.rect.size.width + 1e-6f);
    const float sh = q.dot(along_h) / (0.5f * face.rect.size.height + 1e-6f);
    const int side = std::abs(sw) * face.rect.size.width >= std::abs(sh) * face.rect.size.height ? (sw < 0 ? 0 : 1)
                                                                                                 : (sh < 0 ? 2 : 3);
    ++cells_on[side];
    cut_on[side] += cut_flags[k];
  }
  bool side_cut[4];
  for (int k = 0; k < 4; ++k) side_cut[k] = cut_on[k] > std::max(2, cells_on[k] / 6);
  // The ends of the width are cut -> the width is a lower bound.
  const bool width_partial = side_cut[0] || side_cut[1], height_partial = side_cut[2] || side_cut[3];
  face.size.long_partial = width_is_long ? width_partial : height_partial;
  face.size.short_partial = width_is_long ? height_partial : width_partial;
  face.axis_2d[0] = width_is_long ? along_w : along_h;
  face.axis_2d[1] = width_is_long ? along_h : along_w;
  face.length[0] = face.size.long_side;
  face.length[1] = face.size.short_side;
  for (int e = 0; e < 2; ++e)
  {
    face.end_cut[0][e] = width_is_long ? side_cut[e] : side_cut[2 + e];
    face.end_cut[1][e] = width_is_long ? side_cut[2 + e] : side_cut[e];
  }
  face.background = face.size.long_side > max_side || face.area > max_face_area;
  return face;
}

bool DepthSegmenter::Impl::splitRow(const Face& face)
{
  // Only faces that are no catalog face themselves.
  if (matchCatalogClass({face.size}, catalog, config.class_tolerance).class_name != "unknown") return false;
  const double tol = config.class_tolerance;
  struct Split
  {
    int axis = -1, count = 0, from_end = -1;  ///< from_end: -1 equal strips, else the uncut end strips start at
    double width = 0.0, error = 1e9;
  } best;
  for (const auto& entry : catalog.classes())
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
      {
        if (i == j) continue;
        const double a = entry.second[i], b = entry.second[j];  // a along the row, b across it
        for (int axis = 0; axis < 2; ++axis)
        {
          const double row = face.length[axis], across = face.length[1 - axis];
          const bool row_cut = face.end_cut[axis][0] || face.end_cut[axis][1];
          // The panels' other side must measure their height, cut or not: a plane running out of the image
          // shorter than that (the floor) could be anything.
          const double e_across = std::abs(across / b - 1.0);
          if (e_across > tol) continue;
          Split c;
          c.axis = axis;
          if (!row_cut)
          {
            c.count = static_cast<int>(std::lround(row / a));
            c.width = row / std::max(1, c.count);
            c.error = std::max(e_across, std::abs(c.width / a - 1.0));
          }
          else if (face.end_cut[axis][0] != face.end_cut[axis][1])
          {
            c.count = static_cast<int>(std::ceil(row / a - tol));
            c.width = a;
            c.from_end = face.end_cut[axis][0] ? 1 : 0;
            c.error = e_across;
          }
          if (c.count >= 2 && c.count <= 12 && c.error < tol && c.error < best.error) best = c;
        }
      }
  if (best.axis < 0) return false;
  // Strip boundaries along the row direction, from the rectangle's centre (-half at one end, +half at the other).
  const double half = 0.5 * face.length[best.axis];
  std::vector<double> cuts;
  for (int k = 1; k < best.count; ++k)
    cuts.push_back(best.from_end == 1 ? half - k * best.width : -half + k * best.width);
  std::sort(cuts.begin(), cuts.end());
  splitAlong(face, face.axis_2d[best.axis], cuts);
  return true;
}

/// Coordinate of a region's cell along `dir` in the face rectangle's plane coordinates, from its centre.
double DepthSegmenter::Impl::along(const Face& face, int cell, const cv::Point2f& dir) const
{
  const PlanarRegion& region = regions[static_cast<std::size_t>(face.region)];
  const Eigen::Vector3d d = finder.grid().points[static_cast<std::size_t>(cell)].cast<double>() - region.centroid;
  const cv::Point2f q(static_cast<float>(d.dot(region.axis_long)) - face.rect.center.x,
                      static_cast<float>(d.dot(region.axis_short)) - face.rect.center.y);
  return q.dot(dir);
}

void DepthSegmenter::Impl::splitAlong(const Face& face, const cv::Point2f& dir, const std::vector<double>& cuts)
{
  // The first strip keeps the region's index; the others are appended (and measured when the loop reaches them).
  std::vector<PlanarRegion> strips(cuts.size() + 1);
  for (int cell : regions[static_cast<std::size_t>(face.region)].cells)
  {
    const double s = along(face, cell, dir);
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(cuts.begin(), cuts.end(), s) - cuts.begin());
    strips[k].cells.push_back(cell);
  }
  const int first = face.region;
  bool first_done = false;
  for (PlanarRegion& strip : strips)
  {
    if (strip.cells.empty()) continue;
    finder.fitPlane(strip);
    const int index = first_done ? static_cast<int>(regions.size()) : first;
    for (int cell : strip.cells) region_of[static_cast<std::size_t>(cell)] = index;
    if (first_done)
      regions.push_back(std::move(strip));
    else
      regions[static_cast<std::size_t>(first)] = std::move(strip);
    first_done = true;
  }
}

bool DepthSegmenter::Impl::splitByColour(const Face& face)
{
  const DepthGrid& g = finder.grid();
  if (g.colour_edge.empty() || g.focal_px <= 0.0) return false;
  if (matchCatalogClass({face.size}, catalog, config.class_tolerance).class_name != "unknown") return false;
  const PlanarRegion& region = regions[static_cast<std::size_t>(face.region)];
  const double cell_m = g.cell_px * region.mean_range / g.focal_px;
  // A seam between two panels is a line of colour edges across the whole face: in bins one cell wide along an
  // axis of the rectangle, a bin where most cells are edge cells. Lines nearer than the catalog's smallest side
  // to an end or to each other are the face's own outline or texture.
  double min_side = 1e9;
  for (const auto& entry : catalog.classes()) min_side = std::min(min_side, entry.second.minCoeff());
  for (int axis = 0; axis < 2; ++axis)
  {
    const double half = 0.5 * face.length[axis];
    const int bins = static_cast<int>(2.0 * half / cell_m) + 1;
    if (bins < 3) continue;
    std::vector<int> count(static_cast<std::size_t>(bins), 0), edges(static_cast<std::size_t>(bins), 0);
    for (int cell : region.cells)
    {
      const int b =
          std::min(bins - 1, std::max(0, static_cast<int>((along(face, cell, face.axis_2d[axis]) + half) / cell_m)));
      ++count[static_cast<std::size_t>(b)];
      edges[static_cast<std::size_t>(b)] += g.colour_edge[static_cast<std::size_t>(cell)];
    }
    std::vector<double> cuts;
    double best_share = 0.0, best_at = 0.0;
    const auto flush = [&]()
    {
      if (best_share > 0.0 && best_at - (-half) >= 0.8 * min_side && half - best_at >= 0.8 * min_side &&
          (cuts.empty() || best_at - cuts.back() >= 0.8 * min_side))
        cuts.push_back(best_at);
      best_share = 0.0;
    };
    for (int b = 0; b < bins; ++b)
    {
      const double share =
          count[static_cast<std::size_t>(b)] >= 3
              ? static_cast<double>(edges[static_cast<std::size_t>(b)]) / count[static_cast<std::size_t>(b)]
              : 0.0;
      if (share >= config.colour_edge_fill)
      {
        if (share > best_share) best_share = share, best_at = -half + (b + 0.5) * cell_m;
      }
      else
        flush();
    }
    flush();
    if (cuts.empty()) continue;
    splitAlong(face, face.axis_2d[axis], cuts);
    return true;
  }
  return false;
}

std::vector<int> DepthSegmenter::Impl::countTouching(const std::vector<int>& node_of_region, std::size_t n) const
{
  // Cell pairs that join two nodes (depth-continuous 4-neighbours in different regions), per pair of nodes.
  const DepthGrid& g = finder.grid();
  std::vector<int> touching(n * n, 0);
  for (int v = 0; v < g.height; ++v)
    for (int u = 0; u < g.width; ++u)
    {
      const int a = v * g.width + u;
      const int ra = region_of[static_cast<std::size_t>(a)];
      if (ra < 0) continue;
      const int na = node_of_region[static_cast<std::size_t>(ra)];
      if (na < 0) continue;
      for (int b : {u + 1 < g.width ? a + 1 : -1, v + 1 < g.height ? a + g.width : -1})
      {
        if (b < 0) continue;
        const int rb = region_of[static_cast<std::size_t>(b)];
        if (rb < 0 || rb == ra) continue;
        const int nb = node_of_region[static_cast<std::size_t>(rb)];
        if (nb < 0 || nb == na || !finder.depthContinuous(a, b)) continue;
        ++touching[static_cast<std::size_t>(na) * n + static_cast<std::size_t>(nb)];
        ++touching[static_cast<std::size_t>(nb) * n + static_cast<std::size_t>(na)];
      }
    }
  return touching;
}

void DepthSegmenter::Impl::absorbSeams(DepthSegmenterStats& stats)
{
  // Faces of a box meet at right angles, panels of a row at none. A region meeting a much larger one at an angle
  // in between is the seam the normal window blurred along their edge: its cells go back to the planes around
  // it. Two of a size that meet so are facets of a curved surface (a tank, a pipe): neither is a face.
  const std::size_t n = regions.size();
  std::vector<int> node(n);
  std::iota(node.begin(), node.end(), 0);
  const std::vector<int> touching = countTouching(node, n);
  const double orthogonal_cos = std::sin(config.orthogonal_tolerance_deg * M_PI / 180.0);
  const double parallel_cos = std::cos(config.max_normal_angle_deg * M_PI / 180.0);
  std::vector<char> seam(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
    {
      if (touching[i * n + j] < 3) continue;
      const double c = std::abs(regions[i].normal.dot(regions[j].normal));
      if (c <= orthogonal_cos || c >= parallel_cos) continue;
      const std::size_t ni = regions[i].cells.size(), nj = regions[j].cells.size();
      if (10 * std::min(ni, nj) >= 3 * std::max(ni, nj))
        regions[i].curved = regions[j].curved = true;
      else
        seam[ni < nj ? i : j] = 1;
    }
  const int seams_before = stats.seams;
  for (std::size_t r = 0; r < n; ++r)
  {
    if (!seam[r]) continue;
    for (int cell : regions[r].cells) region_of[static_cast<std::size_t>(cell)] = -1;
    regions[r].cells.clear();
    ++stats.seams;
  }
  if (stats.seams > seams_before) finder.extendToPlanes(regions, region_of, config.normal_radius_cells[2] + 2);
}

void DepthSegmenter::Impl::groupFaces(std::vector<Face>& faces)
{
  const std::size_t n = faces.size();
  std::vector<int> face_of_region(regions.size(), -1);
  for (std::size_t f = 0; f < n; ++f) face_of_region[static_cast<std::size_t>(faces[f].region)] = static_cast<int>(f);
  const std::vector<int> touching = countTouching(face_of_region, n);
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const double max_cos = std::sin(config.orthogonal_tolerance_deg * M_PI / 180.0);
  // Candidate joins, the longest shared edge first; a join is made only when every face of the one group is at
  // right angles to every face of the other (a box shows at most three faces, mutually orthogonal), so two
  // panels of a row are never joined through the floor's edge or a seam.
  struct Join
  {
    std::size_t i, j;
    int touching;
  };
  std::vector<Join> joins;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
    {
      if (touching[i * n + j] < 3) continue;
      const PlanarRegion& a = regions[static_cast<std::size_t>(faces[i].region)];
      const PlanarRegion& b = regions[static_cast<std::size_t>(faces[j].region)];
      if (std::abs(a.normal.dot(b.normal)) > max_cos) continue;
      // Convex: each face's centre lies behind the other's plane (a box seen from outside; a box standing on
      // the floor makes a concave edge with it).
      const double tol = finder.planeTolerance(std::max(a.mean_range, b.mean_range));
      if (a.normal.dot(b.centroid - a.centroid) > tol || b.normal.dot(a.centroid - b.centroid) > tol) continue;
      joins.push_back(Join{i, j, touching[i * n + j]});
    }
  std::sort(joins.begin(), joins.end(), [](const Join& x, const Join& y) { return x.touching > y.touching; });
  for (const Join& join : joins)
  {
    const int gi = findRoot(parent, static_cast<int>(join.i)), gj = findRoot(parent, static_cast<int>(join.j));
    if (gi == gj) continue;
    bool orthogonal = true;
    for (std::size_t p = 0; p < n && orthogonal; ++p)
      for (std::size_t q = 0; q < n && orthogonal; ++q)
        if (findRoot(parent, static_cast<int>(p)) == gi && findRoot(parent, static_cast<int>(q)) == gj)
          orthogonal = std::abs(regions[static_cast<std::size_t>(faces[p].region)].normal.dot(
                           regions[static_cast<std::size_t>(faces[q].region)].normal)) <= max_cos;
    if (orthogonal) parent[static_cast<std::size_t>(gi)] = gj;
  }
  for (std::size_t f = 0; f < n; ++f) faces[f].group = findRoot(parent, static_cast<int>(f));
}

int DepthSegmenter::Impl::dropFloor(std::vector<Face>& faces, const Eigen::Vector3d& up)
{
  const double cos_horizontal = std::cos(config.horizontal_tolerance_deg * M_PI / 180.0);
  std::map<int, int> group_size;
  for (const Face& f : faces)
    if (f.group >= 0) ++group_size[f.group];
  int dropped = 0;
  for (Face& f : faces)
  {
    if (f.group < 0 || group_size[f.group] > 1) continue;
    if (std::abs(regions[static_cast<std::size_t>(f.region)].normal.dot(up)) < cos_horizontal) continue;
    f.group = -1;
    ++dropped;
  }
  return dropped;
}

InstanceMasks DepthSegmenter::Impl::label(const CloudView& cloud, std::vector<Face>& faces, DepthSegmenterStats& stats)
{
  const DepthGrid& g = finder.grid();
  InstanceMasks out = InstanceMasks::empty(cloud.width, cloud.height);
  // Instances: the groups, with their faces' sizes matched against the catalog.
  struct Instance
  {
    std::vector<MeasuredFace> faces;
    int cells = 0;
    double range = 0.0;
    ClassMatch match;
    std::uint16_t id = 0;
  };
  std::vector<Instance> instances(faces.size());
  // Faces seen at a grazing angle are slivers whose sides say little: a face with under a sixth of the cells of
  // its instance's largest one is labelled with it but not measured against the catalog.
  std::vector<int> largest(faces.size(), 0);
  for (const Face& f : faces)
    if (f.group >= 0)
      largest[static_cast<std::size_t>(f.group)] =
          std::max(largest[static_cast<std::size_t>(f.group)],
                   static_cast<int>(regions[static_cast<std::size_t>(f.region)].cells.size()));
  for (const Face& f : faces)
  {
    if (f.group < 0) continue;
    const int cells = static_cast<int>(regions[static_cast<std::size_t>(f.region)].cells.size());
    if (6 * cells >= largest[static_cast<std::size_t>(f.group)])
      instances[static_cast<std::size_t>(f.group)].faces.push_back(f.size);
    instances[static_cast<std::size_t>(f.group)].range = regions[static_cast<std::size_t>(f.region)].mean_range;
    instances[static_cast<std::size_t>(f.group)].cells += cells;
  }
  std::vector<int> order;
  for (std::size_t i = 0; i < instances.size(); ++i)
  {
    Instance& inst = instances[i];
    if (inst.faces.empty()) continue;
    inst.match = matchCatalogClass(inst.faces, catalog, config.class_tolerance, config.min_face_coverage);
    if (inst.cells * g.cell_px * g.cell_px < config.min_instance_pixels) continue;
    // An unknown instance must at least look like an object: slivers along edges and patches of curved surfaces
    // are not worth a detection.
    if (inst.match.class_name == "unknown" &&
        (!config.publish_unknown || inst.cells * g.cell_px * g.cell_px < config.min_unknown_pixels))
      continue;
    order.push_back(static_cast<int>(i));
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b)
            { return instances[static_cast<std::size_t>(a)].cells > instances[static_cast<std::size_t>(b)].cells; });
  if (order.size() > 65535) order.resize(65535);
  for (std::size_t k = 0; k < order.size(); ++k)
  {
    Instance& inst = instances[static_cast<std::size_t>(order[k])];
    inst.id = static_cast<std::uint16_t>(k + 1);
    Detection2D d;
    d.id = inst.id;
    d.class_name = inst.match.class_name;
    d.score = inst.match.score;
    out.detections.push_back(d);
    if (d.class_name == "unknown") ++stats.unknown;
  }
  stats.instances = static_cast<int>(out.detections.size());

  // Cell -> id, then each pixel takes its cell's id where its own depth is on that cell's surface.
  std::vector<std::uint16_t> cell_id(static_cast<std::size_t>(g.size()), 0);
  for (const Face& f : faces)
  {
    if (f.group < 0) continue;
    const std::uint16_t id = instances[static_cast<std::size_t>(f.group)].id;
    if (id == 0) continue;
    for (int cell : regions[static_cast<std::size_t>(f.region)].cells) cell_id[static_cast<std::size_t>(cell)] = id;
  }
  const int c = g.cell_px;
  for (int cell = 0; cell < g.size(); ++cell)
  {
    const std::uint16_t id = cell_id[static_cast<std::size_t>(cell)];
    if (id == 0) continue;
    const int u0 = (cell % g.width) * c, v0 = (cell / g.width) * c;
    const float zc = g.points[static_cast<std::size_t>(cell)].z();
    const float jump = static_cast<float>(config.depth_jump_rel) * zc;
    for (int v = v0; v < v0 + c; ++v)
    {
      const std::uint8_t* p = cloud.data + static_cast<std::size_t>(v) * cloud.row_step +
                              static_cast<std::size_t>(u0) * cloud.point_step + cloud.z_offset;
      std::uint16_t* labels = out.labels.data() + static_cast<std::size_t>(v) * cloud.width + u0;
      for (int u = 0; u < c; ++u, p += cloud.point_step)
      {
        float z;
        std::memcpy(&z, p, sizeof(float));
        if (z > 0.0f && std::abs(z - zc) < jump) labels[u] = id;
      }
    }
  }
  growIntoRims(cloud, out);
  updateRois(out);
  return out;
}

void DepthSegmenter::Impl::growIntoRims(const CloudView& cloud, InstanceMasks& out)
{
  // The grid's outermost cells stop up to a cell short of an object's outline: labels grow into unlabelled
  // neighbours on the same surface (depth-continuous), one pixel a pass, working only along the labels' edges.
  const int w = cloud.width, h = cloud.height;
  const auto depthAt = [&](int i)
  {
    float z;
    std::memcpy(&z,
                cloud.data + static_cast<std::size_t>(i / w) * cloud.row_step +
                    static_cast<std::size_t>(i % w) * cloud.point_step + cloud.z_offset,
                sizeof(float));
    return z > 0.0f ? z : std::numeric_limits<float>::quiet_NaN();
  };
  const float jump = static_cast<float>(config.depth_jump_rel);
  frontier.clear();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
    {
      const int i = v * w + u;
      if (out.labels[static_cast<std::size_t>(i)] == 0) continue;
      if ((u > 0 && out.labels[static_cast<std::size_t>(i - 1)] == 0) ||
          (u + 1 < w && out.labels[static_cast<std::size_t>(i + 1)] == 0) ||
          (v > 0 && out.labels[static_cast<std::size_t>(i - w)] == 0) ||
          (v + 1 < h && out.labels[static_cast<std::size_t>(i + w)] == 0))
        frontier.push_back(i);
    }
  for (int pass = 0; pass < config.rim_growth_px && !frontier.empty(); ++pass)
  {
    next_frontier.clear();
    for (const int i : frontier)
    {
      const int u = i % w, v = i / w;
      const std::uint16_t id = out.labels[static_cast<std::size_t>(i)];
      const float zi = depthAt(i);
      for (const int n : {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1, v + 1 < h ? i + w : -1})
      {
        if (n < 0 || out.labels[static_cast<std::size_t>(n)] != 0) continue;
        const float zn = depthAt(n);
        if (!(std::abs(zn - zi) < jump * zn)) continue;
        out.labels[static_cast<std::size_t>(n)] = id;  // first come: the nearer of two growing labels
        next_frontier.push_back(n);
      }
    }
    frontier.swap(next_frontier);
  }
}

InstanceMasks DepthSegmenter::segment(const CloudView& cloud, DepthSegmenterStats* stats_out, const Eigen::Vector3d& up,
                                      const CloudColour& colour)
{
  const auto start = std::chrono::steady_clock::now();
  DepthSegmenterStats stats;
  Impl& m = *impl_;
  if (!cloud.validate().empty() || cloud.width < 2 * m.config.cell_px || cloud.height < 2 * m.config.cell_px ||
      !m.finder.buildGrid(cloud, colour))
  {
    if (stats_out) *stats_out = stats;
    return InstanceMasks::empty(cloud.width, cloud.height);
  }
  stats.valid_cells = m.finder.grid().valid_cells;
  const auto since = [&start]()
  { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(); };
  stats.grid_ms = since();
  m.finder.growRegions(m.regions, m.region_of);
  m.finder.extendToPlanes(m.regions, m.region_of, m.config.normal_radius_cells[2] + 2);
  m.absorbSeams(stats);
  stats.regions_ms = since() - stats.grid_ms;
  stats.regions = static_cast<int>(m.regions.size());

  std::vector<Face> faces, background;
  const std::size_t grown = m.regions.size();
  for (std::size_t r = 0; r < m.regions.size(); ++r)
  {
    PlanarRegion& region = m.regions[r];
    if (region.cells.empty()) continue;  // a seam, given back to its neighbours
    if (region.curved)
    {
      ++stats.curved;
      continue;
    }
    if (r < grown) m.finder.fitPlane(region);
    if (region.mean_range > m.config.max_range_m)
    {
      ++stats.too_far;
      continue;
    }
    if (region.rms > m.config.max_rms_ratio * m.finder.planeTolerance(region.mean_range))
    {
      ++stats.curved;
      continue;
    }
    Face f = m.measure(static_cast<int>(r));
    if (r < grown && m.splitByColour(f))
    {
      ++stats.colour_splits;
      f = m.measure(static_cast<int>(r));  // the first panel now; the others were appended and come later
    }
    else if (r < grown && m.splitRow(f))
    {
      ++stats.rows_split;
      f = m.measure(static_cast<int>(r));
    }
    (f.background ? background : faces).push_back(f);
  }

  // Pieces of a background plane (the floor between boxes, a wall behind a post) are background too.
  std::vector<Face> kept;
  for (const Face& f : faces)
  {
    const PlanarRegion& a = m.regions[static_cast<std::size_t>(f.region)];
    bool on_background = false;
    for (const Face& b : background)
    {
      const PlanarRegion& p = m.regions[static_cast<std::size_t>(b.region)];
      if (b.area < 3.0 * m.max_face_area) continue;  // only planes far larger than any box, never a row of panels
      if (std::abs(a.normal.dot(p.normal)) > std::cos(5.0 * M_PI / 180.0) &&
          std::abs(p.normal.dot(a.centroid - p.centroid)) < m.finder.planeTolerance(a.mean_range) + 0.02)
        on_background = true;
    }
    if (!on_background) kept.push_back(f);
  }
  stats.background_planes = static_cast<int>(background.size() + faces.size() - kept.size());
  stats.faces = static_cast<int>(kept.size());
  m.groupFaces(kept);
  if (up.squaredNorm() > 0.0) stats.floor = m.dropFloor(kept, up.normalized());
  stats.faces_ms = since() - stats.grid_ms - stats.regions_ms;
  InstanceMasks out = m.label(cloud, kept, stats);
  stats.ms = since();
  stats.labels_ms = stats.ms - stats.grid_ms - stats.regions_ms - stats.faces_ms;
  if (stats_out) *stats_out = stats;
  return out;
}

}  // namespace core
}  // namespace substation_perception
