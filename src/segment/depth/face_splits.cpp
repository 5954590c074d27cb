#include "depth_segmenter_impl.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace substation_perception
{
namespace core
{
bool DepthSegmenter::Impl::splitRow(const Face& face)
{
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
          const double row = face.side(axis), across = face.side(1 - axis);
          const bool row_cut = face.end_cut[axis][0] || face.end_cut[axis][1];
          // The panels' other side must measure their height, and be seen whole: a plane running out of the image
          // could be anything (splitting those fragmented cut cabinets: eval_segmentation recall 87.7 -> 89.7 %).
          const double e_across = std::abs(across / b - 1.0);
          if (e_across > tol) continue;
          if (axis == 0 ? face.size.short_partial : face.size.long_partial) continue;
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
  const double half = 0.5 * face.side(best.axis);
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
  return (planeCoords(regions[static_cast<std::size_t>(face.region)], cell) - face.rect.center).dot(dir);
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
  const PlanarRegion& region = regions[static_cast<std::size_t>(face.region)];
  const double cell_m = g.cell_px * region.mean_range / g.focal_px;
  // A seam between two panels is a line of colour edges across the whole face: in bins one cell wide along an
  // axis of the rectangle, a bin where most cells are edge cells. Lines nearer than the catalog's smallest side
  // to an end or to each other are the face's own outline or texture.
  double min_side = 1e9;
  for (const auto& entry : catalog.classes()) min_side = std::min(min_side, entry.second.minCoeff());
  for (int axis = 0; axis < 2; ++axis)
  {
    const double half = 0.5 * face.side(axis);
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

}  // namespace core
}  // namespace substation_perception
