// export_dataset: training data for a user's own segmentation network, from the simulator. Renders frames of a
// scene along its camera path and writes them in the YOLO segmentation format any trainer reads:
//
//   export_dataset --scene S [--frames N] --out DIR [--val-every K] [--seed S]
//                  [--vary-colours F] [--vary-lighting F] [--image-noise SIGMA]
//
//   DIR/images/{train,val}/<scene>_<k>.png   the colour render (sRGB-ish 8-bit)
//   DIR/labels/{train,val}/<scene>_<k>.txt   one line per visible enclosure: class x1 y1 x2 y2 ... (polygon of its
//                                            mask, normalised to [0, 1]; one line per connected part)
//   DIR/data.yaml                            path, train, val, names (the catalog classes, in catalog order)
//
// S is a scene name of config/scenes or a YAML path. Variations, per frame and seeded: --vary-colours F moves every
// object's colour by up to F (0..1) per channel; --vary-lighting F scales the brightness by up to +-F; --image-noise
// adds Gaussian noise of SIGMA grey levels. Every K-th frame goes to val (default 5). doc/instance_segmenter.md
// gives the recipe to train and export a model OpenCV reads.
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>

#ifndef SP_SHARE_DIR
#define SP_SHARE_DIR ""
#endif

namespace sp = substation_perception::core;

