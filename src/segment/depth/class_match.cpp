#include "substation_perception/segment/depth_segmenter.h"

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
namespace
{
/// Relative error of a measured side against a nominal one. A partial side is a lower bound: being
/// shorter costs a quarter of being longer, so the closest class still wins among those that contain it, and at
/// most `max_shortfall` (a third of the tolerance), so a cabinet seen a third of its height keeps its class:
/// uncapped, eval_segmentation's class right where the view tells was 84.4 %, capped 87.2 %.
double sideError(double measured, double nominal, bool partial, double slack, double max_shortfall)
{
  // Within the slack of the grid (its cells at the face's range) a side counts as exact: small boxes near the
  // camera would otherwise lose their class to a few millimetres of rim.
  const double off = measured - nominal;
  const double rel = (off > 0.0 ? std::max(0.0, off - slack) : std::min(0.0, off + slack)) / nominal;
  if (!partial) return std::fabs(rel);
  return rel > 0.0 ? rel : std::min(-0.25 * rel, max_shortfall);
}

double faceError(const MeasuredFace& f, const Eigen::Vector3d& dims, double min_coverage, double max_shortfall)
{
  double best = 1e9;
  using O = MeasuredFace::Orientation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
    {
      if (i == j) continue;
      // Upright boxes: dims[2] is the height, the vertical side of a standing face, on no top.
      if ((f.orientation == O::long_up && i != 2) || (f.orientation == O::short_up && j != 2) ||
          (f.orientation == O::horizontal && (i == 2 || j == 2)))
        continue;
      // A fragment fits inside every larger face: a partial face must show a good part of the one it is taken for.
      if (f.long_side * f.short_side < min_coverage * dims[i] * dims[j]) continue;
      const double e = std::max(sideError(f.long_side, dims[i], f.long_partial, f.slack, max_shortfall),
                                sideError(f.short_side, dims[j], f.short_partial, f.slack, max_shortfall));
      best = std::min(best, e);
    }
  return best;
}
}  // namespace

ClassMatch matchCatalogClass(const std::vector<MeasuredFace>& faces, const Catalog& catalog, double tolerance,
                             double min_coverage)
{
  ClassMatch best;
  if (faces.empty()) return best;
  for (const auto& entry : catalog.classes())
  {
    double worst = 0.0;
    for (const MeasuredFace& f : faces)
      worst = std::max(worst, faceError(f, entry.second, min_coverage, tolerance / 3.0));
    if (worst < best.error)
    {
      best.error = worst;
      best.class_name = entry.first;
    }
  }
  // score = exp(-2 (e / tol)^2): 1 for an exact match, 0.14 at the tolerance.
  const double x = best.error / tolerance;
  best.score = static_cast<float>(std::exp(-2.0 * x * x));
  if (best.error > tolerance) best.class_name = kUnknownClass;
  return best;
}

}  // namespace core
}  // namespace substation_perception
