#include "depth_segmenter_impl.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr float kOutlineNearSideCells = 3.0f;  ///< an outline cell this near a side's line shows that side
}  // namespace

DepthSegmenter::Impl::Rim DepthSegmenter::Impl::rimAt(int r, int cell) const
{
  const DepthGrid& g = finder.grid();
  const PlanarRegion& region = regions[static_cast<std::size_t>(r)];
  const int u = cell % g.width, v = cell / g.width;
  if (u == 0 || v == 0 || u + 1 == g.width || v + 1 == g.height) return Rim::cut;  // the image border
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k)
  {
    const int n = cell + du[k] + dv[k] * g.width;
    if (region_of[static_cast<std::size_t>(n)] == r) continue;
    if (!g.valid[static_cast<std::size_t>(n)]) return Rim::outline;  // no return beyond it
    const float z = g.points[static_cast<std::size_t>(cell)].z();
    const float near_limit = z * static_cast<float>(1.0 - config.depth_jump_rel);
    if (g.points[static_cast<std::size_t>(n)].z() < near_limit) return Rim::cut;  // under an occluder
    // Outwards past the cells still on its plane that no region has (the blur of the normal window) to what the
    // face meets. In front of its plane and joined to it is a concave edge: the floor under a wall, a wall a
    // panel stands against. Behind it, or a flush panel (a seam), is the face's own outline.
    const double tol = finder.planeTolerance(region.mean_range);
    for (int step = 1; step <= config.normal_radius_cells[2] + 2; ++step)
    {
      const int uu = u + step * du[k], vv = v + step * dv[k];
      if (uu < 0 || vv < 0 || uu >= g.width || vv >= g.height) break;
      const int m = vv * g.width + uu;
      if (!g.valid[static_cast<std::size_t>(m)]) break;
      const Eigen::Vector3f& p = g.points[static_cast<std::size_t>(m)];
      const double off = region.normal.dot(p.cast<double>() - region.centroid);
      if (off > tol && p.z() > near_limit) return Rim::concave;
      const int other = region_of[static_cast<std::size_t>(m)];
      if (other >= 0 && other != r)
      {
        // Another plane: at an angle, it folds towards the camera (concave) or away (the box's own side).
        const PlanarRegion& o = regions[static_cast<std::size_t>(other)];
        const bool folds = std::abs(o.normal.dot(region.normal)) < std::cos(config.max_normal_angle_deg * M_PI / 180.0);
        return folds && region.normal.dot(o.centroid - region.centroid) > tol ? Rim::concave : Rim::outline;
      }
      if (off < -tol) break;
    }
    return Rim::outline;
  }
  return Rim::none;  // inside the region
}

cv::Point2f DepthSegmenter::Impl::planeCoords(const PlanarRegion& region, int cell) const
{
  // Orthogonal projection. Along the cell's ray instead (the depth noise runs along it) measured oblique fronts in
  // the simulator 3 % better but the real scenes' masks worse (median IoU 0.91 -> 0.84 from depth alone): small
  // faces' plane normals are not good enough for it.
  const Eigen::Vector3d d = finder.grid().points[static_cast<std::size_t>(cell)].cast<double>() - region.centroid;
  return cv::Point2f(static_cast<float>(d.dot(region.axis_long)), static_cast<float>(d.dot(region.axis_short)));
}

