// bench_chain: per-stage and whole-chain time of the cuboid chain on a simulated 640x480 substation bay with
// 8 enclosures in view (config/scenes/substation_bay.yaml, the frame of its camera path that shows the most),
// one core; and PCL's SACSegmentation per box on the same segments, for comparison. Prints figures; it is
// a benchmark, not a test.
//
//   bench_chain [--reps N] [--scene FILE] [--stride S] [--upright] [--no-upright-surface] [--no-pcl]
//
// Target (ARCHITECTURE.md): the whole chain <= 2 ms median for such a frame.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/io/scene_folder.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <time.h>

#ifndef SP_SOURCE_DIR
#define SP_SOURCE_DIR "."
#endif
#ifndef SP_SHARED_DIR
#define SP_SHARED_DIR SP_SOURCE_DIR "/../shared"
#endif

namespace sp = substation_perception::core;

namespace
{
/// CPU time of this thread (ms): what one core spent, without the time other processes on a loaded machine
/// took from it. Wall time is printed too; both are medians.
double threadCpuMs()
{
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double pct(std::vector<double> v, double q)
{
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

struct Frame
{
  std::vector<float> points;
  std::vector<std::uint16_t> labels;
  std::vector<sp::Detection2D> detections;
  sp::CloudView cloud;
  sp::LabelView label_view;
  int enclosures = 0;
  double t = 0.0;
};

void render(const sp::SceneRenderer& renderer, const sp::Scene& scene, double t, Frame& f)
{
  const sp::CameraIntrinsics& cam = renderer.intrinsics();
  const int n = cam.width * cam.height;
  f.points.assign(4 * static_cast<std::size_t>(n), 0.0f);
  f.labels.assign(static_cast<std::size_t>(n), 0);
  sp::FrameBuffers b;
  b.points = f.points.data();
  b.labels = f.labels.data();
  const Eigen::Isometry3d pose = scene.camera_path.poseAt(t);
  renderer.render(pose, 1, b);
  const auto truth = renderer.groundTruth(pose, f.labels.data());
  f.detections = sp::makeSegmentation(f.labels.data(), cam.width, cam.height, truth, sp::SegmentationDegradation(),
                                      scene.catalog, 1, 1);
  f.enclosures = 0;
  for (const sp::GroundTruthBox& g : truth) f.enclosures += g.visible_pixels >= 2000 ? 1 : 0;
  f.t = t;
  f.cloud = sp::CloudView::packedXyz(f.points.data(), cam.width, cam.height);
  f.label_view.data = reinterpret_cast<const std::uint8_t*>(f.labels.data());
  f.label_view.width = cam.width;
  f.label_view.height = cam.height;
  f.label_view.step = 2 * cam.width;
  f.label_view.bytes_per_pixel = 2;
}
}  // namespace

int main(int argc, char** argv)
{
  int reps = 200, stride = sp::MaskCropConfig().stride;
  bool with_pcl = true, upright = false, upright_surface = true;
  std::string scene_file = std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml";
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc)
      scene_file = argv[++i];
    else if (!std::strcmp(argv[i], "--stride") && i + 1 < argc)
      stride = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--upright"))
      upright = true;
    else if (!std::strcmp(argv[i], "--no-upright-surface"))
      upright_surface = false;
    else if (!std::strcmp(argv[i], "--no-pcl"))
      with_pcl = false;
    else
    {
      std::fprintf(stderr,
                   "usage: %s [--reps N] [--scene FILE] [--stride S] [--upright] [--no-upright-surface] [--no-pcl]\n",
                   argv[0]);
      return 2;
    }
  }
  const sp::Scene scene = sp::loadScene(scene_file);
  const sp::SceneRenderer renderer(scene, sp::CameraIntrinsics(), sp::DepthNoiseModel(), 1);
  // The frame of the path with the most enclosures in view (>= 2000 px each), preferring 8.
  Frame frame, probe;
  for (double t = 0.0; t < scene.camera_path.duration(); t += 0.25)
  {
    render(renderer, scene, t, probe);
    const bool better = frame.points.empty() || (frame.enclosures != 8 && probe.enclosures > frame.enclosures) ||
                        (probe.enclosures == 8 && frame.enclosures != 8);
    if (better) std::swap(frame, probe);
  }
  render(renderer, scene, frame.t, frame);  // views into the kept buffers
  int points = 0;
  sp::CuboidPipelineConfig config;
  config.mask_crop.stride = stride;
  // --upright: the enclosures upright, up from the camera's pose as tf gives it (also PlaneSegmentation's surface fit).
  config.cuboid_pose.upright = upright;
  // --no-upright-surface: upright without PlaneSegmentation's surface fit (what that fit costs).
  config.plane_segmentation.upright_surface = upright_surface;
  config.cuboid_pose.up = scene.camera_path.poseAt(frame.t).linear().transpose() * Eigen::Vector3d::UnitZ();
  const sp::FrameFit first = sp::fitCuboids(frame.cloud, frame.label_view, frame.detections, scene.catalog, config);
  int fitted = 0;
  for (const sp::InstanceFit& f : first.instances)
  {
    points += static_cast<int>(f.segment.indices.size());
    fitted += f.ok() ? 1 : 0;
  }
  std::printf("%s, t = %.2f s: %zu detections (%d enclosures with >= 2000 px), %d fitted, %d segment points\n",
              scene_file.c_str(), frame.t, frame.detections.size(), frame.enclosures, fitted, points);

