// Map update time per 640x480 frame at 5 cm and map memory / leaves after a full pass of the bay scene, OccupancyMap
// (endpoints merged per voxel, stamp grid, batched pruning descent; decimation 1 and 2, and 2 without the depth-edge
// filter) against octomap's plain insertPointCloud of the full frame. Usage: bench_enclosure_map [frames (60)]
// [--no-plain (OccupancyMap only)]
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
double median(std::vector<double> v)
{
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv)
{
  int frames = 60;
  bool plain_too = true;  // --no-plain: OccupancyMap alone (profiling)
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--no-plain")
      plain_too = false;
    else if (std::atoi(argv[i]) > 0)
      frames = std::atoi(argv[i]);
    else
    {
      std::fprintf(stderr, "usage: %s [FRAMES (default 60)] [--no-plain]\n", argv[0]);
      return 2;
    }
  }
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
  const sp::CameraIntrinsics camera;
  const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 1);
  const int n = camera.width * camera.height;
  std::vector<float> points(4 * static_cast<std::size_t>(n));
  sp::FrameBuffers buffers;
  buffers.points = points.data();
  sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), camera.width, camera.height);

  sp::OccupancyMapConfig c1, c2, c2_all;
  c1.cloud_decimation = 1;
  c2.cloud_decimation = 2;
  c2_all.cloud_decimation = 2;
  c2_all.edge_jump_rel = 0.0;  // the depth-edge filter off: its cost
  sp::OccupancyMap m1(c1), m2(c2), m2_all(c2_all);
  octomap::OcTree plain(0.05);
  std::vector<double> t1, t2, t2_all, tp;
  const double duration = scene.camera_path.duration();
  for (int f = 0; f < frames; ++f)
  {
    const Eigen::Isometry3d T = scene.camera_path.poseAt(duration * f / frames);  // one full pass
    renderer.render(T, static_cast<std::uint64_t>(f), buffers);
    t1.push_back(m1.insertCloud(cloud, T).milliseconds);
    t2.push_back(m2.insertCloud(cloud, T).milliseconds);
    t2_all.push_back(m2_all.insertCloud(cloud, T).milliseconds);
    if (!plain_too) continue;
    const auto s = std::chrono::steady_clock::now();
    octomap::Pointcloud pc;
    pc.reserve(n);
    for (int i = 0; i < n; ++i)
    {
      const float* p = &points[4 * static_cast<std::size_t>(i)];
      if (!std::isfinite(p[2])) continue;
      const Eigen::Vector3d m = T * Eigen::Vector3d(p[0], p[1], p[2]);
      pc.push_back(static_cast<float>(m.x()), static_cast<float>(m.y()), static_cast<float>(m.z()));
    }
    const Eigen::Vector3d o = T.translation();
    plain.insertPointCloud(pc, octomap::point3d(o.x(), o.y(), o.z()), c1.max_range);
    tp.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s).count());
  }
  std::printf("bay scene, %d frames 640x480 over one pass, resolution 0.05 m, max_range %.1f m (one core)\n", frames,
              c1.max_range);
  std::printf("  %-44s %9s %9s %11s %9s\n", "method", "median_ms", "max_ms", "memory_KiB", "leaves");
  std::printf("  %-44s %9.1f %9.1f %11.0f %9zu\n", "OccupancyMap insertCloud, decimation 1", median(t1),
              *std::max_element(t1.begin(), t1.end()), m1.memoryBytes() / 1024.0, m1.leafCount());
  std::printf("  %-44s %9.1f %9.1f %11.0f %9zu\n", "OccupancyMap insertCloud, decimation 2 (default)", median(t2),
              *std::max_element(t2.begin(), t2.end()), m2.memoryBytes() / 1024.0, m2.leafCount());
  std::printf("  %-44s %9.1f %9.1f %11.0f %9zu\n", "  the same, depth edges inserted too", median(t2_all),
              *std::max_element(t2_all.begin(), t2_all.end()), m2_all.memoryBytes() / 1024.0, m2_all.leafCount());
  if (plain_too)
    std::printf("  %-44s %9.1f %9.1f %11.0f %9zu\n", "octomap insertPointCloud, full frame", median(tp),
                *std::max_element(tp.begin(), tp.end()), plain.memoryUsage() / 1024.0, plain.getNumLeafNodes());
  return 0;
}
