#include "depth_segmenter_impl.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace substation_perception
{
namespace core
{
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
                              : long_up < tol                                                   ? O::short_up
                                                                                                : O::any;
  }
  face.background = face.size.long_side > max_side || face.area() > max_face_area;
  return face;
}

}  // namespace core
}  // namespace substation_perception
