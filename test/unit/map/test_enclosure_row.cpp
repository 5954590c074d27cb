// The registry on the simulated cabinet row, without ROS: the camera drives the scene's path, every frame is
// rendered, fitted by the cuboid chain (fitCuboids) and fused in the map frame. Every ground-truth cabinet must
// end up in the registry exactly once, within 3 cm and 2 degrees, and the error must shrink with sightings.
// Prints the table of doc/enclosure_map.md.
#include "fit_in_map.h"
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
double rotationErrorDeg(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth, const Eigen::Vector3d& dims)
{
  double best = 180.0;
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(dims, 1e-9))
    best = std::min(
        best, std::abs(Eigen::AngleAxisd(Eigen::Matrix3d(truth.transpose() * estimate * s)).angle()) * 180.0 / M_PI);
  return best;
}
}  // namespace

TEST(EnclosureRow, EveryCabinetOnceWithinThreeCentimetresAndTwoDegrees)
{
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/cabinet_row.yaml");
  const sp::CameraIntrinsics camera;
  const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 11);
  const int n = camera.width * camera.height;
  std::vector<float> points(4 * static_cast<std::size_t>(n));
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(n));
  sp::FrameBuffers buffers;
  buffers.points = points.data();
  buffers.labels = labels.data();
  sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), camera.width, camera.height);
  sp::LabelView label_view;
  label_view.data = reinterpret_cast<const std::uint8_t*>(labels.data());
  label_view.width = camera.width;
  label_view.height = camera.height;
  label_view.step = 2 * camera.width;
  label_view.bytes_per_pixel = 2;

  sp::EnclosureRegistry registry;  // defaults: confirmation after 5 sightings
  const sp::CuboidPipelineConfig config;
  std::map<std::uint16_t, std::uint32_t> registry_id_of;  // ground-truth instance -> registry id
  // error[gt][sightings] of the fused estimate right after that sighting
  std::map<std::uint16_t, std::map<int, std::pair<double, double>>> history;
  const double duration = scene.camera_path.duration(), dt = 1.0 / 6.0;  // one pass at 6 frames per second
  int frames = 0, fits = 0;
  for (double t = 0.0; t < duration; t += dt, ++frames)
  {
    const Eigen::Isometry3d T_map_cam = scene.camera_path.poseAt(t);
    renderer.render(T_map_cam, static_cast<std::uint64_t>(frames), buffers);
    const auto truth = renderer.groundTruth(T_map_cam, labels.data());
    const std::vector<sp::Detection2D> detections = sp::makeSegmentation(
        labels.data(), camera.width, camera.height, truth, sp::SegmentationDegradation(), scene.catalog, 11, frames);
    const sp::FrameFit frame = sp::fitCuboids(cloud, label_view, detections, scene.catalog, config);
    for (const sp::InstanceFit& fit : frame.instances)
    {
      // Partial views are left out, as the nodelet's ~use_partial (false) does: the centre of a box cut by the
      // image border or hidden behind its neighbour is not observable along the cut side.
      if (!fit.ok() || !fit.cuboid.known_class || fit.cuboid.partial) continue;
      ++fits;
      const sp::ObserveResult r = registry.observe(sp::fitInMap(fit, T_map_cam, t));
      ASSERT_TRUE(r.accepted) << r.problem;
      if (r.conflicting) continue;
      const auto gt = std::find_if(truth.begin(), truth.end(),
                                   [&](const sp::GroundTruthBox& g) { return g.instance_id == fit.id; });
      ASSERT_NE(gt, truth.end());
      registry_id_of.emplace(fit.id, r.id);
      const sp::Enclosure* e = registry.find(r.id);
      history[fit.id][e->times_seen] = {(e->position - gt->T_map_box.translation()).norm(),
                                        rotationErrorDeg(e->rotation, gt->T_map_box.linear(), e->dimensions)};
    }
    registry.expire(t);
  }
  std::printf("%d frames, %d cuboid fits, %zu registry entries\n", frames, fits, registry.enclosures().size());
  for (const sp::Enclosure& e : registry.enclosures())
  {
    double best = 1e9;
    for (const sp::SceneObject* g : scene.enclosures())
      best = std::min(best, (e.position - g->T_map_object.translation()).norm());
    std::printf("  entry %u seen %d confirmed %d nearest gt %.3f m\n", e.id, e.times_seen, e.confirmed, best);
  }

  // Every ground-truth cabinet: exactly one confirmed entry near it; no confirmed entry elsewhere.
  const std::vector<const sp::SceneObject*> gts = scene.enclosures();
  ASSERT_EQ(gts.size(), 6u);
  int matched = 0;
  std::printf("\n  %-10s %4s %10s %9s %6s\n", "cabinet", "id", "pos_err_mm", "rot_err_deg", "seen");
  for (const sp::SceneObject* g : gts)
  {
    std::vector<const sp::Enclosure*> near;
    for (const sp::Enclosure& e : registry.enclosures())
      if (e.confirmed && (e.position - g->T_map_object.translation()).norm() < 0.3) near.push_back(&e);
    ASSERT_EQ(near.size(), 1u) << g->name << ": " << near.size() << " confirmed enclosures within 30 cm";
    const sp::Enclosure& e = *near[0];
    ++matched;
    const double pe = (e.position - g->T_map_object.translation()).norm();
    const double re = rotationErrorDeg(e.rotation, g->T_map_object.linear(), g->dimensions);
    std::printf("  %-10s %4u %10.1f %9.2f %6d\n", g->name.c_str(), e.id, 1000.0 * pe, re, e.times_seen);
    EXPECT_EQ(e.class_name, g->class_name);
    EXPECT_LE(pe, 0.03) << g->name;
    EXPECT_LE(re, 2.0) << g->name;
  }
  int confirmed = 0;
  for (const sp::Enclosure& e : registry.enclosures()) confirmed += e.confirmed ? 1 : 0;
  EXPECT_EQ(confirmed, matched) << "duplicates or phantoms among the confirmed enclosures";

  // Error against sightings: median over the cabinets of the fused error after k sightings.
  std::printf("\n  %9s %14s %14s %8s\n", "sightings", "median_pos_mm", "median_rot_deg", "cabinets");
  std::vector<double> med_pos;
  for (const int k : {1, 2, 5, 10, 20, 40, 80})
  {
    std::vector<double> pe, re;
    for (const auto& h : history)
    {
      const auto it = h.second.find(k);
      if (it == h.second.end()) continue;
      pe.push_back(it->second.first);
      re.push_back(it->second.second);
    }
    if (pe.size() < 3) continue;
    std::nth_element(pe.begin(), pe.begin() + pe.size() / 2, pe.end());
    std::nth_element(re.begin(), re.begin() + re.size() / 2, re.end());
    std::printf("  %9d %14.1f %14.2f %8zu\n", k, 1000.0 * pe[pe.size() / 2], re[re.size() / 2], pe.size());
    med_pos.push_back(pe[pe.size() / 2]);
  }
  ASSERT_GE(med_pos.size(), 3u);
  EXPECT_LT(med_pos.back(), med_pos.front()) << "the error must shrink as sightings accumulate";
}