namespace
{
int usage(const char* argv0)
{
  std::cerr << "usage: " << argv0
            << " --scene NAME|FILE.yaml --out DIR [--frames N] [--val-every K] [--seed S]\n"
               "       [--vary-colours F] [--vary-lighting F] [--image-noise SIGMA]\n";
  return 2;
}

bool makeDirs(const std::string& path)
{
  std::string partial;
  for (std::size_t i = 0; i <= path.size(); ++i)
  {
    if (i == path.size() || path[i] == '/')
    {
      if (!partial.empty() && mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) return false;
    }
    if (i < path.size()) partial += path[i];
  }
  return true;
}

std::string sceneFile(const std::string& arg)
{
  if (arg.find('/') != std::string::npos || arg.find(".yaml") != std::string::npos) return arg;
  return std::string(SP_SHARE_DIR) + "/config/scenes/" + arg + ".yaml";
}

std::string stem(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

/// The YOLO polygon lines of every labelled enclosure (class index from the catalog's order).
std::string polygons(const std::vector<std::uint16_t>& labels, int width, int height, const sp::Scene& scene,
                     const std::map<std::string, int>& class_index)
{
  std::string out;
  for (const sp::SceneObject* o : scene.enclosures())
  {
    cv::Mat mask(height, width, CV_8UC1);
    for (int i = 0; i < width * height; ++i)
      mask.data[i] = labels[static_cast<std::size_t>(i)] == o->instance_id ? 255 : 0;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& c : contours)
    {
      if (cv::contourArea(c) < 50.0) continue;  // specks along edges teach nothing
      std::vector<cv::Point> poly;
      cv::approxPolyDP(c, poly, 1.0, true);
      if (poly.size() < 3) continue;
      out += std::to_string(class_index.at(o->class_name));
      char buf[32];
      for (const cv::Point& p : poly)
      {
        std::snprintf(buf, sizeof(buf), " %.5f %.5f", static_cast<double>(p.x) / width,
                      static_cast<double>(p.y) / height);
        out += buf;
      }
      out += "\n";
    }
  }
  return out;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string scene_arg, out_dir;
  int frames = 100, val_every = 5;
  std::uint64_t seed = 1;
  double vary_colours = 0.0, vary_lighting = 0.0, image_noise = 0.0;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if (i + 1 >= argc) return usage(argv[0]);
    if (arg == "--scene")
      scene_arg = argv[++i];
    else if (arg == "--out")
      out_dir = argv[++i];
    else if (arg == "--frames")
      frames = std::atoi(argv[++i]);
    else if (arg == "--val-every")
      val_every = std::atoi(argv[++i]);
    else if (arg == "--seed")
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (arg == "--vary-colours")
      vary_colours = std::atof(argv[++i]);
    else if (arg == "--vary-lighting")
      vary_lighting = std::atof(argv[++i]);
    else if (arg == "--image-noise")
      image_noise = std::atof(argv[++i]);
    else
      return usage(argv[0]);
  }
  if (scene_arg.empty() || out_dir.empty() || frames < 1 || val_every < 1 || vary_colours < 0.0 ||
      vary_lighting < 0.0 || image_noise < 0.0)
    return usage(argv[0]);
  try
  {
    const std::string file = sceneFile(scene_arg);
    const sp::Scene base = sp::loadScene(file);
    std::map<std::string, int> class_index;
    std::string names;
    for (const auto& entry : base.catalog.classes())
    {
      class_index[entry.first] = static_cast<int>(class_index.size());
      names += "  " + std::to_string(class_index[entry.first]) + ": " + entry.first + "\n";
    }
    for (const char* split : {"train", "val"})
      if (!makeDirs(out_dir + "/images/" + split) || !makeDirs(out_dir + "/labels/" + split))
        throw sp::ConfigError(out_dir, "cannot create the dataset's folders");
    const std::string name = stem(file);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const sp::CameraIntrinsics camera;
    std::vector<float> points(4 * static_cast<std::size_t>(camera.width) * camera.height);
    std::vector<std::uint8_t> rgb(3 * static_cast<std::size_t>(camera.width) * camera.height);
    std::vector<std::uint16_t> labels(static_cast<std::size_t>(camera.width) * camera.height);
    int written = 0;
    for (int k = 0; k < frames; ++k)
    {
      sp::Scene scene = base;
      for (sp::SceneObject& o : scene.objects)
        for (int c = 0; c < 3; ++c)
          o.color[c] = static_cast<float>(std::min(1.0, std::max(0.0, o.color[c] + vary_colours * unit(rng))));
      const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), seed + static_cast<std::uint64_t>(k));
      sp::FrameBuffers buffers;
      buffers.points = points.data();
      buffers.rgb = rgb.data();
      buffers.labels = labels.data();
      renderer.render(scene.camera_path.poseAt(scene.camera_path.duration() * k / frames),
                      static_cast<std::uint64_t>(k), buffers);
      cv::Mat image(camera.height, camera.width, CV_8UC3, rgb.data());
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
      const double gain = 1.0 + vary_lighting * unit(rng);
      cv::Mat lit;
      bgr.convertTo(lit, CV_32FC3, gain);
      if (image_noise > 0.0)
      {
        cv::Mat noise(lit.size(), CV_32FC3);
        cv::randn(noise, cv::Scalar::all(0.0), cv::Scalar::all(image_noise));
        lit += noise;
      }
      lit.convertTo(bgr, CV_8UC3);  // saturates
      const std::string split = (k % val_every == val_every - 1) ? "val" : "train";
      const std::string stem_k = name + "_" + std::to_string(k);
      if (!cv::imwrite(out_dir + "/images/" + split + "/" + stem_k + ".png", bgr))
        throw sp::ConfigError(out_dir + "/images/" + split + "/" + stem_k + ".png", "cannot be written");
      std::ofstream txt(out_dir + "/labels/" + split + "/" + stem_k + ".txt");
      txt << polygons(labels, camera.width, camera.height, scene, class_index);
      if (!txt) throw sp::ConfigError(out_dir + "/labels/" + split + "/" + stem_k + ".txt", "cannot be written");
      ++written;
    }
    std::ofstream yaml(out_dir + "/data.yaml");
    yaml << "# Written by export_dataset from " << file << " (" << written << " frames, seed " << seed << ")\n"
         << "path: " << out_dir << "\ntrain: images/train\nval: images/val\nnames:\n"
         << names;
    if (!yaml) throw sp::ConfigError(out_dir + "/data.yaml", "cannot be written");
    std::cout << "export_dataset: " << written << " frames of " << name << " in " << out_dir << " ("
              << class_index.size() << " classes)\n";
  }
  catch (const std::exception& e)
  {
    std::cerr << "export_dataset: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
