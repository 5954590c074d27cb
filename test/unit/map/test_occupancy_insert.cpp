// OccupancyMap::insertCloud (stamp grid, own ray casting, batched pruning descent) against octomap's own
// insertPointCloud on small synthetic clouds: a wrong fast path changes the classification or the log-odds.
#include "substation_perception/map/occupancy_map.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
const int kW = 48, kH = 36;

sp::CloudView view(const std::vector<float>& xyzw)
{
  sp::CloudView c = sp::CloudView::packedXyz(xyzw.data(), kW, kH);
  return c;
}

/// Random points in a camera frustum (z forward) with ranges in [lo, hi]; every 7th point NaN; pixels 0..9 share
/// one direction at different ranges, so rays pass through other rays' endpoint voxels.
std::vector<float> randomCloud(std::mt19937& rng, float lo, float hi)
{
  std::uniform_real_distribution<float> lateral(-0.6f, 0.6f), range(lo, hi);
  std::vector<float> xyzw(4 * kW * kH, 0.0f);
  const Eigen::Vector3f shared = Eigen::Vector3f(lateral(rng), lateral(rng), 1.0f).normalized();
  for (int i = 0; i < kW * kH; ++i)
  {
    Eigen::Vector3f p = Eigen::Vector3f(lateral(rng), lateral(rng), 1.0f).normalized();
    if (i < 10)
      p = shared * (lo + (hi - lo) * static_cast<float>(i) / 10.0f);
    else
      p *= range(rng);
    if (i % 7 == 3) p = Eigen::Vector3f::Constant(NAN);
    xyzw[4 * i] = p.x();
    xyzw[4 * i + 1] = p.y();
    xyzw[4 * i + 2] = p.z();
  }
  return xyzw;
}

Eigen::Isometry3d pose(double yaw, double pitch, const Eigen::Vector3d& t)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

/// The cloud in the map frame as insertCloud computes it (float), for octomap.
octomap::Pointcloud toMap(const std::vector<float>& xyzw, const Eigen::Isometry3d& T)
{
  const Eigen::Matrix3f r = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  octomap::Pointcloud pc;
  for (int i = 0; i < kW * kH; ++i)
  {
    const Eigen::Vector3f p(xyzw[4 * i], xyzw[4 * i + 1], xyzw[4 * i + 2]);
    if (!p.allFinite()) continue;
    const Eigen::Vector3f m = r * p + t;
    pc.push_back(m.x(), m.y(), m.z());
  }
  return pc;
}

octomap::point3d origin(const Eigen::Isometry3d& T)
{
  const Eigen::Vector3f t = T.translation().cast<float>();
  return octomap::point3d(t.x(), t.y(), t.z());
}

void setModel(octomap::OcTree& tree, const sp::OccupancyMapConfig& c)
{
  tree.setProbHit(c.hit);
  tree.setProbMiss(c.miss);
  tree.setClampingThresMin(c.min);
  tree.setClampingThresMax(c.max);
}

/// Calls f(centre) for every finest voxel of a (possibly pruned) leaf.
template <class F>
void forEachVoxel(const octomap::OcTree::leaf_iterator& it, double res, F&& f)
{
  const double size = it.getSize();
  const int n = static_cast<int>(std::lround(size / res));
  const octomap::point3d c = it.getCoordinate();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        f(octomap::point3d(static_cast<float>(c.x() - 0.5 * size + (i + 0.5) * res),
                           static_cast<float>(c.y() - 0.5 * size + (j + 0.5) * res),
                           static_cast<float>(c.z() - 0.5 * size + (k + 0.5) * res)));
}

/// The map's tree (binary: free / occupied) as an octomap tree.
octomap::OcTree binaryOf(const sp::OccupancyMap& map)
{
  octomap::OcTree out(map.resolution());
  std::istringstream s(map.toBinary(), std::ios::binary);
  EXPECT_TRUE(out.readBinary(s));
  return out;
}

