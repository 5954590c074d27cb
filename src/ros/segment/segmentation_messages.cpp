#include "substation_perception/ros/segment/segmentation_messages.h"

#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/common/conversions.h"

#include <sensor_msgs/image_encodings.h>

#include <boost/make_shared.hpp>

#include <cmath>
#include <map>
#include <string>

namespace substation_perception
{
InstanceSegmentationPtr toMessage(const core::InstanceMasks& masks, const std_msgs::Header& header)
{
  InstanceSegmentationPtr msg = boost::make_shared<InstanceSegmentation>();
  msg->header = header;
  sensor_msgs::Image& labels = msg->labels;
  labels.header = header;
  labels.width = static_cast<uint32_t>(masks.width);
  labels.height = static_cast<uint32_t>(masks.height);
  labels.encoding = sensor_msgs::image_encodings::MONO16;
  labels.is_bigendian = false;
  labels.step = static_cast<uint32_t>(2 * masks.width);
  labels.data.resize(2 * masks.labels.size());
  std::uint8_t* out = labels.data.data();
  for (const std::uint16_t v : masks.labels)  // little endian, whatever the host
  {
    *out++ = static_cast<std::uint8_t>(v & 0xff);
    *out++ = static_cast<std::uint8_t>(v >> 8);
  }
  msg->detections.reserve(masks.detections.size());
  for (const core::Detection2D& d : masks.detections) msg->detections.push_back(toDetectionMsg(d));
  return msg;
}

sensor_msgs::ImagePtr overlayImage(const core::InstanceMasks& masks, const std_msgs::Header& header,
                                   const core::CloudColour& background)
{
  sensor_msgs::ImagePtr img = boost::make_shared<sensor_msgs::Image>();
  img->header = header;
  img->width = static_cast<uint32_t>(masks.width);
  img->height = static_cast<uint32_t>(masks.height);
  img->encoding = sensor_msgs::image_encodings::RGB8;
  img->step = static_cast<uint32_t>(3 * masks.width);
  img->data.resize(static_cast<std::size_t>(img->step) * masks.height);
  for (int v = 0; v < masks.height; ++v)
  {
    const std::uint16_t* labels = masks.labels.data() + static_cast<std::size_t>(v) * masks.width;
    const std::uint8_t* bg =
        background.data ? background.data + static_cast<std::size_t>(v) * background.row_step : nullptr;
    std::uint8_t* out = img->data.data() + static_cast<std::size_t>(v) * img->step;
    for (int u = 0; u < masks.width; ++u, out += 3)
    {
      std::uint8_t rgb[3] = {96, 96, 96};
      if (bg)
      {
        const std::uint8_t* p = bg + static_cast<std::size_t>(u) * background.pixel_step;
        if (background.grey)
          rgb[0] = rgb[1] = rgb[2] = p[0];
        else
          for (int c = 0; c < 3; ++c) rgb[c] = p[background.bgr ? 2 - c : c];
      }
      const std::uint16_t id = labels[u];
      if (id != 0)
      {
        // A colour per id (golden-ratio hue steps keep neighbours' ids apart), half over the background.
        const double h = std::fmod(id * 0.618033988749895, 1.0) * 6.0;
        const int sector = static_cast<int>(h);
        const double f = h - sector;
        const double table[6][3] = {{1, f, 0}, {1 - f, 1, 0}, {0, 1, f}, {0, 1 - f, 1}, {f, 0, 1}, {1, 0, 1 - f}};
        for (int c = 0; c < 3; ++c)
          rgb[c] = static_cast<std::uint8_t>(0.5 * rgb[c] + 0.5 * (55.0 + 200.0 * table[sector][c]));
      }
      out[0] = rgb[0];
      out[1] = rgb[1];
      out[2] = rgb[2];
    }
  }
  return img;
}

core::CloudColour cloudColour(const sensor_msgs::PointCloud2& cloud)
{
  core::CloudColour c;
  for (const sensor_msgs::PointField& f : cloud.fields)
    if ((f.name == "rgb" || f.name == "rgba") && f.offset + 3 <= cloud.point_step &&
        cloud.data.size() >= static_cast<std::size_t>(cloud.row_step) * cloud.height)
    {
      c.data = cloud.data.data() + f.offset;
      c.row_step = static_cast<int>(cloud.row_step);
      c.pixel_step = static_cast<int>(cloud.point_step);
      c.bgr = true;  // PCL packs r << 16 | g << 8 | b: little-endian bytes b, g, r
    }
  return c;
}

core::NetworkSegmenterConfig readNetworkSegmenterConfig(const ros::NodeHandle& pnh)
{
  core::NetworkSegmenterConfig c;
  if (!pnh.getParam("model", c.model_file) || c.model_file.empty())
    throw core::ConfigError(pnh.resolveName("model"), "parameter is required (an .onnx file)");
  std::string names_file;
  pnh.param<std::string>("class_names_file", names_file, "");
  if (!names_file.empty()) c.class_names = core::readClassNames(names_file);
  if (pnh.hasParam("class_map") && !pnh.getParam("class_map", c.class_map))
    throw core::ConfigError(pnh.resolveName("class_map"), "not a dict of class names (network name: catalog class)");
  std::string layout;
  pnh.param<std::string>("layout", layout, "auto");
  if (!core::parseOutputLayout(layout, c.layout))
    throw core::ConfigError(pnh.resolveName("layout"),
                            "'" + layout + "' is none of auto, yolov8_seg, yolov8_det, yolov5_seg, yolov5_det, yolox");
  pnh.param("input_width", c.input_width, c.input_width);
  pnh.param("input_height", c.input_height, c.input_height);
  double score = c.score_threshold, nms = c.nms_threshold, mask = c.mask_threshold;
  pnh.param("score_threshold", score, score);
  pnh.param("nms_threshold", nms, nms);
  pnh.param("mask_threshold", mask, mask);
  c.score_threshold = static_cast<float>(score);
  c.nms_threshold = static_cast<float>(nms);
  c.mask_threshold = static_cast<float>(mask);
  pnh.param("class_agnostic_nms", c.class_agnostic_nms, c.class_agnostic_nms);
  pnh.param("max_detections", c.max_detections, c.max_detections);
  const std::string problem = c.validate();
  if (!problem.empty()) throw core::ConfigError(pnh.getNamespace(), problem);
  return c;
}

}  // namespace substation_perception
