// The OctoMap wrapper. A frame's endpoints are merged per voxel before ray casting (one ray per occupied voxel,
// not per pixel); free and occupied keys are then collected as octomap's computeUpdate does and applied once.
#include "substation_perception/core/occupancy_map.h"

#include "substation_perception/core/config_error.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>
#include <unordered_set>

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
  return std::string();
}

struct OccupancyMap::Impl
{
  explicit Impl(double resolution) : tree(resolution) {}
  octomap::OcTree tree;
  // Scratch reused from frame to frame (no allocation per point once warm).
  octomap::KeySet endpoints, free_cells;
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
  octomap::OcTree& tree = impl_->tree;
  if (!cloud.validate().empty() || !T_map_cam.matrix().allFinite()) return stats;
  const Eigen::Matrix3f r = T_map_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_map_cam.translation().cast<float>();
  const octomap::point3d origin(t.x(), t.y(), t.z());
  octomap::OcTreeKey origin_key;
  if (!tree.coordToKeyChecked(origin, origin_key)) return stats;
  const float max_range = config_.max_range > 0.0 ? static_cast<float>(config_.max_range) : 0.0f;

  // 1. Endpoints, merged per voxel. A point beyond max_range is clipped to it: its ray clears free space but
  //    marks no endpoint (as octomap's insertPointCloud does); clipped ends are kept as a separate set.
  octomap::KeySet& endpoints = impl_->endpoints;
  octomap::KeySet clipped;
  endpoints.clear();
  const int step = config_.cloud_decimation;
  for (int v = 0; v < cloud.height; v += step)
  {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(v) * cloud.row_step;
    for (int u = 0; u < cloud.width; u += step)
    {
      const std::uint8_t* p = row + static_cast<std::size_t>(u) * cloud.point_step;
      float xyz[3];
      std::memcpy(&xyz[0], p + cloud.x_offset, 4);
      std::memcpy(&xyz[1], p + cloud.y_offset, 4);
      std::memcpy(&xyz[2], p + cloud.z_offset, 4);
      if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) continue;
      ++stats.valid_points;
      const Eigen::Vector3f cam(xyz[0], xyz[1], xyz[2]);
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
      (clip ? clipped : endpoints).insert(key);
    }
  }
  stats.endpoints = static_cast<int>(endpoints.size() + clipped.size());

  // 2. Free cells along the rays from the camera to each endpoint voxel centre (the endpoint voxel excluded).
  octomap::KeySet& free_cells = impl_->free_cells;
  free_cells.clear();
  const auto cast = [&](const octomap::OcTreeKey& k, bool include_end)
  {
    const octomap::point3d end = tree.keyToCoord(k);
    if (tree.computeRayKeys(origin, end, impl_->ray)) free_cells.insert(impl_->ray.begin(), impl_->ray.end());
    if (include_end) free_cells.insert(k);
  };
  for (const octomap::OcTreeKey& k : endpoints) cast(k, false);
  for (const octomap::OcTreeKey& k : clipped) cast(k, true);

  // 3. Apply: a voxel that is some ray's endpoint is occupied even when another ray passes through it.
  for (const octomap::OcTreeKey& k : free_cells)
    if (endpoints.find(k) == endpoints.end()) tree.updateNode(k, false, true);
  for (const octomap::OcTreeKey& k : endpoints) tree.updateNode(k, true, true);
  tree.updateInnerOccupancy();  // lazy updates above: inner nodes once per frame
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

OccupancyMap OccupancyMap::fromBinary(const std::string& bytes, const OccupancyMapConfig& config)
{
  OccupancyMap out(config);
  std::istringstream s(bytes, std::ios::binary);
  std::string line;
  std::getline(s, line);
  if (line.compare(0, 28, "# Octomap OcTree binary file") != 0) throw ConfigError("octree", "not an OctoMap .bt file");
  // Parse the header ourselves to compare the resolution before reading any node.
  double res = -1.0;
  std::string id;
  while (s.good())
  {
    std::getline(s, line);
    std::istringstream ls(line);
    std::string token;
    ls >> token;
    if (token == "id")
      ls >> id;
    else if (token == "res")
      ls >> res;
    else if (token == "data")
      break;
  }
  if (!s.good() || res <= 0.0) throw ConfigError("octree", "truncated or corrupt .bt header");
  if (id != "OcTree") throw ConfigError("octree", "tree type '" + id + "' is not OcTree");
  if (std::abs(res - config.resolution) > 1e-9)
  {
    std::ostringstream m;
    m << "resolution " << res << " m differs from the configured " << config.resolution << " m";
    throw ConfigError("octree", m.str());
  }
  std::istringstream whole(bytes, std::ios::binary);
  if (!out.impl_->tree.readBinary(whole)) throw ConfigError("octree", "corrupt .bt data");
  applySensorModel(out.impl_->tree, config);  // readBinary keeps the tree's own model; the config's wins
  return out;
}

}  // namespace core
}  // namespace substation_perception
