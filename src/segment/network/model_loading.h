// Loading of NetworkSegmenter's model (private to segment/network/): the ONNX file read by OpenCV DNN, run once on a
// zero blob to learn its output shapes, and its layout resolved; every failure a ConfigError naming the file.
#pragma once

#include "output_layout.h"

#include <opencv2/dnn.hpp>

#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
struct LoadedModel
{
  cv::dnn::Net net;
  std::vector<std::string> output_names;
  std::vector<std::vector<int>> output_shapes;
  LayoutInfo layout;
};

/// \brief Throws ConfigError (the file as its field) when the file cannot be read, OpenCV cannot import or run it,
/// or its outputs fit no layout (or not config.layout).
LoadedModel loadModel(const NetworkSegmenterConfig& config);

/// \brief What OpenCV's version can and cannot import, and what to do (part of the load errors).
std::string importAdvice();

}  // namespace core
}  // namespace substation_perception
