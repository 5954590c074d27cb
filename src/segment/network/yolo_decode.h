// The decoders of NetworkSegmenter (private to segment/network/): candidate boxes from the network's box output, by
// layout, and the non-maximum suppression that keeps the detections.
#pragma once

#include "output_layout.h"

#include <opencv2/core.hpp>

#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief A box in input pixels (corners), its best class and score, and the anchor it came from.
struct Candidate
{
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  float score = 0;
  int class_id = 0;
  int anchor = 0;
};

/// \brief Every anchor whose score (class score, x objectness where the layout has one) reaches the threshold;
/// YOLOX's raw offsets and log sizes decoded on the grids of strides 8, 16, 32 (row-major, stride 8 first).
std::vector<Candidate> decodeCandidates(const cv::Mat& output, const LayoutInfo& layout, int input_width,
                                        int input_height, float score_threshold);

/// \brief cv::dnn::NMSBoxes per class (or across classes), then the max_detections best, in descending score.
std::vector<Candidate> suppress(const std::vector<Candidate>& candidates, float score_threshold, float nms_threshold,
                                bool class_agnostic, int max_detections);

/// \brief The anchor's nm mask coefficients (seg layouts), into `out`.
void maskCoefficients(const cv::Mat& output, const LayoutInfo& layout, int anchor, std::vector<float>& out);

}  // namespace core
}  // namespace substation_perception
