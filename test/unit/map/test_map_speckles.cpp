// The OctoMap people look at after 40 s of the demo: the bay scene's camera path rendered with the D435-like noise
// (flying pixels included), one frame every 0.5 s as the EnclosureMap inserts them. Occupied voxels with no
// occupied voxel among their 26 neighbours (what octomap_server's filter_speckles removes) float in the air: the
// target is under 1 % of the occupied voxels, with every voxel of the enclosures' visible surfaces still there.
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
struct MapFigures
{
  sp::OccupancyMap map;
  std::size_t occupied = 0;  ///< occupied leaves
  std::size_t isolated = 0;  ///< of them, with no occupied 26-neighbour
};

bool nearBoxSurface(const sp::SceneObject& o, const Eigen::Vector3f& c, double margin)
{
  const Eigen::Vector3d q = o.T_map_object.inverse() * c.cast<double>();
  const Eigen::Vector3d half = 0.5 * o.dimensions;
  const Eigen::Vector3d d = q.cwiseAbs() - half;  // > 0 outside along that axis
  if (d.maxCoeff() > margin) return false;        // outside the grown box
  return d.maxCoeff() > -margin;                  // and not deep inside
}

MapFigures figures(sp::OccupancyMap map)
{
  MapFigures f;
  const double res = map.resolution();
  const std::vector<sp::OccupiedVoxel> voxels = map.occupiedVoxels();
  for (const sp::OccupiedVoxel& v : voxels)
  {
    ++f.occupied;
    bool alone = v.size <= 1.5 * res;  // a pruned (bigger) leaf is never a speckle
    for (int dx = -1; dx <= 1 && alone; ++dx)
      for (int dy = -1; dy <= 1 && alone; ++dy)
        for (int dz = -1; dz <= 1 && alone; ++dz)
          if ((dx | dy | dz) != 0 && map.occupancy(v.centre.cast<double>() + res * Eigen::Vector3d(dx, dy, dz)) > 0.5)
            alone = false;
    f.isolated += alone;
  }
  f.map = std::move(map);
  return f;
}

/// The enclosure-surface voxels of `exact` (a noise-free camera's map) that `noisy` has occupied too.
double enclosureRecall(const MapFigures& exact, const MapFigures& noisy, const sp::Scene& scene)
{
  std::size_t n = 0, kept = 0;
  for (const sp::OccupiedVoxel& v : exact.map.occupiedVoxels())
    for (const sp::SceneObject* o : scene.enclosures())
      if (nearBoxSurface(*o, v.centre, exact.map.resolution()))
      {
        ++n;
        kept += noisy.map.occupancy(v.centre.cast<double>()) > 0.5;
        break;
      }
  return n ? static_cast<double>(kept) / n : 0.0;
}

MapFigures demoMap(const sp::OccupancyMapConfig& config, const sp::Scene& scene, bool noisy = true)
{
  const sp::CameraIntrinsics camera;
  sp::DepthNoiseModel noise;
  noise.enabled = noisy;
  const sp::SceneRenderer renderer(scene, camera, noise, 1);  // the demo's seed
  std::vector<float> points(4 * static_cast<std::size_t>(camera.width) * camera.height);
  sp::FrameBuffers buffers;
  buffers.points = points.data();
  const sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), camera.width, camera.height);
  sp::OccupancyMap map(config);
  for (int k = 0; k < 80; ++k)  // 40 s, a frame every 0.5 s (cloud_insert_period); 15 camera frames apart at 30 Hz
  {
    const Eigen::Isometry3d T = scene.camera_path.poseAt(0.5 * k);
    renderer.render(T, static_cast<std::uint64_t>(15 * k), buffers);
    map.insertCloud(cloud, T);
  }
  return figures(std::move(map));
}
}  // namespace

TEST(MapSpeckles, UnderOnePercentIsolatedAfterFortySecondsOfTheDemo)
{
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
  const MapFigures exact = demoMap(sp::OccupancyMapConfig(), scene, false);  // a noise-free camera's map
  sp::OccupancyMapConfig unfiltered;
  unfiltered.edge_jump_rel = 0.0;
  const MapFigures before = demoMap(unfiltered, scene);
  const MapFigures after = demoMap(sp::OccupancyMapConfig(), scene);
  std::printf(
      "40 s of the demo (bay, 80 frames): occupied voxels, isolated, enclosure-surface voxels of the noise-free "
      "map kept\n");
  for (const MapFigures* f : {&before, &after})
    std::printf("  %-24s %6zu  %4zu (%.2f %%)  %.2f %%\n", f == &before ? "every point" : "depth edges left out",
                f->occupied, f->isolated, 100.0 * f->isolated / f->occupied, 100.0 * enclosureRecall(exact, *f, scene));
  EXPECT_LT(static_cast<double>(after.isolated) / after.occupied, 0.01);
  EXPECT_LT(after.isolated, before.isolated / 5) << "the edge filter removes most of the floating voxels";
  // The enclosures' surfaces are all there: what the unfiltered map keeps, less a few voxels' worth.
  EXPECT_GT(enclosureRecall(exact, after, scene), enclosureRecall(exact, before, scene) - 0.005);
  EXPECT_GT(enclosureRecall(exact, after, scene), 0.98);
}
