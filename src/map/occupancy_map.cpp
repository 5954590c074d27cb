// The OctoMap wrapper. A frame: endpoints merged per voxel, one ray each, cells deduplicated in a dense stamp grid
// around the camera, all keys sorted in tree order and applied in one pruning descent (as updateNode would).
#include "substation_perception/map/occupancy_map.h"

#include "substation_perception/common/config_error.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

namespace substation_perception
{
namespace core
{
std::string OccupancyMapConfig::validate() const
{
  if (!(resolution >= 0.001 && resolution <= 10.0)) return "resolution: must be in [0.001, 10] m";
  if (!std::isfinite(max_range)) return "sensor_model/max_range: must be finite (<= 0: no limit)";
  if (!(hit > 0.5 && hit < 1.0)) return "sensor_model/hit: must be in (0.5, 1)";
  if (!(miss > 0.0 && miss < 0.5)) return "sensor_model/miss: must be in (0, 0.5)";
  if (!(min > 0.0 && min < 0.5)) return "sensor_model/min: must be in (0, 0.5)";
  if (!(max > 0.5 && max < 1.0)) return "sensor_model/max: must be in (0.5, 1)";
  if (!(min <= miss && hit <= max)) return "sensor_model: need min <= miss and hit <= max";
  if (cloud_decimation < 1) return "cloud_decimation: must be >= 1";
  if (!(edge_jump_rel >= 0.0 && edge_jump_rel < 10.0)) return "edge_jump_rel: must be in [0, 10) (0: off)";
  return std::string();
}

namespace
{
/// The 16 bits of each key interleaved, x lowest: bits 3l..3l+2 are the child index at tree level l (as
/// octomap's computeChildIdx), so ascending codes list the leaves in the tree's depth-first order.
inline std::uint64_t spreadBits(std::uint64_t v)
{
  v &= 0xffff;
  v = (v | (v << 16)) & 0x0000ff0000ffULL;
  v = (v | (v << 8)) & 0x00f00f00f00fULL;
  v = (v | (v << 4)) & 0x0c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x249249249249ULL;
  return v;
}
inline std::uint64_t morton(const octomap::OcTreeKey& k)
{
  return spreadBits(k[0]) | (spreadBits(k[1]) << 1) | (spreadBits(k[2]) << 2);
}

/// LSD radix sort of v on the bits below its common prefix (a frame spans ~200 voxels a side: ~3 passes),
/// several times faster here than std::sort. tmp is scratch.
void radixSort(std::vector<std::uint64_t>& v, std::vector<std::uint64_t>& tmp)
{
  if (v.size() < 2) return;
  std::uint64_t diff = 0;
  for (const std::uint64_t x : v) diff |= x ^ v[0];
  int bits = 0;
  while (bits < 64 && (diff >> bits) != 0) ++bits;
  tmp.resize(v.size());
  constexpr int kRadix = 11;
  std::vector<std::size_t> count(std::size_t(1) << kRadix);
  for (int shift = 0; shift < bits; shift += kRadix)
  {
    std::fill(count.begin(), count.end(), 0);
    for (const std::uint64_t x : v) ++count[(x >> shift) & ((1u << kRadix) - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count)
    {
      const std::size_t n = c;
      c = sum;
      sum += n;
    }
    for (const std::uint64_t x : v) tmp[count[(x >> shift) & ((1u << kRadix) - 1)]++] = x;
    v.swap(tmp);
  }
}

/// octomap's OcTree with a batched update: the frame's distinct keys, sorted by morton code, applied in one
/// depth-first descent that shares the common paths, instead of one root-to-leaf updateNode per key. Per key it does
/// what updateNode(key, occupied, lazy_eval = false) does (OccupancyOcTreeBase::updateNode / updateNodeRecurs in
/// 1.9): a pruned leaf already clamped in the update's direction is left alone, otherwise expanded; missing
/// children are created; the leaf's log-odds are updated and clamped; on the way up each touched inner node is
/// pruned when its children are equal leaves, else set to its children's maximum. tree_size / size_changed are
/// kept by createNodeChild / expandNode / pruneNode. Change detection (off here) is not supported.
class Tree : public octomap::OcTree
{
public:
  explicit Tree(double resolution) : octomap::OcTree(resolution) {}

  /// entries: (morton << 1) | occupied, sorted, each key once.
  void applySorted(const std::vector<std::uint64_t>& entries)
  {
    if (entries.empty()) return;
    hit_ = prob_hit_log;
    miss_ = prob_miss_log;
    bool created = false;
    if (root == nullptr)
    {
      root = new octomap::OcTreeNode();
      ++tree_size;
      created = true;
    }
    apply(root, created, 0, entries.data(), entries.data() + entries.size());
  }

private:
  void apply(octomap::OcTreeNode* node, bool just_created, unsigned depth, const std::uint64_t* b,
             const std::uint64_t* e)
  {
    if (depth == tree_depth)  // a leaf: exactly one entry (the keys are distinct)
    {
      float v = node->getLogOdds() + ((*b & 1) ? hit_ : miss_);
      if (v < clamping_thres_min)
        v = clamping_thres_min;
      else if (v > clamping_thres_max)
        v = clamping_thres_max;
      node->setLogOdds(v);
      return;
    }
    if (!just_created && !nodeHasChildren(node))
    {
      // A pruned leaf: updateNode's early abort leaves it when every update is in its clamped direction.
      const float lo = node->getLogOdds();
      const bool at_max = lo >= clamping_thres_max, at_min = lo <= clamping_thres_min;
      if (at_max || at_min)
      {
        const std::uint64_t* p = b;
        while (p < e && ((*p & 1) != 0) == at_max) ++p;
        if (p == e) return;
      }
      expandNode(node);
    }
    const unsigned shift = 3 * (tree_depth - 1 - depth) + 1;
    for (const std::uint64_t* p = b; p < e;)
    {
      const unsigned c = static_cast<unsigned>(*p >> shift) & 7u;
      const std::uint64_t* q = p + 1;
      if (e - p > 16)  // the run of child c: binary search in long ranges
        q = std::partition_point(q, e, [&](std::uint64_t x) { return (static_cast<unsigned>(x >> shift) & 7u) == c; });
      else
        while (q < e && (static_cast<unsigned>(*q >> shift) & 7u) == c) ++q;
      bool created = false;
      if (!nodeChildExists(node, c))
      {
        createNodeChild(node, c);
        created = true;
      }
      apply(getNodeChild(node, c), created, depth + 1, p, q);
      p = q;
    }
    if (!pruneNode(node)) node->updateOccupancyChildren();
  }

  float hit_ = 0.0f, miss_ = 0.0f;
};
}  // namespace

namespace
{
/// Dense stamp grid, a cube of +-half voxels around the camera's voxel: grid[i] == 2 * stamp marks a free cell of
/// this frame, 2 * stamp + 1 an endpoint; older values are stale. uint8 stamps (1..127) keep it at ~9 MB at
/// 5 cm / 5 m; it is zeroed when the stamp wraps.
struct StampGrid
{
  std::vector<std::uint8_t> grid;
  int half = 0, side = 0;
  unsigned stamp = 0;
};
}  // namespace

struct OccupancyMap::Impl
{
  explicit Impl(double resolution) : tree(resolution) {}
  Tree tree;
  // Scratch reused from frame to frame (no allocation per point once warm).
  StampGrid stamps;
  std::vector<octomap::OcTreeKey> endpoints, clipped, ray_ends;
  std::vector<std::uint64_t> entries, sort_tmp;
  // Fallback without max_range (unbounded rays): hash sets as octomap's computeUpdate.
  octomap::KeySet endpoint_set, free_set;
  octomap::KeyRay ray;
};

namespace
{
void applySensorModel(octomap::OcTree& tree, const OccupancyMapConfig& c)
{
  tree.setProbHit(c.hit);
  tree.setProbMiss(c.miss);
  tree.setClampingThresMin(c.min);
  tree.setClampingThresMax(c.max);
}

/// computeRayKeys (octomap 1.9, Amanatides & Woo) with the same arithmetic, so the same cells, but each cell is
/// handed to visit(key, grid index) instead of a KeyRay: origin's cell included, end's cell excluded. The step is
/// branch-free with the state in registers (measured ~5 % faster than the same loop with computeRayKeys' arrays).
template <class Visit>
void castRay(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& key_origin,
             const octomap::point3d& end, const octomap::OcTreeKey& key_end, long index_origin, long index_end,
             const long stride[3], Visit&& visit)
{
  if (key_origin == key_end) return;
  visit(key_origin, index_origin);
  octomap::point3d direction = end - origin;
  const float length = static_cast<float>(direction.norm());
  direction /= length;
  int step[3];
  double t_max[3], t_delta[3];
  const double resolution = tree.getResolution();
  for (unsigned i = 0; i < 3; ++i)
  {
    step[i] = direction(i) > 0.0f ? 1 : (direction(i) < 0.0f ? -1 : 0);
    if (step[i] != 0)
    {
      double border = tree.keyToCoord(key_origin[i]);
      border += static_cast<float>(step[i] * resolution * 0.5);
      t_max[i] = (border - origin(i)) / direction(i);
      t_delta[i] = resolution / std::fabs(direction(i));
    }
    else
    {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  double tx = t_max[0], ty = t_max[1], tz = t_max[2];
  const double dx = t_delta[0], dy = t_delta[1], dz = t_delta[2];
  const long ix = step[0] * stride[0], iy = step[1] * stride[1], iz = step[2] * stride[2];
  int kx = key_origin[0], ky = key_origin[1], kz = key_origin[2];
  long index = index_origin;
  const double len = length;
  for (;;)
  {
    // as computeRayKeys: x if tx < ty and tx < tz, else y if ty < tz, else z
    const bool lxy = tx < ty, lxz = tx < tz, lyz = ty < tz;
    const bool bx = lxy && lxz, by = !lxy && lyz, bz = !bx && !by;
    tx += bx ? dx : 0.0;
    ty += by ? dy : 0.0;
    tz += bz ? dz : 0.0;
    kx += bx ? step[0] : 0;
    ky += by ? step[1] : 0;
    kz += bz ? step[2] : 0;
    index += bx ? ix : (by ? iy : iz);
    if (index == index_end) return;                    // the end's cell (the grid index is unique)
    if (std::min(std::min(tx, ty), tz) > len) return;  // discretisation error: end cell missed
    octomap::OcTreeKey k(static_cast<octomap::key_type>(kx), static_cast<octomap::key_type>(ky),
                         static_cast<octomap::key_type>(kz));
    visit(k, index);
  }
}
/// True when a 4-neighbour of (u, v) holds a depth more than jump_rel * z away: the pixel sits on a depth edge, where
/// a camera's flying pixels (depths between the two surfaces) are; inserted, they become voxels in the air.
inline bool onDepthEdge(const CloudView& cloud, int u, int v, float z, float jump_rel)
{
  const float jump = jump_rel * z;
  const int nu[4] = {u - 1, u + 1, u, u}, nv[4] = {v, v, v - 1, v + 1};
  for (int k = 0; k < 4; ++k)
  {
    if (nu[k] < 0 || nu[k] >= cloud.width || nv[k] < 0 || nv[k] >= cloud.height) continue;
    const float zn = cloud.zAt(nu[k], nv[k]);
    if (std::abs(zn - z) > jump) return true;  // false for NaN: a neighbour without a return says nothing
  }
  return false;
}

/// The endpoint keys of every cloud_decimation-th point of every cloud_decimation-th row with finite coordinates,
/// in map, but for points on a depth edge (edge_jump_rel > 0). A point beyond max_range (> 0) is clipped to it: its
/// ray clears free space, its clipped end voxel included, but marks no endpoint (as octomap's insertPointCloud
/// does); its key goes to clipped. Returns the number of finite points.
int endpointKeys(const octomap::OcTree& tree, const CloudView& cloud, const Eigen::Matrix3f& r,
                 const Eigen::Vector3f& t, float max_range, int step, float edge_jump_rel,
                 std::vector<octomap::OcTreeKey>* endpoints, std::vector<octomap::OcTreeKey>* clipped)
{
  int valid_points = 0;
  for (int v = 0; v < cloud.height; v += step)
  {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(v) * cloud.row_step;
    for (int u = 0; u < cloud.width; u += step)
    {
      const std::uint8_t* p = row + static_cast<std::size_t>(u) * cloud.point_step;
      Eigen::Vector3f cam;
      if (cloud.isDepthImage())
        cam = cloud.unproject(u, v, cloud.depthFromBytes(p));
      else
      {
        float xyz[3];
        std::memcpy(&xyz[0], p + cloud.x_offset, 4);
        std::memcpy(&xyz[1], p + cloud.y_offset, 4);
        std::memcpy(&xyz[2], p + cloud.z_offset, 4);
        cam = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
      }
      // Not finite, or z <= 0: realsense2_camera's ordered clouds mark "no return" as 0, 0, 0, which would
      // otherwise be a hit at the camera.
      if (!std::isfinite(cam.x()) || !std::isfinite(cam.y()) || !std::isfinite(cam.z()) || !(cam.z() > 0.0f)) continue;
      ++valid_points;
      if (edge_jump_rel > 0.0f && onDepthEdge(cloud, u, v, cam.z(), edge_jump_rel)) continue;
      const float range = cam.norm();
      Eigen::Vector3f m;
      bool clip = false;
      if (max_range > 0.0f && range > max_range)
      {
        m = r * (cam * (max_range / range)) + t;
        clip = true;
      }
      else
        m = r * cam + t;
      octomap::OcTreeKey key;
      if (!tree.coordToKeyChecked(octomap::point3d(m.x(), m.y(), m.z()), key)) continue;
      (clip ? clipped : endpoints)->push_back(key);
    }
  }
  return valid_points;
}

/// Readies the grid for a frame at +-half voxels: resized (and zeroed) when half changed, a new stamp, the grid
/// zeroed when the stamp wraps.
void beginFrame(StampGrid* g, int half)
{
  if (half != g->half)
  {
    g->half = half;
    g->side = 2 * half + 1;
    g->grid.assign(static_cast<std::size_t>(g->side) * g->side * g->side, 0);
    g->stamp = 0;
  }
  if (++g->stamp > 127)
  {
    std::fill(g->grid.begin(), g->grid.end(), 0);
    g->stamp = 1;
  }
}

/// A key's index in the stamp grid centred on the camera's voxel.
struct GridIndex
{
  GridIndex(const octomap::OcTreeKey& origin, int half_side, int side)
    : origin_key(origin), half(half_side), stride{static_cast<long>(side) * side, side, 1}
  {
  }
  /// False (i untouched) for a key outside the grid: cannot happen within max_range.
  bool operator()(const octomap::OcTreeKey& k, long& i) const
  {
    long d[3];
    for (int a = 0; a < 3; ++a)
    {
      d[a] = static_cast<long>(k[a]) - origin_key[a];
      if (d[a] < -(half - 3) || d[a] > half - 3) return false;
    }
    i = (d[0] + half) * stride[0] + (d[1] + half) * stride[1] + (d[2] + half);
    return true;
  }
  octomap::OcTreeKey origin_key;
  int half;
  long stride[3];
};

/// The frame's distinct endpoint voxels (occupied entries) and then its distinct clipped ends that are no endpoint
/// (free entries), marked in the grid and listed in ray_ends: the ends of the frame's rays.
void markRayEnds(const std::vector<octomap::OcTreeKey>& endpoints, const std::vector<octomap::OcTreeKey>& clipped,
                 const GridIndex& index, std::uint8_t* grid, std::uint8_t free_mark, std::uint8_t end_mark,
                 std::vector<octomap::OcTreeKey>* ray_ends, std::vector<std::uint64_t>* entries)
{
  long i = 0;
  for (const octomap::OcTreeKey& k : endpoints)
    if (index(k, i) && grid[i] != end_mark)
    {
      grid[i] = end_mark;
      ray_ends->push_back(k);
      entries->push_back((morton(k) << 1) | 1u);
    }
  for (const octomap::OcTreeKey& k : clipped)
    if (index(k, i) && grid[i] != end_mark && grid[i] != free_mark)
    {
      grid[i] = free_mark;
      ray_ends->push_back(k);
      entries->push_back(morton(k) << 1);
    }
}

/// One ray from the origin to the centre of each ray end: every cell it passes that is not marked yet this
/// frame becomes a free entry.
void castFreeRays(const octomap::OcTree& tree, const octomap::point3d& origin, const octomap::OcTreeKey& origin_key,
                  const std::vector<octomap::OcTreeKey>& ray_ends, const GridIndex& index, std::uint8_t* grid,
                  std::uint8_t free_mark, std::uint8_t end_mark, std::vector<std::uint64_t>* free_entries)
{
  std::vector<std::uint64_t>& entries = *free_entries;
  long origin_index = 0;
  index(origin_key, origin_index);
  const auto visit = [&](const octomap::OcTreeKey& k, long j)
  {
    if (grid[j] == free_mark || grid[j] == end_mark) return;
    grid[j] = free_mark;
    entries.push_back(morton(k) << 1);
  };
  for (const octomap::OcTreeKey& k : ray_ends)
  {
    const octomap::point3d end = tree.keyToCoord(k);
    octomap::OcTreeKey key_end;
    long end_index = 0;
    if (!tree.coordToKeyChecked(end, key_end) || !index(key_end, end_index)) continue;
    castRay(tree, origin, origin_key, end, key_end, origin_index, end_index, index.stride, visit);
  }
}

/// Without a range limit: unbounded rays and hash sets, as octomap's computeUpdate. Free entries first, then the
/// occupied ones; returns the number of distinct endpoints.
int unboundedUpdate(const octomap::OcTree& tree, const octomap::point3d& origin,
                    const std::vector<octomap::OcTreeKey>& endpoints, octomap::KeySet* endpoint_set,
                    octomap::KeySet* free_set, octomap::KeyRay* ray, std::vector<std::uint64_t>* entries)
{
  endpoint_set->clear();
  free_set->clear();
  endpoint_set->insert(endpoints.begin(), endpoints.end());
  for (const octomap::OcTreeKey& k : *endpoint_set)
    if (tree.computeRayKeys(origin, tree.keyToCoord(k), *ray)) free_set->insert(ray->begin(), ray->end());
  for (const octomap::OcTreeKey& k : *free_set)
    if (endpoint_set->find(k) == endpoint_set->end()) entries->push_back(morton(k) << 1);
  for (const octomap::OcTreeKey& k : *endpoint_set) entries->push_back((morton(k) << 1) | 1u);
  return static_cast<int>(endpoint_set->size());
}
}  // namespace

OccupancyMap::OccupancyMap(const OccupancyMapConfig& config) : config_(config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("occupancy_map", problem);
  impl_.reset(new Impl(config.resolution));
  applySensorModel(impl_->tree, config_);
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

InsertStats OccupancyMap::insertCloud(const CloudView& cloud, const Eigen::Isometry3d& T_map_cam)
{
  const auto t0 = std::chrono::steady_clock::now();
  InsertStats stats;
  Impl& im = *impl_;
  Tree& tree = im.tree;
  if (!cloud.validate().empty() || !T_map_cam.matrix().allFinite()) return stats;
  const Eigen::Matrix3f r = T_map_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_map_cam.translation().cast<float>();
  const octomap::point3d origin(t.x(), t.y(), t.z());
  octomap::OcTreeKey origin_key;
  if (!tree.coordToKeyChecked(origin, origin_key)) return stats;
  const float max_range = config_.max_range > 0.0 ? static_cast<float>(config_.max_range) : 0.0f;

  // 1. Endpoint keys, and the ends of rays clipped to max_range.
  im.endpoints.clear();
  im.clipped.clear();
  stats.valid_points = endpointKeys(tree, cloud, r, t, max_range, config_.cloud_decimation,
                                    static_cast<float>(config_.edge_jump_rel), &im.endpoints, &im.clipped);

  // 2. Distinct endpoint voxels (occupied), distinct clipped ends and the cells of the rays to them (free, unless
  //    an endpoint: a voxel that is some ray's endpoint stays occupied when another ray passes through it). One
  //    ray per distinct voxel, to the voxel's centre.
  std::vector<std::uint64_t>& entries = im.entries;
  entries.clear();
  im.ray_ends.clear();
  if (max_range > 0.0f)
  {
    const int half = static_cast<int>(std::ceil(max_range / tree.getResolution())) + 4;
    beginFrame(&im.stamps, half);
    const std::uint8_t free_mark = static_cast<std::uint8_t>(2 * im.stamps.stamp), end_mark = free_mark + 1;
    std::uint8_t* grid = im.stamps.grid.data();
    const GridIndex index(origin_key, half, im.stamps.side);
    markRayEnds(im.endpoints, im.clipped, index, grid, free_mark, end_mark, &im.ray_ends, &entries);
    stats.endpoints = static_cast<int>(im.ray_ends.size());
    castFreeRays(tree, origin, origin_key, im.ray_ends, index, grid, free_mark, end_mark, &entries);
  }
  else  // no range limit: unbounded rays, hash sets
    stats.endpoints = unboundedUpdate(tree, origin, im.endpoints, &im.endpoint_set, &im.free_set, &im.ray, &entries);

  // 3. Apply: all keys sorted in tree order, one shared descent (see Tree).
  radixSort(entries, im.sort_tmp);
  tree.applySorted(entries);
  stats.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

int OccupancyMap::insertBox(const Eigen::Isometry3d& T_map_box, const Eigen::Vector3d& dimensions)
{
  octomap::OcTree& tree = impl_->tree;
  if (!T_map_box.matrix().allFinite() || !dimensions.allFinite() || dimensions.minCoeff() <= 0.0) return 0;
  const Eigen::Vector3d half = 0.5 * dimensions;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3d corner((c & 1) ? half.x() : -half.x(), (c & 2) ? half.y() : -half.y(),
                                 (c & 4) ? half.z() : -half.z());
    const Eigen::Vector3d m = T_map_box * corner;
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
  }
  octomap::OcTreeKey klo, khi;
  if (!tree.coordToKeyChecked(octomap::point3d(lo.x(), lo.y(), lo.z()), klo) ||
      !tree.coordToKeyChecked(octomap::point3d(hi.x(), hi.y(), hi.z()), khi))
    return 0;
  const Eigen::Isometry3d box_from_map = T_map_box.inverse();
  const float occupied = tree.getClampingThresMaxLog();
  int n = 0;
  octomap::OcTreeKey k;
  for (unsigned x = klo[0]; x <= khi[0]; ++x)
    for (unsigned y = klo[1]; y <= khi[1]; ++y)
      for (unsigned z = klo[2]; z <= khi[2]; ++z)
      {
        k[0] = static_cast<octomap::key_type>(x);
        k[1] = static_cast<octomap::key_type>(y);
        k[2] = static_cast<octomap::key_type>(z);
        const octomap::point3d c = tree.keyToCoord(k);
        const Eigen::Vector3d q = box_from_map * Eigen::Vector3d(c.x(), c.y(), c.z());
        if (std::abs(q.x()) > half.x() || std::abs(q.y()) > half.y() || std::abs(q.z()) > half.z()) continue;
        tree.setNodeValue(k, occupied, true);
        ++n;
      }
  tree.updateInnerOccupancy();
  return n;
}

int OccupancyMap::clearBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max)
{
  // The occupied voxels inside become free, as octomap_server's clear_bbx does. Not deleteNode(): octomap
  // 1.9's deleteNode frees a node whose last child went while its child array is still allocated (an assert
  // in Debian's build). A pruned occupied leaf reaching outside the box is cleared voxel by voxel.
  octomap::OcTree& tree = impl_->tree;
  struct Leaf
  {
    double size;
    octomap::point3d centre;
  };
  std::vector<Leaf> leaves;
  for (auto it = tree.begin_leafs_bbx(octomap::point3d(min.x(), min.y(), min.z()),
                                      octomap::point3d(max.x(), max.y(), max.z())),
            end = tree.end_leafs_bbx();
       it != end; ++it)
    if (tree.isNodeOccupied(*it)) leaves.push_back(Leaf{it.getSize(), it.getCoordinate()});
  const double res = tree.getResolution();
  const float free_value = tree.getClampingThresMinLog();
  int n = 0;
  for (const Leaf& l : leaves)
  {
    const double h = 0.5 * l.size;
    const int cells = std::max(1, static_cast<int>(std::lround(l.size / res)));
    for (int i = 0; i < cells; ++i)
      for (int j = 0; j < cells; ++j)
        for (int k = 0; k < cells; ++k)
        {
          const octomap::point3d c(l.centre.x() - h + (i + 0.5) * res, l.centre.y() - h + (j + 0.5) * res,
                                   l.centre.z() - h + (k + 0.5) * res);
          if (c.x() < min.x() || c.y() < min.y() || c.z() < min.z() || c.x() > max.x() || c.y() > max.y() ||
              c.z() > max.z())
            continue;
          octomap::OcTreeKey key;
          if (!tree.coordToKeyChecked(c, key)) continue;
          tree.setNodeValue(key, free_value, true);
          ++n;
        }
  }
  tree.updateInnerOccupancy();
  return n;
}

void OccupancyMap::clear()
{
  impl_->tree.clear();
}

std::vector<OccupiedVoxel> OccupancyMap::occupiedVoxels() const
{
  std::vector<OccupiedVoxel> out;
  const octomap::OcTree& tree = impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
  {
    if (!tree.isNodeOccupied(*it)) continue;
    OccupiedVoxel v;
    v.centre = Eigen::Vector3f(it.getX(), it.getY(), it.getZ());
    v.size = static_cast<float>(it.getSize());
    v.depth = static_cast<int>(it.getDepth());
    out.push_back(v);
  }
  return out;
}

std::size_t OccupancyMap::leafCount() const
{
  return impl_->tree.getNumLeafNodes();
}
std::size_t OccupancyMap::memoryBytes() const
{
  return impl_->tree.memoryUsage();
}
int OccupancyMap::treeDepth() const
{
  return static_cast<int>(impl_->tree.getTreeDepth());
}
double OccupancyMap::resolution() const
{
  return impl_->tree.getResolution();
}

double OccupancyMap::occupancy(const Eigen::Vector3d& p) const
{
  const octomap::OcTreeNode* n = impl_->tree.search(p.x(), p.y(), p.z());
  return n == nullptr ? -1.0 : n->getOccupancy();
}

std::string OccupancyMap::toBinary() const
{
  std::ostringstream s(std::ios::binary);
  // writeBinary prunes and binarises a copy's worth of state; the const version writes as is.
  impl_->tree.writeBinaryConst(s);
  return s.str();
}

std::string OccupancyMap::toBinaryData() const
{
  std::ostringstream s(std::ios::binary);
  impl_->tree.writeBinaryData(s);
  return s.str();
}

namespace
{
/// OctoMap's readBinaryNode recurses once for each child coded "has children" (both of its two bits set), with no
/// bound on the depth and no check of the stream's end: a corrupt or crafted .bt overflowed the stack (found by
/// scripts/fuzz, fuzz_map_files). The codes are walked here first, in the order it reads them (each node's two
/// bytes, then its inner children depth first), with an explicit stack: at most the tree's 16 levels, within the
/// bytes.
void checkNodeStream(const std::string& bytes, std::size_t pos)
{
  constexpr int kTreeDepth = 16;
  std::vector<int> pending = {0};  // depths of the nodes whose codes come next, the next one last
  while (!pending.empty())
  {
    const int depth = pending.back();
    pending.pop_back();
    if (pos + 2 > bytes.size()) throw ConfigError("octree", "corrupt .bt data: the node stream ends early");
    const unsigned codes = static_cast<unsigned char>(bytes[pos]) | static_cast<unsigned char>(bytes[pos + 1]) << 8;
    pos += 2;
    for (int i = 7; i >= 0; --i)  // pushed last to first: child 0 is read first
    {
      if (((codes >> (2 * i)) & 3u) != 3u) continue;
      if (depth + 1 >= kTreeDepth) throw ConfigError("octree", "corrupt .bt data: nodes below the tree's 16 levels");
      pending.push_back(depth + 1);
    }
  }
}
}  // namespace

OccupancyMap OccupancyMap::fromBinary(const std::string& bytes, const OccupancyMapConfig& config)
{
  OccupancyMap out(config);
  std::istringstream s(bytes, std::ios::binary);
  std::string line;
  std::getline(s, line);
  if (line.compare(0, 28, "# Octomap OcTree binary file") != 0) throw ConfigError("octree", "not an OctoMap .bt file");
  // The header is parsed here, keyword by keyword as OctoMap's readHeader does, and the nodes are then read by
  // readBinaryData from exactly the position checkNodeStream walked from: OctoMap's own readBinary parses the header
  // again, and a header the two parsers read differently (a vertical tab, a repeated "size") let it recurse on bytes
  // that were never checked (fuzz_map_files).
  double res = -1.0;
  long long size = -1;
  std::string id, token;
  bool data = false;
  while (!data && s >> token)
  {
    if (token == "id")
      s >> id;
    else if (token == "size")
      s >> size;
    else if (token == "res")
      s >> res;
    else
    {
      data = token == "data";
      std::getline(s, line);  // the rest of a comment, an unknown keyword's line, or the line "data" ends
    }
  }
  if (!data || !s.good() || res <= 0.0 || size < 0) throw ConfigError("octree", "truncated or corrupt .bt header");
  if (id != "OcTree") throw ConfigError("octree", "tree type '" + id + "' is not OcTree");
  if (std::abs(res - config.resolution) > 1e-9)
  {
    std::ostringstream m;
    m << "resolution " << res << " m differs from the configured " << config.resolution << " m";
    throw ConfigError("octree", m.str());
  }
  octomap::OcTree& tree = out.impl_->tree;
  if (size > 0)
  {
    checkNodeStream(bytes, static_cast<std::size_t>(s.tellg()));
    tree.readBinaryData(s);
    if (!s || static_cast<long long>(tree.size()) != size)
      throw ConfigError("octree", "corrupt .bt data: " + std::to_string(tree.size()) + " nodes, the header says " +
                                      std::to_string(size));
  }
  applySensorModel(tree, config);  // the file's sensor model is not kept; the config's wins
  return out;
}

}  // namespace core
}  // namespace substation_perception
