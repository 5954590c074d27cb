#include "model_loading.h"

#include "substation_perception/common/config_error.h"

#include <opencv2/core/version.hpp>

#include <fstream>

namespace substation_perception
{
namespace core
{
std::string importAdvice()
{
  // Measured by hand on real exports (doc/instance_segmenter.md, "Which exports load").
#if CV_VERSION_MAJOR < 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR < 7)
  return "OpenCV < 4.7 cannot run the anchor-free head of Ultralytics exports (YOLOv8, YOLO11, YOLOv5u: its shape "
         "arithmetic and broadcasting Mul): export the original YOLOv5 or YOLOX at opset 11 or 12, or run with "
         "OpenCV >= 4.8 (Debian 13 has 4.10)";
#elif CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR < 8
  return "OpenCV 4.7 runs YOLOv8 but not YOLO11 (its attention block) nor opset >= 13 Splits: export YOLOv8, YOLOv5 "
         "or YOLOX at opset 11 or 12, or run with OpenCV >= 4.8";
#else
  return "export with a static input size and opset 12 (NMS-free end-to-end exports with TopK do not load), and "
         "check that input_width/input_height match the export";
#endif
}

namespace
{
/// The short reason of an OpenCV error (its err and function, without the file and line).
std::string reason(const cv::Exception& e)
{
  std::string r = e.err;
  const std::size_t nl = r.find('\n');
  if (nl != std::string::npos) r = r.substr(0, nl);
  return e.func.empty() ? r : r + " in " + e.func;
}
}  // namespace

LoadedModel loadModel(const NetworkSegmenterConfig& config)
{
  const std::string& file = config.model_file;
  if (!std::ifstream(file, std::ios::binary))
    throw ConfigError(file, "model file cannot be read (missing, or no permission)");
  LoadedModel m;
  try
  {
    m.net = cv::dnn::readNetFromONNX(file);
  }
  catch (const cv::Exception& e)
  {
    throw ConfigError(file, "OpenCV " CV_VERSION " cannot import this model (" + reason(e) + "). " + importAdvice());
  }
  if (m.net.empty()) throw ConfigError(file, "OpenCV " CV_VERSION " imported an empty network. " + importAdvice());
  m.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  m.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  m.output_names = m.net.getUnconnectedOutLayersNames();
  // OpenCV 4.6 has no reliable way to ask an ONNX network for its output shapes without the input's (and its
  // importer accepts graphs that it then fails to run, e.g. a broadcasting Add): one forward pass on a zero blob
  // of the configured size learns the shapes and surfaces such failures here, at load time, not on the first frame.
  const int sizes[] = {1, 3, config.input_height, config.input_width};
  std::vector<cv::Mat> outputs;
  try
  {
    m.net.setInput(cv::Mat(4, sizes, CV_32F, cv::Scalar(0)));
    m.net.forward(outputs, m.output_names);
  }
  catch (const cv::Exception& e)
  {
    throw ConfigError(file, "OpenCV " CV_VERSION " imported this model but cannot run it on a 1x3x" +
                                std::to_string(config.input_height) + "x" + std::to_string(config.input_width) +
                                " input (" + reason(e) + "). " + importAdvice());
  }
  for (const cv::Mat& o : outputs)
  {
    if (o.type() != CV_32F) throw ConfigError(file, "an output is not float32 (an fp16 or int8 export?)");
    std::vector<int> shape;
    for (int d = 0; d < o.dims; ++d) shape.push_back(o.size[d]);
    m.output_shapes.push_back(shape);
  }
  std::string why;
  if (!resolveLayout(m.output_shapes, config.layout, config.input_width, config.input_height, m.layout, why))
    throw ConfigError(
        file, "outputs " + describeShapes(m.output_shapes) + " fit no " +
                  (config.layout == OutputLayout::automatic ? std::string("known") : outputLayoutName(config.layout)) +
                  " layout: " + why);
  return m;
}

}  // namespace core
}  // namespace substation_perception
