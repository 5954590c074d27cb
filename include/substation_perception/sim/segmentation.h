/// \file
/// \brief The simulated segmenter: a perfect label image made into a (degraded) segmentation.
#pragma once

#include "substation_perception/common/detection.h"
#include "substation_perception/common/ground_truth_box.h"
#include "substation_perception/io/catalog.h"

#include <Eigen/StdVector>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Degradations applied to the perfect label image, to test robustness.
struct SegmentationDegradation
{
  int erode_px = 0;               ///< shrink every mask by this many pixels
  int dilate_px = 0;              ///< grow every mask (after erosion)
  int shift_u_px = 0;             ///< shift every mask right
  int shift_v_px = 0;             ///< shift every mask down
  double drop_probability = 0.0;  ///< chance each detection is dropped in a frame
  int false_positives = 0;        ///< random blobs of a catalog class added per frame
  std::string validate() const;
};

/// \brief Turns a perfect label image into a (degraded) segmentation: rewrites labels in place
/// and returns the detections (one per id left in the image), with their ROIs and class names.
/// False positives get ids above every true id and a class drawn from the catalog.
std::vector<Detection2D> makeSegmentation(
    std::uint16_t* labels, int width, int height,
    const std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>>& truth,
    const SegmentationDegradation& degradation, const Catalog& catalog, std::uint64_t seed, std::uint64_t frame_index);

}  // namespace core
}  // namespace substation_perception