const Eigen::Isometry3d kPoses[] = {
    pose(0.0, 0.0, Eigen::Vector3d(0.01, 0.02, 0.03)),   pose(0.3, -0.2, Eigen::Vector3d(0.21, -0.13, 0.4)),
    pose(-0.5, 0.4, Eigen::Vector3d(-0.3, 0.25, 0.11)),  pose(1.6, 0.0, Eigen::Vector3d(0.0, 0.0, 0.0)),
    pose(3.0, -1.4, Eigen::Vector3d(0.55, 0.45, -0.32)), pose(0.3, -0.2, Eigen::Vector3d(0.21, -0.13, 0.4)),
};
}  // namespace

// Points within max_range: with the endpoints merged per voxel and rays cast to voxel centres, insertCloud is
// octomap's insertPointCloud(discretize = true, lazy_eval = false), to the log-odds: same known voxels, same
// values, and the same pruning (leaf count). Repeated frames reach the clamping thresholds and prune free space.
// Also without a range limit (the hash-set fallback).
TEST(OccupancyInsert, MatchesOctomapDiscretizedInsertion)
{
  for (const double max_range : {3.0, -1.0})
  {
    SCOPED_TRACE(max_range);
    sp::OccupancyMapConfig config;
    config.max_range = max_range;
    config.cloud_decimation = 1;
    config.edge_jump_rel = 0.0;  // octomap inserts every point
    sp::OccupancyMap map(config);
    octomap::OcTree ref(config.resolution);
    setModel(ref, config);
    std::mt19937 rng(7);
    for (int round = 0; round < 3; ++round)
      for (const Eigen::Isometry3d& T : kPoses)
      {
        // ranges <= 2.5 m: a point and its voxel centre are on the same side of max_range
        const std::vector<float> cloud = randomCloud(rng, 0.2f, 2.5f);
        for (int repeat = 0; repeat < (round == 1 ? 4 : 1); ++repeat)
        {
          map.insertCloud(view(cloud), T);
          ref.insertPointCloud(toMap(cloud, T), origin(T), max_range, false, true);
        }
      }
    const double res = config.resolution;
    std::size_t known = 0, occupied = 0, mismatches = 0;
    for (auto it = ref.begin_leafs(), end = ref.end_leafs(); it != end; ++it)
      forEachVoxel(it, res,
                   [&](const octomap::point3d& c)
                   {
                     ++known;
                     if (it->getLogOdds() > 0.0f) ++occupied;
                     const double p = map.occupancy(Eigen::Vector3d(c.x(), c.y(), c.z()));
                     if (!(std::abs(p - it->getOccupancy()) < 1e-6)) ++mismatches;
                   });
    EXPECT_GT(known, 20000u);
    EXPECT_GT(occupied, 2000u);
    EXPECT_EQ(mismatches, 0u);
    // ... and nothing known to the map that octomap does not know (binary: same classification).
    const octomap::OcTree mine = binaryOf(map);
    std::size_t mine_known = 0, extra = 0;
    for (auto it = mine.begin_leafs(), end = mine.end_leafs(); it != end; ++it)
      forEachVoxel(it, res,
                   [&](const octomap::point3d& c)
                   {
                     ++mine_known;
                     const octomap::OcTreeNode* n = ref.search(c);
                     if (n == nullptr || ref.isNodeOccupied(n) != mine.isNodeOccupied(*it)) ++extra;
                   });
    EXPECT_EQ(mine_known, known);
    EXPECT_EQ(extra, 0u);
    EXPECT_EQ(map.leafCount(), ref.getNumLeafNodes());  // pruned as octomap prunes
    EXPECT_EQ(map.occupiedVoxels().size(), static_cast<std::size_t>(std::count_if(ref.begin_leafs(), ref.end_leafs(),
                                                                                  [&](const octomap::OcTreeNode& n)
                                                                                  { return ref.isNodeOccupied(n); })));
  }
}

