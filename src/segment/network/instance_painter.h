// Label painting of NetworkSegmenter (private to segment/network/): a kept box or mask into the image's label grid,
// higher-scored instances first (a pixel keeps the first id painted on it).
#pragma once

#include "letterbox.h"
#include "yolo_decode.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Image pixels [u0, u1) x [v0, v1): those whose centres lie in the box, clipped to the image.
struct PixelBox
{
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  bool empty() const { return u1 <= u0 || v1 <= v0; }
};
PixelBox toPixelBox(const Candidate& box, const Letterbox& letterbox, int image_width, int image_height);

/// \brief Labels the box's unlabelled pixels with id.
void paintBox(const PixelBox& box, std::uint16_t id, InstanceMasks& masks);

/// \brief Scratch of paintMask, kept between calls.
struct MaskScratch
{
  std::vector<float> cells;
  std::vector<int> column_a, column_b, row_a, row_b;
  std::vector<float> column_w, row_w;
};

/// \brief sigmoid(coefficients x prototypes) on the prototype cells inside the box (its crop in prototype
/// coordinates; 0 outside), sampled bilinearly (as an up-sampling to the input with half-pixel centres) at the
/// centres of the box's image pixels, and thresholded: the pixels above the threshold and still unlabelled
/// get id. `prototypes` is [1, nm, h, w].
void paintMask(const Candidate& box, const PixelBox& pixels, const std::vector<float>& coefficients,
               const cv::Mat& prototypes, const Letterbox& letterbox, float threshold, std::uint16_t id,
               MaskScratch& scratch, InstanceMasks& masks);

}  // namespace core
}  // namespace substation_perception
