// fit_scene: runs the cuboid-fitting chain on recorded scene folders and prints one JSON line per instance.
//
//   fit_scene --catalog CATALOG.yaml [--segmenter labels|depth|onnx] [--model FILE.onnx]
//             [--class-names FILE] [--input-size N] [--distances] SCENE_DIR...
//
// --segmenter picks where the masks come from: `labels` (default) the scene's labels.png and instances.yaml;
// `depth` the DepthSegmenter on the cloud; `onnx` the NetworkSegmenter on the scene's colour (color.png when the
// folder has one, else the cloud's rgb field; --input-size: the network's square input, default 640). With depth or
// onnx the scene's labels are ignored.
//
// {"scene": <dir name>, "id": k, "class": "...", "pose": [16 numbers, T_cam_box row-major, metres],
//  "dims": [x, y, z], "face": "...", "partial": bool, "n_points": n, "n_inliers": n, "t_ms": t}
// --distances adds per instance {"scene", "id", "class", "distance": m, "n_points": n, "method", "status", "t_ms"}
// (BoxDepth, robust, through the instance's mask).
// A class without catalog dimensions gets the face pose and its measured sides (dims [long, short, 0],
// face "measured"). An instance the chain could not fit gets pose and dims null plus "error". Errors
// reading a scene go to stderr naming the file; the exit code is 0 only when every scene was read.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/depth/box_depth.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/io/scene_folder.h"
#include "substation_perception/segment/depth_segmenter.h"
#include "substation_perception/segment/instance_masks.h"
#include "substation_perception/segment/network_segmenter.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
std::string jsonString(const std::string& s)
{
  std::string out = "\"";
  for (const char c : s)
  {
    if (c == '"' || c == '\\')
    {
      out += '\\';
      out += c;
    }
    else if (static_cast<unsigned char>(c) < 0x20)
    {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    }
    else
    {
      out += c;
    }
  }
  return out + "\"";
}

