/// \file
/// \brief Render time of the simulated camera: 640x480 frames of the substation bay along its camera path.
///
/// Usage: bench_render [scene.yaml] [frames]. One thread; prints median, p90 and max milliseconds per frame
/// of render() with the default noise (wall clock and the thread's CPU time, which leaves out time the core
/// spent on other processes), and of groundTruth() plus a perfect makeSegmentation() separately.
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace
{
using substation_perception::core::ConfigError;

double percentile(std::vector<double> values, double q)
{
  std::sort(values.begin(), values.end());
  const std::size_t i = std::min(values.size() - 1, static_cast<std::size_t>(q * (values.size() - 1) + 0.5));
  return values[i];
}

/// CPU time of this thread, ms: unlike wall time it leaves out the time other processes hold the core.
double threadCpuMs()
{
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

void report(const char* what, const std::vector<double>& ms)
{
  std::printf("%-32s median %6.2f ms   p90 %6.2f ms   max %6.2f ms\n", what, percentile(ms, 0.5), percentile(ms, 0.9),
              *std::max_element(ms.begin(), ms.end()));
}
}  // namespace

int main(int argc, char** argv)
{
  namespace core = substation_perception::core;
  const std::string path = argc > 1 ? argv[1] : std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml";
  const int frames = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  try
  {
    const core::Scene scene = core::loadScene(path);
    const core::CameraIntrinsics intrinsics;  // D435i-like 640x480
    const core::SceneRenderer renderer(scene, intrinsics, core::DepthNoiseModel(), 1);
    const std::size_t n = static_cast<std::size_t>(intrinsics.width) * intrinsics.height;
    std::vector<float> points(4 * n);
    std::vector<std::uint8_t> rgb(3 * n);
    std::vector<std::uint16_t> labels(n);
    const core::FrameBuffers out{points.data(), rgb.data(), labels.data()};
    const double duration = scene.camera_path.duration();
    std::vector<double> render_ms, render_cpu_ms, truth_ms;
    std::size_t detections = 0;
    for (int f = -3; f < frames; ++f)  // three warm-up frames
    {
      const double t = f < 0 ? 0.0 : duration * f / frames;
      const Eigen::Isometry3d T_map_cam = scene.camera_path.poseAt(t);
      const double c0 = threadCpuMs();
      const auto t0 = std::chrono::steady_clock::now();
      renderer.render(T_map_cam, static_cast<std::uint64_t>(f + 3), out);
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = threadCpuMs();
      const auto truth = renderer.groundTruth(T_map_cam, labels.data());
      detections +=
          core::makeSegmentation(labels.data(), intrinsics.width, intrinsics.height, truth,
                                 core::SegmentationDegradation(), scene.catalog, 1, static_cast<std::uint64_t>(f + 3))
              .size();
      const auto t2 = std::chrono::steady_clock::now();
      if (f < 0) continue;
      render_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      render_cpu_ms.push_back(c1 - c0);
      truth_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    std::printf("scene %s: %zu objects (%zu enclosures), %dx%d, %d frames over %.1f s of camera path\n", path.c_str(),
                scene.objects.size(), scene.enclosures().size(), intrinsics.width, intrinsics.height, frames, duration);
    report("render (noise on), wall", render_ms);
    report("render (noise on), thread CPU", render_cpu_ms);
    report("ground truth + segmentation", truth_ms);
    std::printf("mean detections per frame: %.1f\n", static_cast<double>(detections) / (frames + 3));
  }
  catch (const ConfigError& e)
  {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