void DepthSegmenter::Impl::trimToOutline(Face& face, const PlanarRegion& region, const cv::Point2f& along_w,
                                         const cv::Point2f& along_h, const bool side_cut[4], float cell_m)
{
  // Depth noise moves a rim cell across the plane by its offset from the plane times the tangent of its ray's
  // incidence (~2 cm at 3 m, oblique): the outermost of a hundred rim cells made a 0.8 m front 0.85-0.93 m, a
  // switchgear. Each side is pulled in from its outermost cell by k sigma of that spread (measured from the cells'
  // own offsets) less the one cell the grid explains, and a side of the face's own outline never past its cells'
  // median. Near the camera the spread is under a cell and nothing moves (real boxes' rounded edges would).
  // eval_segmentation, 40 / 53 frames: class right where the view tells 86.4 / 88.7 -> 89.8 / 90.4 % (with the
  // corner rule in measure: 90.9 / 91.2 %).
  const double k_sigma = config.outline_noise_sigmas;
  if (k_sigma <= 0.0) return;
  const DepthGrid& g = finder.grid();
  float pos[4];
  for (int k = 0; k < 4; ++k)
  {
    std::vector<float>& out = side_coords;
    out.clear();
    const float half = 0.5f * (k < 2 ? face.rect.size.width : face.rect.size.height);
    pos[k] = half;
    const cv::Point2f dir_2d = (k < 2 ? along_w : along_h) * (k % 2 ? 1.0f : -1.0f);
    const Eigen::Vector3d dir = dir_2d.x * region.axis_long + dir_2d.y * region.axis_short;
    double lateral_sq = 0.0;
    for (std::size_t i = 0; i < projected.size(); ++i)
    {
      // An outline side's position from its own outline cells; a cut side's spread from all of its cells.
      if (side_of[i] != k || (!side_cut[k] && cut_flags[i])) continue;
      out.push_back((projected[i] - face.rect.center).dot(dir_2d));
      const Eigen::Vector3d p = g.points[static_cast<std::size_t>(rim_cells[i])].cast<double>();
      const Eigen::Vector3d ray = p.normalized();
      const double along_ray = ray.dot(region.normal);
      if (std::abs(along_ray) < 1e-3) continue;
      const double lateral = region.normal.dot(p - region.centroid) * ray.dot(dir) / along_ray;
      lateral_sq += lateral * lateral;
    }
    if (out.size() < 5) continue;
    const float sigma = static_cast<float>(std::sqrt(lateral_sq / static_cast<double>(out.size())));
    const float trim = std::max(0.0f, static_cast<float>(k_sigma) * sigma - cell_m);
    if (side_cut[k])
    {
      // The face goes on beyond a cut side: it stays a lower bound, only without the noise's excess.
      pos[k] = half - std::min(trim, 0.5f * half);
      continue;
    }
    const auto mid = out.begin() + static_cast<std::ptrdiff_t>((out.size() - 1) / 2);
    std::nth_element(out.begin(), mid, out.end());
    pos[k] = std::min(half, std::max(*mid, half - trim));
  }
  face.rect.center += 0.5f * (pos[1] - pos[0]) * along_w + 0.5f * (pos[3] - pos[2]) * along_h;
  face.rect.size = cv::Size2f(pos[0] + pos[1], pos[2] + pos[3]);
}

