// eval_map_enclosures: the map's enclosures against the simulator's ground truth after the demo's first 40 s on the
// bay scene, without ROS: every frame rendered along the camera path, fitted by the chain and fused by the
// registry (partial fits left out, as the nodelet's ~use_partial: false). Prints each enclosure's fused error.
//
//   eval_map_enclosures [--rate HZ (10)] [--seconds S (40)] [--upright] [--no-track] [--trace ID]
//
// As the nodelets do by default: CuboidPose's track (per id, in the map frame as with ~up_frame, 1 s timeout) picks
// the face where a frame's sides fit several; the map leaves out partial fits (~use_partial false). --trace ID prints
// every fit of that instance id (mapped or not) with its error against the ground truth.
#include "fit_in_map.h"
#include "sim_eval_support.h"  // renderAndFit, rotationErrorDeg
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/chain/cuboid_tracks.h"
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace sp = substation_perception::core;

int main(int argc, char** argv)
{
  double rate = 10.0, seconds = 40.0;
  bool upright = false, track = true;
  int trace = -1;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--rate") && i + 1 < argc)
      rate = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--upright"))
      upright = true;
    else if (!std::strcmp(argv[i], "--no-track"))
      track = false;
    else if (!std::strcmp(argv[i], "--trace") && i + 1 < argc)
      trace = std::atoi(argv[++i]);
    else
    {
      std::fprintf(stderr, "usage: %s [--rate HZ] [--seconds S] [--upright] [--no-track] [--trace ID]\n", argv[0]);
      return 2;
    }
  }
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
  const sp::CameraIntrinsics camera;
  const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 1);  // the demo's seed
  sp::EnclosureRegistry registry;
  sp::CuboidPipelineConfig config;
  config.cuboid_pose.upright = upright;
  sp::CuboidTracks tracks(1.0);  // CuboidPose's, in the map frame (~up_frame map)
  int frame = 0;
  for (double t = 0.0; t < seconds; t += 1.0 / rate, ++frame)
  {
    const Eigen::Isometry3d T = scene.camera_path.poseAt(t);
    sp::CuboidPipelineConfig c = config;
    c.cuboid_pose.up = T.linear().transpose() * Eigen::Vector3d::UnitZ();  // tf's up
    std::vector<sp::GroundTruthBox, Eigen::aligned_allocator<sp::GroundTruthBox>> truth;
    sp::FrameFit fit = sp::sim_eval::renderAndFit(renderer, T, static_cast<std::uint64_t>(frame),
                                                  sp::SegmentationDegradation(), scene.catalog, c, truth);
    const Eigen::Matrix3d R_cam_map = T.linear().transpose();
    for (sp::InstanceFit& f : fit.instances)
    {
      if (!f.ok()) continue;
      if (track)
      {
        f.cuboid = tracks.estimate(f.id, f.class_name, t, f.rectangles, scene.catalog.find(f.class_name), c.cuboid_pose,
                                   &R_cam_map);
        if (!f.cuboid.ok()) continue;
      }
      const bool mapped = f.cuboid.known_class && !f.cuboid.partial;
      if (mapped) registry.observe(sp::fitInMap(f, T, t));
      if (f.id == trace)
        for (const sp::GroundTruthBox& g : truth)
          if (g.instance_id == f.id)
            std::printf("t %5.1f range %.2f face %-6s %s%s%s%s pos %6.1f mm rot %6.2f deg%s\n", t,
                        g.T_cam_box.translation().norm(), f.cuboid.face.c_str(), f.cuboid.partial ? "partial " : "",
                        f.cuboid.ambiguous ? "ambiguous " : "", f.cuboid.decided ? "decided " : "",
                        f.cuboid.face_from_track ? "from-track " : "",
                        1000.0 * (f.cuboid.position - g.T_cam_box.translation()).norm(),
                        sp::sim_eval::rotationErrorDeg(f.cuboid.rotation, g.T_cam_box.linear(), g.dimensions),
                        mapped ? "  mapped" : "");
    }
    registry.expire(t);
  }
  std::printf(
      "bay scene, %.0f s at %.0f Hz (%d frames), upright %s, track %s: each enclosure's nearest confirmed "
      "entry\n",
      seconds, rate, frame, upright ? "on" : "off", track ? "on" : "off");
  std::printf("  %-20s %-14s %8s %8s %6s\n", "enclosure", "class", "pos_mm", "rot_deg", "seen");
  int within = 0, total = 0, confirmed = 0;
  for (const sp::Enclosure& e : registry.enclosures()) confirmed += e.confirmed ? 1 : 0;
  for (const sp::SceneObject* g : scene.enclosures())
  {
    const sp::Enclosure* best = nullptr;
    double d = 1e9;
    for (const sp::Enclosure& e : registry.enclosures())
      if (e.confirmed && (e.position - g->T_map_object.translation()).norm() < d)
      {
        d = (e.position - g->T_map_object.translation()).norm();
        best = &e;
      }
    ++total;
    within += d <= 0.03 ? 1 : 0;
    if (best == nullptr)
    {
      std::printf("  %-20s %-14s %8s\n", g->name.c_str(), g->class_name.c_str(), "missing");
      continue;
    }
    std::printf("  %-20s %-14s %8.1f %8.2f %6d\n", g->name.c_str(), g->class_name.c_str(), 1000.0 * d,
                sp::sim_eval::rotationErrorDeg(best->rotation, g->T_map_object.linear(), g->dimensions),
                best->times_seen);
  }
  std::printf("%d of %d enclosures within 3 cm; %d confirmed entries\n", within, total, confirmed);
  return 0;
}
