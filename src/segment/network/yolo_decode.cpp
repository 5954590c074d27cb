#include "yolo_decode.h"

#include <opencv2/dnn.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace substation_perception
{
namespace core
{
namespace
{
Candidate fromCentre(float cx, float cy, float w, float h, float score, int class_id, int anchor)
{
  Candidate c;
  c.x0 = cx - 0.5f * w;
  c.y0 = cy - 0.5f * h;
  c.x1 = cx + 0.5f * w;
  c.y1 = cy + 0.5f * h;
  c.score = score;
  c.class_id = class_id;
  c.anchor = anchor;
  return c;
}

/// [1, C, N]: row c holds value c of every anchor. The best class per anchor, one class row at a time.
void decodeChannelsFirst(const float* data, const LayoutInfo& l, float threshold, std::vector<Candidate>& out)
{
  const int n = l.num_anchors;
  std::vector<float> best(data + 4 * static_cast<std::size_t>(n), data + 5 * static_cast<std::size_t>(n));
  std::vector<int> best_class(n, 0);
  for (int k = 1; k < l.num_classes; ++k)
  {
    const float* row = data + (4 + static_cast<std::size_t>(k)) * n;
    for (int i = 0; i < n; ++i)
      if (row[i] > best[i])
      {
        best[i] = row[i];
        best_class[i] = k;
      }
  }
  for (int i = 0; i < n; ++i)
    if (best[i] >= threshold)
      out.push_back(fromCentre(data[i], data[n + i], data[2 * n + i], data[3 * n + i], best[i], best_class[i], i));
}

/// [1, N, C]: one row of cx, cy, w, h, objectness, class scores (, coefficients) per anchor.
void decodeAnchorsFirst(const float* data, const LayoutInfo& l, int input_width, int input_height, float threshold,
                        std::vector<Candidate>& out)
{
  const bool yolox = l.layout == OutputLayout::yolox;
  int level_start = 0, level = 0, stride = 8, cells_x = input_width / 8, cells = cells_x * (input_height / 8);
  for (int i = 0; i < l.num_anchors; ++i)
  {
    const float* row = data + static_cast<std::size_t>(i) * l.num_channels;
    if (yolox)
      while (i - level_start >= cells && level < 2)  // next stride
      {
        level_start += cells;
        ++level;
        stride *= 2;
        cells_x = input_width / stride;
        cells = cells_x * (input_height / stride);
      }
    const float objectness = row[4];
    if (objectness < threshold) continue;  // scores are in [0, 1]: the product cannot reach it
    int best_class = 0;
    for (int k = 1; k < l.num_classes; ++k)
      if (row[5 + k] > row[5 + best_class]) best_class = k;
    const float score = objectness * row[5 + best_class];
    if (score < threshold) continue;
    if (!yolox)
    {
      out.push_back(fromCentre(row[0], row[1], row[2], row[3], score, best_class, i));
      continue;
    }
    const int cell = i - level_start;
    const float s = static_cast<float>(stride);
    out.push_back(fromCentre((row[0] + static_cast<float>(cell % cells_x)) * s,
                             (row[1] + static_cast<float>(cell / cells_x)) * s, std::exp(row[2]) * s,
                             std::exp(row[3]) * s, score, best_class, i));
  }
}
}  // namespace

std::vector<Candidate> decodeCandidates(const cv::Mat& output, const LayoutInfo& layout, int input_width,
                                        int input_height, float score_threshold)
{
  std::vector<Candidate> out;
  const float* data = output.ptr<float>();
  if (layout.channels_first)
    decodeChannelsFirst(data, layout, score_threshold, out);
  else
    decodeAnchorsFirst(data, layout, input_width, input_height, score_threshold, out);
  return out;
}

std::vector<Candidate> suppress(const std::vector<Candidate>& candidates, float score_threshold, float nms_threshold,
                                bool class_agnostic, int max_detections)
{
  std::map<int, std::vector<int>> groups;  // class (or -1 for all) -> candidate indices
  for (std::size_t i = 0; i < candidates.size(); ++i)
    groups[class_agnostic ? -1 : candidates[i].class_id].push_back(static_cast<int>(i));
  std::vector<Candidate> kept;
  std::vector<cv::Rect2d> boxes;
  std::vector<float> scores;
  std::vector<int> indices;
  for (const auto& g : groups)
  {
    boxes.clear();
    scores.clear();
    for (const int i : g.second)
    {
      const Candidate& c = candidates[i];
      boxes.emplace_back(c.x0, c.y0, c.x1 - c.x0, c.y1 - c.y0);
      scores.push_back(c.score);
    }
    cv::dnn::NMSBoxes(boxes, scores, score_threshold, nms_threshold, indices);
    for (const int k : indices) kept.push_back(candidates[g.second[k]]);
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  if (static_cast<int>(kept.size()) > max_detections) kept.resize(max_detections);
  return kept;
}

void maskCoefficients(const cv::Mat& output, const LayoutInfo& l, int anchor, std::vector<float>& out)
{
  out.resize(l.num_masks);
  const float* data = output.ptr<float>();
  const int first = l.num_channels - l.num_masks;
  for (int k = 0; k < l.num_masks; ++k)
    out[k] = l.channels_first ? data[static_cast<std::size_t>(first + k) * l.num_anchors + anchor]
                              : data[static_cast<std::size_t>(anchor) * l.num_channels + first + k];
}

}  // namespace core
}  // namespace substation_perception
