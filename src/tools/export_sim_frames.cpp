// export_sim_frames: renders frames of a simulated scene and writes each as a scene folder (cloud.pcd, labels.png,
// instances.yaml, camera_info.yaml, gt.yaml), so the simulator's frames can be replayed by fit_scene, the tests and
// the benchmarks like recorded ones.
//
//   export_sim_frames --scene SCENE.yaml --out DIR [--frames N] [--seed S]
//
// Frame k of N is the camera path's pose at k * duration / N; folders are DIR/<scene>_<k>. The segmentation is the
// simulator's perfect one. Exit code 0 when every folder was written.
#include "substation_perception/common/config_error.h"
#include "substation_perception/io/scene_folder.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

namespace sp = substation_perception::core;

namespace
{
int usage(const char* argv0)
{
  std::cerr << "usage: " << argv0 << " --scene SCENE.yaml --out DIR [--frames N] [--seed S]\n";
  return 2;
}

std::string stem(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

/// Renders the frame at time t into a scene folder (perfect segmentation, ground truth of the visible boxes).
sp::SceneFolder renderFrame(const sp::SceneRenderer& renderer, const sp::Scene& scene, double t, std::uint64_t k,
                            std::uint64_t seed)
{
  const sp::CameraIntrinsics& cam = renderer.intrinsics();
  sp::SceneFolder f;
  f.width = cam.width;
  f.height = cam.height;
  f.camera = cam;
  f.points.assign(4 * static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
  f.labels.assign(static_cast<std::size_t>(cam.width) * cam.height, 0);
  sp::FrameBuffers b;
  b.points = f.points.data();
  b.labels = f.labels.data();
  const Eigen::Isometry3d pose = scene.camera_path.poseAt(t);
  renderer.render(pose, k, b);
  const auto truth = renderer.groundTruth(pose, f.labels.data());
  f.instances = sp::makeSegmentation(f.labels.data(), cam.width, cam.height, truth, sp::SegmentationDegradation(),
                                     scene.catalog, seed, k);
  for (const sp::GroundTruthBox& g : truth)
    if (g.visible_pixels > 0) f.ground_truth.push_back(g);
  return f;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string scene_file, out_dir;
  int frames = 4;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if (arg == "--scene" && i + 1 < argc)
      scene_file = argv[++i];
    else if (arg == "--out" && i + 1 < argc)
      out_dir = argv[++i];
    else if (arg == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (arg == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else
      return usage(argv[0]);
  }
  if (scene_file.empty() || out_dir.empty() || frames < 1) return usage(argv[0]);
  try
  {
    const sp::Scene scene = sp::loadScene(scene_file);
    const sp::SceneRenderer renderer(scene, sp::CameraIntrinsics(), sp::DepthNoiseModel(), seed);
    for (int k = 0; k < frames; ++k)
    {
      const double t = scene.camera_path.duration() * k / frames;
      const std::string dir = out_dir + "/" + stem(scene_file) + "_" + std::to_string(k);
      sp::writeSceneFolder(dir, renderFrame(renderer, scene, t, static_cast<std::uint64_t>(k), seed),
                           scene_file + " at t = " + std::to_string(t) + " s, seed " + std::to_string(seed));
      std::cout << dir << "\n";
    }
  }
  catch (const sp::ConfigError& e)
  {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
