/// \file
/// \brief Instance segmentation (or detection) by a trained network: an ONNX model run with OpenCV DNN,
/// its output decoded by its shape (YOLOv8/YOLO11, YOLOv5, YOLOX layouts), NMS, masks in the image's grid.
#pragma once

#include "substation_perception/segment/instance_masks.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief How the network's outputs are laid out (doc/instance_segmenter.md, "Layouts").
enum class OutputLayout
{
  automatic,   ///< decided from the output shapes when the model is loaded
  yolov8_seg,  ///< [1, 4+nc+32, N] + prototypes [1, 32, H/4, W/4]
  yolov8_det,  ///< [1, 4+nc, N]
  yolov5_seg,  ///< [1, N, 5+nc+32] + prototypes
  yolov5_det,  ///< [1, N, 5+nc]
  yolox        ///< [1, N, 5+nc] raw: grid offsets and log sizes, strides 8, 16, 32
};

/// \brief Name used in parameters and messages ("yolov8_seg", ...); parseOutputLayout is its inverse.
std::string outputLayoutName(OutputLayout layout);
bool parseOutputLayout(const std::string& name, OutputLayout& out);

struct NetworkSegmenterConfig
{
  std::string model_file;  ///< .onnx
  int input_width = 640;   ///< network input (letterbox target), pixels
  int input_height = 640;
  OutputLayout layout = OutputLayout::automatic;
  float score_threshold = 0.25f;    ///< class score (x objectness where the layout has one)
  float nms_threshold = 0.45f;      ///< IoU above which the lower-scored box is suppressed
  bool class_agnostic_nms = false;  ///< suppress across classes too
  float mask_threshold = 0.5f;      ///< sigmoid of coefficients x prototypes
  int max_detections = 100;
  std::vector<std::string> class_names;          ///< network class index -> name (empty: "class_<k>")
  std::map<std::string, std::string> class_map;  ///< network class name -> catalog class (unmapped kept)
  std::string validate() const;
};

/// \brief Loads the model once (throws ConfigError naming the file, the OpenCV version and what to do when
/// OpenCV cannot import it or its outputs match no layout); segment() is then safe to call from one thread.
class NetworkSegmenter
{
public:
  explicit NetworkSegmenter(const NetworkSegmenterConfig& config);
  ~NetworkSegmenter();
  NetworkSegmenter(const NetworkSegmenter&) = delete;
  NetworkSegmenter& operator=(const NetworkSegmenter&) = delete;

  /// \brief Labels in the image's pixel grid (mono16 ids 1..n in descending score), one detection per instance.
  /// Layouts without masks fill each box's rectangle (later, higher-scored boxes win where they overlap).
  InstanceMasks segment(const ImageView& image);

  OutputLayout layout() const;
  int numClasses() const;
  /// \brief Wall time of the last segment() call's three parts, milliseconds.
  struct Timing
  {
    double preprocess_ms = 0, network_ms = 0, postprocess_ms = 0;
  };
  Timing lastTiming() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// \brief Reads a class-names file: one name a line (blank lines and lines starting with # skipped), or a YOLO
/// data.yaml with `names:` as a list or a map; throws ConfigError naming the file.
std::vector<std::string> readClassNames(const std::string& path);

}  // namespace core
}  // namespace substation_perception
