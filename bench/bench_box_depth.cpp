// BoxDepth timing: one frame of 6 detections of the equipment yard (640x480), both methods, ds = 1 and 8,
// one core; median and p90 over repeated frames, the median per box pixel, and the ratio to the paper's
// 0.921 s per frame at ds = 8.
// Usage: bench_box_depth [repetitions]
#include "box_depth_frame.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace core = substation_perception::core;

int main(int argc, char** argv)
{
  const int reps = argc > 1 ? std::max(10, std::atoi(argv[1])) : 2000;
  box_depth_test::Frame f = box_depth_test::renderScene(SP_SOURCE_DIR "/config/scenes/equipment_yard.yaml", 1, 0, 9.0);
  std::vector<core::Detection2D> detections = f.detections;
  std::sort(detections.begin(), detections.end(),
            [](const core::Detection2D& a, const core::Detection2D& b)
            { return a.roi_width * a.roi_height > b.roi_width * b.roi_height; });
  if (detections.empty()) return 1;
  while (detections.size() < 6) detections.push_back(detections[detections.size() % f.detections.size()]);
  detections.resize(6);
  long box_pixels = 0;
  for (const auto& d : detections) box_pixels += static_cast<long>(d.roi_width) * d.roi_height;
  std::printf("bench_box_depth: 640x480 frame, 6 detections, %ld box pixels in all, %d repetitions, one thread\n",
              box_pixels, reps);
  std::printf("%-22s %4s %12s %12s %12s %14s\n", "method", "ds", "median ms", "p90 ms", "ns/box px", "paper/median");
  const core::LabelView mask = f.mask();
  struct Case
  {
    const char* name;
    core::DepthMethod method;
    bool masks;
  };
  const Case cases[] = {{"paper", core::DepthMethod::kPaper, false},
                        {"robust (box only)", core::DepthMethod::kRobust, false},
                        {"robust (mask)", core::DepthMethod::kRobust, true}};
  for (const Case& c : cases)
    for (int ds : {1, 8})
    {
      core::BoxDepthConfig config;
      config.method = c.method;
      config.use_masks = c.masks;
      config.downsample = ds;
      core::BoxDepthEstimator estimator(config);
      std::vector<double> ms;
      ms.reserve(reps);
      double sink = 0.0;
      for (int i = 0; i < reps + 10; ++i)
      {
        const auto t0 = std::chrono::steady_clock::now();
        const auto r = estimator.estimate(f.cloud(), c.masks ? &mask : nullptr, detections);
        const auto t1 = std::chrono::steady_clock::now();
        sink += r[0].distance;
        if (i >= 10) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());  // after warm-up
      }
      std::sort(ms.begin(), ms.end());
      const double median = ms[ms.size() / 2];
      const double p90 = ms[ms.size() * 9 / 10];
      std::printf("%-22s %4d %12.4f %12.4f %12.2f %13.0fx%s\n", c.name, ds, median, p90, 1e6 * median / box_pixels,
                  921.0 / median, sink > 0.0 ? "" : " ?");
    }
  std::printf(
      "(paper: 0.921 s mean per frame at ds = 8, 3.139 s at ds = 1, YOLOv7 included; its depth step alone\n"
      " is 0.901 s and 3.119 s)\n");
  return 0;
}
