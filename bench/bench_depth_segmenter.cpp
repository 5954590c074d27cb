// bench_depth_segmenter: DepthSegmenter per 640x480 frame, by stage, next to the cuboid chain on the same frames
// and masks (the segmenter's share of a frame). Frames along the camera paths of cabinet_row and substation_bay.
//
//   taskset -c 1 bench_depth_segmenter [--frames N] [--reps R]
//
// Prints medians over frames of the per-frame median over R repetitions, and the time ratios of 2-px cells and of
// no colour to the defaults, alternated with them in the same run. A benchmark, not a test: it never fails on
// time; compare figures from one run on one machine.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/segment/depth_segmenter.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#ifndef SP_SOURCE_DIR
#define SP_SOURCE_DIR "."
#endif

namespace sp = substation_perception::core;

namespace
{
double median(std::vector<double> v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string cpuName()
{
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, 10, "model name") == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}
}  // namespace

int main(int argc, char** argv)
{
  int frames = 8, reps = 15;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else
    {
      std::fprintf(stderr, "usage: %s [--frames N] [--reps R]\n", argv[0]);
      return 2;
    }
  }
  const sp::Catalog catalog = sp::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
  const sp::CameraIntrinsics camera;
  std::printf("bench_depth_segmenter: %dx%d frames, %d per scene, %d repetitions each, %s\n", camera.width,
              camera.height, frames, reps, cpuName().c_str());
  std::printf("%-16s %8s %8s %8s %8s %8s | %9s %7s %6s | %8s %8s\n", "scene", "total", "grid", "regions", "faces",
              "labels", "chain ms", "share", "inst", "2px/3px", "nocol/col");
  for (const char* name : {"cabinet_row", "substation_bay"})
  {
    const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/" + name + ".yaml");
    const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 3);
    sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog);
    // The alternatives the defaults were chosen against, run alternately with them on the same frames: 2-px cells
    // (windows and smallest face kept in pixels) and no colour.
    sp::DepthSegmenterConfig fine_config;
    fine_config.cell_px = 2;
    for (int& r : fine_config.normal_radius_cells) r = (3 * r + 1) / 2;  // 1, 2, 3 cells of 3 px -> 2, 3, 5 of 2 px
    fine_config.min_face_cells = 80;
    sp::DepthSegmenter fine(fine_config, catalog);
    std::vector<double> fine_ratio, plain_ratio;
    std::vector<float> points(4 * static_cast<std::size_t>(camera.width) * camera.height);
    std::vector<double> total, grid, regions, faces, labels, chain, instances;
    for (int f = 0; f < frames; ++f)
    {
      const Eigen::Isometry3d T = scene.camera_path.poseAt(scene.camera_path.duration() * f / frames);
      sp::FrameBuffers buffers;
      buffers.points = points.data();
      renderer.render(T, static_cast<std::uint64_t>(f), buffers);
      const sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), camera.width, camera.height);
      const Eigen::Vector3d up = T.linear().transpose() * Eigen::Vector3d::UnitZ();
      std::vector<double> t, g, r, fc, l, c, t_fine, t_plain;
      sp::InstanceMasks masks;
      const sp::CloudColour colour = sp::CloudColour::packedRgb(points.data(), camera.width);
      for (int k = 0; k < reps; ++k)
      {
        sp::DepthSegmenterStats stats, other;
        fine.segment(cloud, &other, up, colour);
        t_fine.push_back(other.ms);
        segmenter.segment(cloud, &other, up);
        t_plain.push_back(other.ms);
        masks = segmenter.segment(cloud, &stats, up, colour);
        t.push_back(stats.ms);
        g.push_back(stats.grid_ms);
        r.push_back(stats.regions_ms);
        fc.push_back(stats.faces_ms);
        l.push_back(stats.labels_ms);
        const sp::LabelView view = sp::LabelView::mono16(masks.labels.data(), masks.width, masks.height);
        const auto start = std::chrono::steady_clock::now();
        sp::fitCuboids(cloud, view, masks.detections, catalog, sp::CuboidPipelineConfig());
        c.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      }
      total.push_back(median(t));
      fine_ratio.push_back(median(t_fine) / median(t));
      plain_ratio.push_back(median(t_plain) / median(t));
      grid.push_back(median(g));
      regions.push_back(median(r));
      faces.push_back(median(fc));
      labels.push_back(median(l));
      chain.push_back(median(c));
      instances.push_back(static_cast<double>(masks.detections.size()));
    }
    const double seg = median(total), fit = median(chain);
    std::printf("%-16s %8.2f %8.2f %8.2f %8.2f %8.2f | %9.2f %6.0f%% %6.0f | %8.2f %8.2f\n", name, seg, median(grid),
                median(regions), median(faces), median(labels), fit, 100.0 * seg / (seg + fit), median(instances),
                median(fine_ratio), median(plain_ratio));
  }
  std::printf(
      "ms per frame (medians); share = segmenter / (segmenter + chain on its masks); 2px/3px and nocol/col:\n"
      "median over frames of the time ratio to the defaults, each run alternately with them on the same frame\n");
  return 0;
}