// Points beyond max_range: free space to max_range, no endpoint. octomap's plain insertPointCloud casts to the
// clipped point itself, insertCloud to the centre of its voxel (and marks that voxel free too): nearly the same
// free cells, never an occupied one, nothing known beyond max_range + one voxel.
TEST(OccupancyInsert, ClippedRaysClearFreeSpaceLikeOctomap)
{
  sp::OccupancyMapConfig config;
  config.max_range = 2.0;
  config.cloud_decimation = 1;
  config.edge_jump_rel = 0.0;
  sp::OccupancyMap map(config);
  octomap::OcTree ref(config.resolution);
  setModel(ref, config);
  std::mt19937 rng(11);
  const Eigen::Isometry3d T = kPoses[1];
  const std::vector<float> cloud = randomCloud(rng, 2.3f, 4.0f);
  map.insertCloud(view(cloud), T);
  ref.insertPointCloud(toMap(cloud, T), origin(T), config.max_range, false, false);
  EXPECT_TRUE(map.occupiedVoxels().empty());
  const octomap::OcTree mine = binaryOf(map);
  const double res = config.resolution;
  const octomap::point3d o = origin(T);
  std::size_t ref_free = 0, ref_free_in_mine = 0, mine_free = 0, mine_free_in_ref = 0, too_far = 0;
  for (auto it = ref.begin_leafs(), end = ref.end_leafs(); it != end; ++it)
    forEachVoxel(it, res,
                 [&](const octomap::point3d& c)
                 {
                   ++ref_free;
                   const double p = map.occupancy(Eigen::Vector3d(c.x(), c.y(), c.z()));
                   if (p >= 0.0 && p < 0.5) ++ref_free_in_mine;
                 });
  for (auto it = mine.begin_leafs(), end = mine.end_leafs(); it != end; ++it)
    forEachVoxel(it, res,
                 [&](const octomap::point3d& c)
                 {
                   EXPECT_FALSE(mine.isNodeOccupied(*it));
                   ++mine_free;
                   if (ref.search(c) != nullptr) ++mine_free_in_ref;
                   if ((c - o).norm() > config.max_range + std::sqrt(3.0) * res) ++too_far;
                 });
  EXPECT_GT(ref_free, 10000u);
  EXPECT_GT(ref_free_in_mine, 0.85 * ref_free);   // ~91 % with these sparse rays
  EXPECT_GT(mine_free_in_ref, 0.85 * mine_free);  // ~89 %
  EXPECT_EQ(too_far, 0u);
}

// A flying pixel between a near and a far surface (its neighbours 0.5 m before and behind it) would be a voxel in
// the air: left out, while both surfaces, their edge columns included where the jump is below the threshold, are in.
TEST(OccupancyInsert, DepthEdgePointsAreLeftOut)
{
  const int w = 40, h = 30;
  std::vector<float> cloud(4 * w * h);
  const float fx = 50.0f;
  auto set = [&](int u, int v, float z)
  {
    float* p = &cloud[4 * (v * w + u)];
    p[0] = (u - w / 2) * z / fx;
    p[1] = (v - h / 2) * z / fx;
    p[2] = z;
  };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) set(u, v, u < w / 2 ? 2.0f : 3.0f);
  set(w / 2, h / 2, 2.5f);  // flying: between the two, neighbours 0.5 m away on both sides
  const Eigen::Vector3d flying(0.0, 0.0, 2.5);
  for (const double jump : {0.0, 0.05})
  {
    sp::OccupancyMapConfig config;
    config.cloud_decimation = 1;
    config.edge_jump_rel = jump;
    sp::OccupancyMap map(config);
    map.insertCloud(sp::CloudView::packedXyz(cloud.data(), w, h), Eigen::Isometry3d::Identity());
    SCOPED_TRACE(jump);
    EXPECT_EQ(map.occupancy(flying) > 0.5, jump == 0.0);
    EXPECT_GT(map.occupancy(Eigen::Vector3d(-0.3, 0.0, 2.0)), 0.5);  // the near surface
    EXPECT_GT(map.occupancy(Eigen::Vector3d(0.3, 0.0, 3.0)), 0.5);   // the far one
  }
}
