// The chain and BoxDepth through a 16UC1 depth image against through the XYZ cloud of the same depths, on the same
// frames, run alternately. A robot's stream brings every frame new from memory, so the frames are many and distinct
// (32 frames of 4.9 MB clouds are far beyond the caches) and each is read once per pass, as a nodelet would.
//
//   bench_depth_image [--frames N] [--passes P] [--scene NAME]
//
// Prints per path the median ms per frame over frames and passes, and the median over frames of the ratio of the
// cloud's time to the depth image's on the same frame in the same pass.
#include "depth_twins.h"
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/depth/box_depth.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
struct Frame
{
  sp::DepthTwins twins;  ///< the 16UC1 image a driver publishes, and the cloud depth_image_proc would make of it
  std::vector<std::uint16_t> labels;
  std::vector<sp::Detection2D> detections;
};

double median(std::vector<double> v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

template <typename F>
double timeMs(F&& f)
{
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv)
{
  int frames = 32, passes = 5;
  std::string scene_name = "substation_bay";
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::max(2, std::atoi(argv[++i]));
    else if (a == "--passes" && i + 1 < argc)
      passes = std::max(1, std::atoi(argv[++i]));
    else if (a == "--scene" && i + 1 < argc)
      scene_name = argv[++i];
    else
    {
      std::fprintf(stderr, "usage: bench_depth_image [--frames N] [--passes P] [--scene NAME]\n");
      return 2;
    }
  }
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/" + scene_name + ".yaml");
  const sp::CameraIntrinsics camera;
  const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 3);
  const int n = camera.width * camera.height;
  std::vector<Frame> all(static_cast<std::size_t>(frames));
  std::vector<float> rendered(4 * static_cast<std::size_t>(n));
  for (int f = 0; f < frames; ++f)
  {
    Frame& fr = all[static_cast<std::size_t>(f)];
    fr.labels.resize(static_cast<std::size_t>(n));
    sp::FrameBuffers buffers;
    buffers.points = rendered.data();
    buffers.labels = fr.labels.data();
    const Eigen::Isometry3d T = scene.camera_path.poseAt(scene.camera_path.duration() * f / frames);
    renderer.render(T, static_cast<std::uint64_t>(f), buffers);
    fr.detections =
        sp::makeSegmentation(fr.labels.data(), camera.width, camera.height, renderer.groundTruth(T, fr.labels.data()),
                             sp::SegmentationDegradation(), scene.catalog, 0, 0);
    fr.twins = sp::makeDepthTwins(rendered.data(), camera);
  }
  const sp::CuboidPipelineConfig chain_config;
  sp::BoxDepthEstimator box_depth{sp::BoxDepthConfig()};
  // [path][frame][pass]: 0 chain/cloud, 1 chain/depth, 2 BoxDepth/cloud, 3 BoxDepth/depth
  std::vector<double> ms[4], ratio_chain, ratio_box;
  double sink = 0.0;
  int instances = 0;
  for (int pass = 0; pass < passes + 1; ++pass)  // pass 0 warms up
    for (int f = 0; f < frames; ++f)
    {
      const Frame& fr = all[static_cast<std::size_t>(f)];
      const sp::CloudView cloud = fr.twins.xyz();
      const sp::CloudView depth = fr.twins.u16();
      const sp::LabelView labels = sp::LabelView::mono16(fr.labels.data(), camera.width, camera.height);
      // Alternate which goes first, so neither always finds the other's lines in the cache.
      double t[4];
      const bool depth_first = (f + pass) % 2 == 1;
      for (int k = 0; k < 2; ++k)
      {
        const bool use_depth = (k == 0) == depth_first;
        t[use_depth ? 1 : 0] = timeMs(
            [&]
            {
              const sp::FrameFit fit =
                  sp::fitCuboids(use_depth ? depth : cloud, labels, fr.detections, scene.catalog, chain_config);
              for (const sp::InstanceFit& i : fit.instances) sink += i.cuboid.position.x();
              if (pass == 1 && !use_depth) instances += static_cast<int>(fit.instances.size());
            });
      }
      for (int k = 0; k < 2; ++k)
      {
        const bool use_depth = (k == 0) == depth_first;
        t[use_depth ? 3 : 2] = timeMs(
            [&]
            {
              for (const sp::DepthResult& r : box_depth.estimate(use_depth ? depth : cloud, nullptr, fr.detections))
                sink += r.distance;
            });
      }
      if (pass == 0) continue;
      for (int k = 0; k < 4; ++k) ms[k].push_back(t[k]);
      ratio_chain.push_back(t[0] / t[1]);
      ratio_box.push_back(t[2] / t[3]);
    }
  std::printf(
      "bench_depth_image: %s, %d frames of 640x480 (16UC1 %zu KB against XYZ cloud %zu KB a frame), %d "
      "passes, %d instances a pass, one thread\n",
      scene_name.c_str(), frames, static_cast<std::size_t>(2 * n) / 1024, static_cast<std::size_t>(16 * n) / 1024,
      passes, instances);
  std::printf("%-10s %12s %12s %14s\n", "stage", "cloud ms", "depth ms", "cloud/depth");
  std::printf("%-10s %12.3f %12.3f %14.2f\n", "chain", median(ms[0]), median(ms[1]), median(ratio_chain));
  std::printf("%-10s %12.3f %12.3f %14.2f\n", "BoxDepth", median(ms[2]), median(ms[3]), median(ratio_box));
  std::printf(
      "medians over frames and passes; cloud/depth: median over frames of the ratio on the same frame and "
      "pass (sink %g)\n",
      sink);
  return 0;
}
