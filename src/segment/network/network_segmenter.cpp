// NetworkSegmenter: letterbox -> OpenCV DNN forward -> decode by layout -> NMS -> labels in the image's grid.
#include "substation_perception/segment/network_segmenter.h"

#include "instance_painter.h"
#include "letterbox.h"
#include "model_loading.h"
#include "yolo_decode.h"

#include "substation_perception/common/config_error.h"

#include <chrono>

namespace substation_perception
{
namespace core
{
std::string outputLayoutName(OutputLayout layout)
{
  switch (layout)
  {
    case OutputLayout::automatic:
      return "auto";
    case OutputLayout::yolov8_seg:
      return "yolov8_seg";
    case OutputLayout::yolov8_det:
      return "yolov8_det";
    case OutputLayout::yolov5_seg:
      return "yolov5_seg";
    case OutputLayout::yolov5_det:
      return "yolov5_det";
    case OutputLayout::yolox:
      return "yolox";
  }
  return "unknown";
}

bool parseOutputLayout(const std::string& name, OutputLayout& out)
{
  for (const OutputLayout l : {OutputLayout::automatic, OutputLayout::yolov8_seg, OutputLayout::yolov8_det,
                               OutputLayout::yolov5_seg, OutputLayout::yolov5_det, OutputLayout::yolox})
    if (name == outputLayoutName(l))
    {
      out = l;
      return true;
    }
  if (name != "automatic") return false;
  out = OutputLayout::automatic;
  return true;
}

std::string NetworkSegmenterConfig::validate() const
{
  if (model_file.empty()) return "model_file: empty (an .onnx file is required)";
  if (input_width <= 0 || input_height <= 0 || input_width % 32 != 0 || input_height % 32 != 0)
    return "input_width/input_height: " + std::to_string(input_width) + "x" + std::to_string(input_height) +
           " (positive multiples of 32, the largest stride)";
  if (!(score_threshold >= 0.0f && score_threshold <= 1.0f)) return "score_threshold: not in [0, 1]";
  if (!(nms_threshold >= 0.0f && nms_threshold <= 1.0f)) return "nms_threshold: not in [0, 1]";
  if (!(mask_threshold > 0.0f && mask_threshold < 1.0f)) return "mask_threshold: not in (0, 1)";
  if (max_detections < 1 || max_detections > 65535) return "max_detections: not in [1, 65535] (mono16 ids)";
  return std::string();
}

struct NetworkSegmenter::Impl
{
  NetworkSegmenterConfig config;
  LoadedModel model;
  BlobStyle style;
  cv::Mat resized, blob;
  std::vector<cv::Mat> outputs;
  std::vector<float> coefficients;
  MaskScratch mask_scratch;
  Timing timing;

  std::string className(int k) const
  {
    std::string name =
        k < static_cast<int>(config.class_names.size()) ? config.class_names[k] : "class_" + std::to_string(k);
    const auto it = config.class_map.find(name);
    return it == config.class_map.end() ? name : it->second;
  }
};

NetworkSegmenter::NetworkSegmenter(const NetworkSegmenterConfig& config) : impl_(new Impl)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("", problem);
  impl_->config = config;
  impl_->model = loadModel(config);
  const LayoutInfo& l = impl_->model.layout;
  if (!config.class_names.empty() && static_cast<int>(config.class_names.size()) != l.num_classes)
    throw ConfigError(config.model_file, std::to_string(config.class_names.size()) + " class names given, but the " +
                                             outputLayoutName(l.layout) + " outputs " +
                                             describeShapes(impl_->model.output_shapes) + " have " +
                                             std::to_string(l.num_classes) + " classes");
  impl_->style = l.layout == OutputLayout::yolox ? yoloxBlobStyle() : yoloBlobStyle();
}

NetworkSegmenter::~NetworkSegmenter() = default;

OutputLayout NetworkSegmenter::layout() const
{
  return impl_->model.layout.layout;
}
int NetworkSegmenter::numClasses() const
{
  return impl_->model.layout.num_classes;
}
NetworkSegmenter::Timing NetworkSegmenter::lastTiming() const
{
  return impl_->timing;
}

InstanceMasks NetworkSegmenter::segment(const ImageView& image)
{
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b)
  { return std::chrono::duration<double, std::milli>(b - a).count(); };
  Impl& m = *impl_;
  m.timing = Timing();
  if (!image.validate().empty()) return InstanceMasks::empty(image.width, image.height);
  const Clock::time_point t0 = Clock::now();
  const NetworkSegmenterConfig& c = m.config;
  const Letterbox lb = computeLetterbox(image.width, image.height, c.input_width, c.input_height, m.style.centred);
  makeBlob(image, lb, m.style, m.resized, m.blob);
  const Clock::time_point t1 = Clock::now();
  m.model.net.setInput(m.blob);
  m.model.net.forward(m.outputs, m.model.output_names);
  const Clock::time_point t2 = Clock::now();

  const LayoutInfo& l = m.model.layout;
  const std::vector<Candidate> kept =
      suppress(decodeCandidates(m.outputs[l.detections_output], l, c.input_width, c.input_height, c.score_threshold),
               c.score_threshold, c.nms_threshold, c.class_agnostic_nms, c.max_detections);
  InstanceMasks out = InstanceMasks::empty(image.width, image.height);
  const bool seg = l.prototypes_output >= 0;
  for (const Candidate& k : kept)  // descending score: the first id painted on a pixel keeps it
  {
    const PixelBox box = toPixelBox(k, lb, image.width, image.height);
    if (box.empty()) continue;
    Detection2D d;
    d.id = static_cast<std::uint16_t>(out.detections.size() + 1);
    d.class_name = m.className(k.class_id);
    d.score = k.score;
    d.roi_x = box.u0;
    d.roi_y = box.v0;
    d.roi_width = box.u1 - box.u0;
    d.roi_height = box.v1 - box.v0;
    if (seg)
    {
      maskCoefficients(m.outputs[l.detections_output], l, k.anchor, m.coefficients);
      paintMask(k, box, m.coefficients, m.outputs[l.prototypes_output], lb, c.mask_threshold, d.id, m.mask_scratch,
                out);
    }
    else
    {
      paintBox(box, d.id, out);
    }
    out.detections.push_back(d);
  }
  if (seg)
  {
    const std::size_t before = out.detections.size();
    updateRois(out);                      // ROIs from the mask pixels; masks left empty dropped
    if (out.detections.size() != before)  // ids 1..n again
    {
      std::vector<std::uint16_t> renumber(before + 1, 0);
      for (std::size_t i = 0; i < out.detections.size(); ++i)
      {
        renumber[out.detections[i].id] = static_cast<std::uint16_t>(i + 1);
        out.detections[i].id = static_cast<std::uint16_t>(i + 1);
      }
      for (std::uint16_t& v : out.labels) v = renumber[v];
    }
  }
  const Clock::time_point t3 = Clock::now();
  m.timing.preprocess_ms = ms(t0, t1);
  m.timing.network_ms = ms(t1, t2);
  m.timing.postprocess_ms = ms(t2, t3);
  return out;
}

}  // namespace core
}  // namespace substation_perception