  std::vector<double> crop, plane, axis, pose, total, cpu;
  for (int r = 0; r < reps; ++r)
  {
    const double c0 = threadCpuMs();
    const sp::FrameFit f = sp::fitCuboids(frame.cloud, frame.label_view, frame.detections, scene.catalog, config);
    cpu.push_back(threadCpuMs() - c0);
    crop.push_back(f.times.mask_crop_ms);
    plane.push_back(f.times.plane_segmentation_ms);
    axis.push_back(f.times.axis_search_ms);
    pose.push_back(f.times.cuboid_pose_ms);
    total.push_back(f.total_ms);
  }
  std::printf("\nchain over %d runs, one core, MaskCrop stride %d for masks >= %d px (ms)   median     p90\n", reps,
              stride, config.mask_crop.stride_min_pixels);
  std::printf("  MaskCrop (whole frame)           %8.3f %8.3f\n", pct(crop, 0.5), pct(crop, 0.9));
  std::printf("  PlaneSegmentation                %8.3f %8.3f\n", pct(plane, 0.5), pct(plane, 0.9));
  std::printf("  AxisSearch                       %8.3f %8.3f\n", pct(axis, 0.5), pct(axis, 0.9));
  std::printf("  CuboidPose                       %8.3f %8.3f\n", pct(pose, 0.5), pct(pose, 0.9));
  std::printf("  whole chain (fitCuboids)         %8.3f %8.3f   target <= 2 ms median\n", pct(total, 0.5),
              pct(total, 0.9));
  std::printf("  whole chain, thread CPU time     %8.3f %8.3f\n", pct(cpu, 0.5), pct(cpu, 0.9));
  std::printf("  per segment point                %8.1f ns\n", 1e6 * pct(total, 0.5) / std::max(1, points));

  if (!with_pcl) return 0;
  // PCL's SACSegmentation (RANSAC plane, 5 mm, 1000 iterations max, coefficient refinement) on each segment:
  // the textbook call this chain replaces. The copy into a pcl::PointCloud is not timed. Segments at full
  // resolution (MaskCrop stride 1) for both, on the bay frame and on the real scenes of SP_SHARED_DIR.
  const int pcl_reps = std::max(3, reps / 20);
  const auto comparePlanes = [&](const sp::CloudView& cloud, const float* points, const sp::InstanceFit& f)
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
    for (const int i : f.segment.indices)
    {
      const float* p = points + 4 * static_cast<std::size_t>(i);
      pc->push_back(pcl::PointXYZ(p[0], p[1], p[2]));
    }
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(0.005);
    seg.setMaxIterations(1000);
    seg.setOptimizeCoefficients(true);
    seg.setInputCloud(pc);
    std::vector<double> t_pcl, t_ours;
    for (int r = 0; r < pcl_reps; ++r)
    {
      pcl::PointIndices inliers;
      pcl::ModelCoefficients coefficients;
      auto t0 = std::chrono::steady_clock::now();
      seg.segment(inliers, coefficients);
      t_pcl.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      t0 = std::chrono::steady_clock::now();
      const sp::PlaneSegmentationResult ours =
          sp::segmentPlanes(cloud, f.segment.indices, sp::PlaneSegmentationConfig());
      t_ours.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("  id %2d %-16s %7zu %9.3f %9.3f\n", f.id, f.class_name.c_str(), f.segment.indices.size(),
                pct(t_pcl, 0.5), pct(t_ours, 0.5));
  };
  sp::CuboidPipelineConfig full = config;
  full.mask_crop.stride = 1;
  std::printf("\nplane fit per box, median of %d (ms)   points       PCL      ours (all planes, up to 3)\n", pcl_reps);
  std::printf(" bay frame:\n");
  for (const sp::InstanceFit& f :
       sp::fitCuboids(frame.cloud, frame.label_view, frame.detections, scene.catalog, full).instances)
    if (f.segment.ok()) comparePlanes(frame.cloud, frame.points.data(), f);
  const std::string boxes = std::string(SP_SHARED_DIR) + "/data/boxes";
  const char* real[] = {
      "6dof_cheezit",       "6dof_sugar", "mosd_learn00", "mosd_learn13", "pcltest_grabber_142255_814",
      "pcltest_milk_carton"};
  try
  {
    const sp::Catalog catalog = sp::Catalog::load(boxes + "/catalog.yaml");
    for (const char* name : real)
    {
      const sp::SceneFolder s = sp::readSceneFolder(boxes + "/" + name);
      std::printf(" %s:\n", name);
      for (const sp::InstanceFit& f : sp::fitCuboids(s.cloud(), s.labelView(), s.instances, catalog, full).instances)
        if (f.segment.ok()) comparePlanes(s.cloud(), s.points.data(), f);
    }
  }
  catch (const std::exception& e)
  {
    std::printf(" real scenes skipped: %s\n", e.what());
  }
  return 0;
}
