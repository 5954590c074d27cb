/// \file
/// \brief Scores a segmenter's label image against ground-truth labels: per-instance IoU, greedy one-to-one
/// matching at an IoU threshold (shared by eval_segmentation and the segmenters' tests).
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace seg_eval
{
struct InstanceMatch
{
  std::uint16_t predicted = 0;  ///< predicted id (0 = none)
  std::uint16_t truth = 0;      ///< ground-truth id (0 = none)
  double iou = 0.0;
};

/// \brief Pixel counts of every predicted and true id, and of every overlapping pair.
struct OverlapTable
{
  std::map<std::uint16_t, int> predicted_pixels, truth_pixels;
  std::map<std::pair<std::uint16_t, std::uint16_t>, int> both;

  OverlapTable(const std::uint16_t* predicted, const std::uint16_t* truth, int n)
  {
    for (int i = 0; i < n; ++i)
    {
      if (predicted[i]) ++predicted_pixels[predicted[i]];
      if (truth[i]) ++truth_pixels[truth[i]];
      if (predicted[i] && truth[i]) ++both[std::make_pair(predicted[i], truth[i])];
    }
  }
  double iou(std::uint16_t p, std::uint16_t t) const
  {
    const auto it = both.find(std::make_pair(p, t));
    if (it == both.end()) return 0.0;
    const auto pp = predicted_pixels.find(p), tp = truth_pixels.find(t);
    const int uni =
        (pp == predicted_pixels.end() ? 0 : pp->second) + (tp == truth_pixels.end() ? 0 : tp->second) - it->second;
    return uni > 0 ? static_cast<double>(it->second) / uni : 0.0;
  }

  /// \brief One-to-one matches with IoU >= min_iou, best first (greedy on IoU).
  std::vector<InstanceMatch> match(double min_iou) const
  {
    std::vector<InstanceMatch> candidates;
    for (const auto& entry : both)
    {
      const double v = iou(entry.first.first, entry.first.second);
      if (v >= min_iou) candidates.push_back(InstanceMatch{entry.first.first, entry.first.second, v});
    }
    std::sort(candidates.begin(), candidates.end(),
              [](const InstanceMatch& a, const InstanceMatch& b) { return a.iou > b.iou; });
    std::vector<InstanceMatch> out;
    std::map<std::uint16_t, bool> used_p, used_t;
    for (const InstanceMatch& c : candidates)
    {
      if (used_p[c.predicted] || used_t[c.truth]) continue;
      used_p[c.predicted] = used_t[c.truth] = true;
      out.push_back(c);
    }
    return out;
  }
};

}  // namespace seg_eval
}  // namespace core
}  // namespace substation_perception