std::string jsonNumber(double v)
{
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

std::string line(const std::string& scene, const sp::InstanceFit& fit)
{
  std::ostringstream o;
  o << "{\"scene\": " << jsonString(scene) << ", \"id\": " << fit.id << ", \"class\": " << jsonString(fit.class_name);
  if (fit.ok())
  {
    const Eigen::Matrix4d t = fit.cuboid.pose().matrix();
    o << ", \"pose\": [";
    for (int i = 0; i < 16; ++i) o << (i ? ", " : "") << jsonNumber(t(i / 4, i % 4));
    o << "], \"dims\": [" << jsonNumber(fit.cuboid.dimensions.x()) << ", " << jsonNumber(fit.cuboid.dimensions.y())
      << ", " << jsonNumber(fit.cuboid.dimensions.z()) << "]";
    o << ", \"face\": " << jsonString(fit.cuboid.face) << ", \"partial\": " << (fit.cuboid.partial ? "true" : "false");
  }
  else
  {
    o << ", \"pose\": null, \"dims\": null, \"face\": \"\", \"partial\": false";
  }
  const int n_inliers = fit.ok() ? fit.cuboid.n_inliers : 0;
  o << ", \"n_points\": " << fit.segment.indices.size() << ", \"n_inliers\": " << n_inliers
    << ", \"t_ms\": " << jsonNumber(fit.times.total());
  if (!fit.ok()) o << ", \"error\": " << jsonString(fit.message);
  o << "}";
  return o.str();
}

/// --distances: BoxDepth's distance of one detection (the robust method, through its mask).
std::string distanceLine(const std::string& scene, const sp::Detection2D& d, const sp::DepthResult& r, double ms)
{
  std::ostringstream o;
  o << "{\"scene\": " << jsonString(scene) << ", \"id\": " << d.id << ", \"class\": " << jsonString(d.class_name)
    << ", \"distance\": " << (r.valid ? jsonNumber(r.distance) : "null") << ", \"n_points\": " << r.n_points
    << ", \"method\": " << jsonString(r.used_mask ? "robust_mask" : "robust_box")
    << ", \"status\": " << jsonString(sp::toString(r.status)) << ", \"t_ms\": " << jsonNumber(ms) << "}";
  return o.str();
}

/// Detection ROIs from the label image (instances.yaml gives none): BoxDepth reads the box. An instance with no
/// pixel keeps an empty ROI (BoxDepth says zero_size) so that every instance gets its line.
void roisFromLabels(const sp::SceneFolder& scene, std::vector<sp::Detection2D>& detections)
{
  sp::InstanceMasks masks;
  masks.width = scene.width;
  masks.height = scene.height;
  masks.labels = scene.labels;
  masks.detections = detections;
  sp::updateRois(masks);
  for (sp::Detection2D& d : detections)
    for (const sp::Detection2D& with_roi : masks.detections)
      if (with_roi.id == d.id) d = with_roi;
}

int usage(const char* argv0)
{
  std::cerr << "usage: " << argv0
            << " --catalog CATALOG.yaml [--segmenter labels|depth|onnx] [--model FILE.onnx] [--class-names FILE]"
               " [--distances] SCENE_DIR...\n"
            << "Fits the cuboids of every instance of each scene folder (cloud.pcd or depth.png, labels.png,\n"
            << "instances.yaml, camera_info.yaml) and prints one JSON line per instance. --segmenter depth or onnx\n"
            << "makes the masks from the cloud or the colour image instead of labels.png. --distances adds one line\n"
            << "per instance with BoxDepth's distance.\n";
  return 2;
}

/// The scene's colour as RGB: color.png when the folder has one, else the cloud's packed rgb field.
cv::Mat sceneColour(const sp::SceneFolder& scene)
{
  const std::string color = scene.path + "/color.png";
  cv::Mat bgr = std::ifstream(color) ? cv::imread(color, cv::IMREAD_COLOR) : cv::Mat();
  if (!bgr.empty())
  {
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return rgb;
  }
  cv::Mat rgb(scene.height, scene.width, CV_8UC3);
  for (int i = 0; i < scene.width * scene.height; ++i)
  {
    std::uint32_t packed;
    std::memcpy(&packed, &scene.points[4 * static_cast<std::size_t>(i) + 3], sizeof(packed));
    rgb.at<cv::Vec3b>(i / scene.width, i % scene.width) =
        cv::Vec3b(static_cast<std::uint8_t>(packed >> 16), static_cast<std::uint8_t>(packed >> 8),
                  static_cast<std::uint8_t>(packed));
  }
  return rgb;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string catalog_path, segmenter = "labels", model, class_names;
  int input_size = 640;
  bool distances = false;
  std::vector<std::string> scenes;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if (arg == "--catalog" && i + 1 < argc)
      catalog_path = argv[++i];
    else if (arg == "--segmenter" && i + 1 < argc)
      segmenter = argv[++i];
    else if (arg == "--model" && i + 1 < argc)
      model = argv[++i];
    else if (arg == "--class-names" && i + 1 < argc)
      class_names = argv[++i];
    else if (arg == "--input-size" && i + 1 < argc)
      input_size = std::atoi(argv[++i]);
    else if (arg == "--distances")
      distances = true;
    else if (arg == "-h" || arg == "--help")
      return usage(argv[0]);
    else if (!arg.empty() && arg[0] == '-')
      return usage(argv[0]);
    else
      scenes.push_back(arg);
  }
  if (catalog_path.empty() || scenes.empty()) return usage(argv[0]);
  if (segmenter != "labels" && segmenter != "depth" && segmenter != "onnx")
  {
    std::cerr << "fit_scene: --segmenter must be labels, depth or onnx, not '" << segmenter << "'\n";
    return 2;
  }
  if (segmenter == "onnx" && model.empty())
  {
    std::cerr << "fit_scene: --segmenter onnx needs --model FILE.onnx\n";
    return 2;
  }

  sp::Catalog catalog;
  std::unique_ptr<sp::DepthSegmenter> depth;
  std::unique_ptr<sp::NetworkSegmenter> network;
  try
  {
    catalog = sp::Catalog::load(catalog_path);
    if (segmenter == "depth") depth.reset(new sp::DepthSegmenter(sp::DepthSegmenterConfig(), catalog));
    if (segmenter == "onnx")
    {
      sp::NetworkSegmenterConfig nc;
      nc.model_file = model;
      nc.input_width = nc.input_height = input_size;
      if (!class_names.empty()) nc.class_names = sp::readClassNames(class_names);
      network.reset(new sp::NetworkSegmenter(nc));
    }
  }
  catch (const sp::ConfigError& e)
  {
    std::cerr << "fit_scene: " << e.what() << "\n";
    return 1;
  }
  const sp::CuboidPipelineConfig config;
  sp::BoxDepthEstimator box_depth{sp::BoxDepthConfig()};
  bool all_read = true;
  for (const std::string& dir : scenes)
  {
    sp::SceneFolder scene;
    try
    {
      scene = sp::readSceneFolder(dir);
    }
    catch (const sp::ConfigError& e)
    {
      std::cerr << "fit_scene: " << e.what() << "\n";
      all_read = false;
      continue;
    }
    if (depth || network)
    {
      sp::InstanceMasks masks;
      if (depth)
        masks = depth->segment(
            scene.cloud(), nullptr, Eigen::Vector3d::Zero(),
            scene.has_colour ? sp::CloudColour::packedRgb(scene.points.data(), scene.width) : sp::CloudColour());
      if (network)
      {
        const cv::Mat rgb = sceneColour(scene);
        sp::ImageView image;
        image.data = rgb.data;
        image.width = rgb.cols;
        image.height = rgb.rows;
        image.step = static_cast<int>(rgb.step[0]);
        image.encoding = sp::ImageView::Encoding::rgb8;
        masks = network->segment(image);
      }
      if (masks.width != scene.width || masks.height != scene.height)
      {
        std::cerr << "fit_scene: " << scene.name << ": the " << segmenter << " masks are " << masks.width << "x"
                  << masks.height << ", the cloud " << scene.width << "x" << scene.height
                  << ": the labels must be in the cloud's grid\n";
        all_read = false;
        continue;
      }
      scene.labels = masks.labels;
      scene.instances = masks.detections;
    }
    const sp::FrameFit frame = sp::fitCuboids(scene.cloud(), scene.labelView(), scene.instances, catalog, config);
    for (const sp::InstanceFit& fit : frame.instances)
    {
      std::cout << line(scene.name, fit) << "\n";
      if (!fit.ok()) std::cerr << "fit_scene: " << scene.name << ": instance " << fit.id << ": " << fit.message << "\n";
    }
    if (!distances) continue;
    std::vector<sp::Detection2D> detections = scene.instances;
    roisFromLabels(scene, detections);
    const sp::LabelView labels = scene.labelView();
    for (const sp::Detection2D& d : detections)
    {
      const auto t0 = std::chrono::steady_clock::now();
      const sp::DepthResult r = box_depth.estimateOne(scene.cloud(), &labels, d);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::cout << distanceLine(scene.name, d, r, ms) << "\n";
    }
  }
  std::cout.flush();
  return all_read ? 0 : 1;
}
