/// \file
/// \brief Whether a view of a box can tell its catalog class at all, from the ground truth alone (eval_segmentation):
/// a cabinet cut by the image border on all sides shows a face that fits inside several classes, and no segmenter
/// can name it. The class is scored only where the visible extents rule out every other class by more than the
/// tolerance (the "where catalog sizes differ by more than 10 %").
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace seg_eval
{
/// \brief How much of a box is seen along each of its axes (box frame: x width, y depth, z height).
struct VisibleExtent
{
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  ///< 2nd-98th percentile span of its visible points (m)
  bool whole[3] = {false, false, false};             ///< both ends of the axis seen (span >= 90 % of the side)
};

/// \brief `points`: x, y, z of pixel i at points[stride * i]; the points of label `id` in `labels` are the box's.
inline VisibleExtent visibleExtent(const float* points, int stride, const std::uint16_t* labels, int n,
                                   std::uint16_t id, const Eigen::Isometry3d& T_cam_box, const Eigen::Vector3d& dims)
{
  VisibleExtent out;
  std::vector<double> along[3];
  const Eigen::Isometry3d T_box_cam = T_cam_box.inverse();
  for (int i = 0; i < n; ++i)
  {
    if (labels[i] != id) continue;
    const float* p = points + static_cast<std::size_t>(stride) * i;
    if (!(p[2] > 0.0f) || !(p[2] < 1e3f)) continue;
    const Eigen::Vector3d q = T_box_cam * Eigen::Vector3d(p[0], p[1], p[2]);
    for (int k = 0; k < 3; ++k) along[k].push_back(q[k]);
  }
  if (along[0].size() < 10) return out;
  for (int k = 0; k < 3; ++k)
  {
    std::vector<double>& a = along[k];
    std::sort(a.begin(), a.end());
    out.extent[k] = a[a.size() * 98 / 100] - a[a.size() * 2 / 100];
    out.whole[k] = out.extent[k] >= 0.9 * dims[k];
  }
  return out;
}

/// \brief The classes other than `truth_class` that fit what is visible: upright like the boxes (height with
/// height; width and depth either way round), each whole axis within `tolerance` of that class's side, each partly
/// seen axis at least as long as what is seen of it. Empty: the view tells the class.
inline std::vector<std::string> otherClassesThatFit(const VisibleExtent& seen, const Eigen::Vector3d& truth_dims,
                                                    const std::map<std::string, Eigen::Vector3d>& classes,
                                                    const std::string& truth_class, double tolerance)
{
  std::vector<std::string> out;
  const auto fits = [&](double candidate, int k)
  {
    return seen.whole[k] ? std::abs(candidate - truth_dims[k]) <= tolerance * truth_dims[k]
                         : candidate >= seen.extent[k] * (1.0 - tolerance);
  };
  for (const auto& entry : classes)
  {
    if (entry.first == truth_class) continue;
    const Eigen::Vector3d& d = entry.second;
    if (fits(d.z(), 2) && ((fits(d.x(), 0) && fits(d.y(), 1)) || (fits(d.y(), 0) && fits(d.x(), 1))))
      out.push_back(entry.first);
  }
  return out;
}

}  // namespace seg_eval
}  // namespace core
}  // namespace substation_perception
