#include "depth_segmenter_impl.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace substation_perception
{
namespace core
{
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
  for (int cell : region.cells)
  {
    const Rim rim = rimAt(r, cell);
    if (rim == Rim::none) continue;
    if (rim == Rim::outline) ++face.outline_cells;
    const bool cut = rim == Rim::cut;
    projected.push_back(planeCoords(region, cell));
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
  // The rim cells' centres sit half a cell inside the outline, but the rims also collect flying pixels on the
  // plane: adding the cell's footprint made sides ~3 % long and the classes worse (eval_segmentation), so not.
  const bool width_is_long = face.rect.size.width >= face.rect.size.height;
  face.size.long_side = std::max(face.rect.size.width, face.rect.size.height);
  face.size.short_side = std::min(face.rect.size.width, face.rect.size.height);
  face.size.slack = g.focal_px > 0.0 ? config.side_slack_cells * g.cell_px * region.mean_range / g.focal_px : 0.0;
  // Which of the rectangle's four sides each cut rim cell lies on: a side is cut when a sixth of its cells are.
  const double angle = face.rect.angle * M_PI / 180.0;
  const cv::Point2f along_w(static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle)));
  const cv::Point2f along_h(-along_w.y, along_w.x);
  int cells_on[4] = {0, 0, 0, 0}, cut_on[4] = {0, 0, 0, 0};  // -w, +w ends, -h, +h ends
  for (std::size_t k = 0; k < projected.size(); ++k)
  {
    // The side it is nearest to: by distance, not by the larger coordinate (which gave most of a tall face's long
    // sides to its short ends, so a border cutting a long side marked the ends cut too).
    const cv::Point2f q = projected[k] - face.rect.center;
    const float qw = q.dot(along_w), qh = q.dot(along_h);
    const float to_w_end = 0.5f * face.rect.size.width - std::abs(qw);
    const float to_h_end = 0.5f * face.rect.size.height - std::abs(qh);
    const int side = to_w_end <= to_h_end ? (qw < 0 ? 0 : 1) : (qh < 0 ? 2 : 3);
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
