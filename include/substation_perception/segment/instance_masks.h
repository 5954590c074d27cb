/// \file
/// \brief What a segmenter front end produces: a label image in the camera's pixel grid and one detection per
/// instance (the ROS-free twin of InstanceSegmentation), and the image views the front ends read.
#pragma once

#include "substation_perception/common/detection.h"

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Label image (0 = background, k = detections[i].id) and its detections.
struct InstanceMasks
{
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> labels;  ///< width * height, row after row
  std::vector<Detection2D> detections;

  /// \brief An all-background result of the given size (what a front end returns for input it cannot use).
  static InstanceMasks empty(int width, int height);
};

/// \brief Sets every detection's ROI to the bounding box of its pixels in `masks.labels` and drops detections
/// with no pixel left (a mask that NMS or the crop emptied); ids are kept.
void updateRois(InstanceMasks& masks);

/// \brief Read-only view of an 8-bit colour or grey image, as cv_bridge::toCvShare hands it over (no copy).
struct ImageView
{
  enum class Encoding
  {
    rgb8,
    bgr8,
    mono8
  };
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int step = 0;  ///< bytes from one row to the next
  Encoding encoding = Encoding::bgr8;

  int channels() const { return encoding == Encoding::mono8 ? 1 : 3; }
  /// \brief Empty string when the view can be read, else what is wrong with it.
  std::string validate() const;
  /// \brief The encoding of a ROS encoding string ("rgb8", "bgr8", "mono8"); false for any other.
  static bool parseEncoding(const std::string& name, Encoding& out);
};

}  // namespace core
}  // namespace substation_perception