Face DepthSegmenter::Impl::measure(int r)
{
  const DepthGrid& g = finder.grid();
  const PlanarRegion& region = regions[static_cast<std::size_t>(r)];
  Face face;
  face.region = r;
  // Its rim: cells on the grid border or next to something nearer (an occluder) mean the face goes on beyond
  // what is seen there. The rim cells alone fix the rectangle (the hull is on the rim).
  projected.clear();
  cut_flags.clear();
  rim_cells.clear();
  for (int cell : region.cells)
  {
    const Rim rim = rimAt(r, cell);
    if (rim == Rim::none) continue;
    if (rim == Rim::outline) ++face.outline_cells;
    const bool cut = rim == Rim::cut;
    projected.push_back(planeCoords(region, cell));
    rim_cells.push_back(cell);
    cut_flags.push_back(cut ? 1 : 0);
  }
  face.rect = cv::minAreaRect(projected);
  // A standing face of an upright box has vertical sides: with up known, its rectangle is the rim's extent along
  // the plane's vertical and horizontal. minAreaRect turns with a slanted outline (a bar across a cabinet seen
  // obliquely, a cut by the image border) and widens the face (eval_segmentation: recall 89.7 -> 92.7 %).
  const bool standing = up.squaredNorm() > 0.0 &&
                        std::abs(region.normal.dot(up)) < std::sin(config.horizontal_tolerance_deg * M_PI / 180.0);
  if (standing)
  {
    cv::Point2f vertical(static_cast<float>(up.dot(region.axis_long)), static_cast<float>(up.dot(region.axis_short)));
    vertical *= 1.0f / std::max(1e-6f, std::sqrt(vertical.dot(vertical)));
    const cv::Point2f horizontal(vertical.y, -vertical.x);
    float h0 = 1e30f, h1 = -1e30f, v0 = 1e30f, v1 = -1e30f;
    for (const cv::Point2f& p : projected)
    {
      h0 = std::min(h0, p.dot(horizontal));
      h1 = std::max(h1, p.dot(horizontal));
      v0 = std::min(v0, p.dot(vertical));
      v1 = std::max(v1, p.dot(vertical));
    }
    face.rect =
        cv::RotatedRect(0.5f * (h0 + h1) * horizontal + 0.5f * (v0 + v1) * vertical, cv::Size2f(h1 - h0, v1 - v0),
                        static_cast<float>(std::atan2(horizontal.y, horizontal.x) * 180.0 / M_PI));
  }
  const float cell_m = g.focal_px > 0.0 ? static_cast<float>(g.cell_px * region.mean_range / g.focal_px) : 0.0f;
  face.size.slack = config.side_slack_cells * cell_m;
  // Which of the rectangle's four sides each cut rim cell lies on: a side is cut when a sixth of its cells are.
  const double angle = face.rect.angle * M_PI / 180.0;
  const cv::Point2f along_w(static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle)));
  const cv::Point2f along_h(-along_w.y, along_w.x);
  int cells_on[4] = {0, 0, 0, 0}, cut_on[4] = {0, 0, 0, 0}, outline_on[4] = {0, 0, 0, 0};  // -w, +w, -h, +h
  side_of.resize(projected.size());
  for (std::size_t k = 0; k < projected.size(); ++k)
  {
    // The side it is nearest to: by distance, not by the larger coordinate (which gave most of a tall face's long
    // sides to its short ends, so a border cutting a long side marked the ends cut too).
    const cv::Point2f q = projected[k] - face.rect.center;
    const float qw = q.dot(along_w), qh = q.dot(along_h);
    const float to_w_end = 0.5f * face.rect.size.width - std::abs(qw);
    const float to_h_end = 0.5f * face.rect.size.height - std::abs(qh);
    const int side = to_w_end <= to_h_end ? (qw < 0 ? 0 : 1) : (qh < 0 ? 2 : 3);
    side_of[k] = side;
    ++cells_on[side];
    cut_on[side] += cut_flags[k];
    if (!cut_flags[k] && std::min(to_w_end, to_h_end) <= kOutlineNearSideCells * cell_m) ++outline_on[side];
  }
  // A side is cut when a sixth of its cells are, unless a third of them are its own outline along its line and a
  // side across it is cut: the image border (or an occluder) runs slanted across an oblique face's plane, and where
  // it crosses a corner its cells are nearer the top than the end it cuts, which made the height of a cabinet whose
  // top is seen a lower bound (a switchgear). Without a side across it cut (a real box's face whose rim is partly
  // cut and partly outline) the rule would let the row split fragment it (real scenes' IoU 0.91 -> 0.84).
  bool many_cut[4], side_cut[4];
  for (int k = 0; k < 4; ++k) many_cut[k] = cut_on[k] > std::max(2, cells_on[k] / 6);
  for (int k = 0; k < 4; ++k)
  {
    const bool across_cut = k < 2 ? (many_cut[2] || many_cut[3]) : (many_cut[0] || many_cut[1]);
    side_cut[k] = many_cut[k] && (!across_cut || outline_on[k] < std::max(3, cells_on[k] / 3));
  }
  trimToOutline(face, region, along_w, along_h, side_cut, cell_m);
  const bool width_is_long = face.rect.size.width >= face.rect.size.height;
  face.size.long_side = std::max(face.rect.size.width, face.rect.size.height);
  face.size.short_side = std::min(face.rect.size.width, face.rect.size.height);
  // The ends of the width are cut -> the width is a lower bound.
  const bool width_partial = side_cut[0] || side_cut[1], height_partial = side_cut[2] || side_cut[3];
  face.size.long_partial = width_is_long ? width_partial : height_partial;
  face.size.short_partial = width_is_long ? height_partial : width_partial;
  face.axis_2d[0] = width_is_long ? along_w : along_h;
  face.axis_2d[1] = width_is_long ? along_h : along_w;
  for (int e = 0; e < 2; ++e)
  {
    face.end_cut[0][e] = width_is_long ? side_cut[e] : side_cut[2 + e];
    face.end_cut[1][e] = width_is_long ? side_cut[2 + e] : side_cut[e];
  }
  if (up.squaredNorm() > 0.0)
  {
    // Which way it stands decides which catalog faces it may be (upright boxes): within the horizontal tolerance.
    const double tol = std::sin(config.horizontal_tolerance_deg * M_PI / 180.0);
    const double n_up = std::abs(region.normal.dot(up));
    const Eigen::Vector3d long_3d = face.axis_2d[0].x * region.axis_long + face.axis_2d[0].y * region.axis_short;
    const double long_up = std::abs(long_3d.dot(up));
    using O = MeasuredFace::Orientation;
    if (n_up > std::cos(config.horizontal_tolerance_deg * M_PI / 180.0))
      face.size.orientation = O::horizontal;
    else if (n_up < tol)
      face.size.orientation = long_up > std::cos(config.horizontal_tolerance_deg * M_PI / 180.0) ? O::long_up
                              : long_up < tol                                                    ? O::short_up
                                                                                                 : O::any;
  }
  face.background = face.size.long_side > max_side || face.area() > max_face_area;
  return face;
}

}  // namespace core
}  // namespace substation_perception
