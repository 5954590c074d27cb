/// \file
/// \brief The OctoMap of the substation behind a small interface (octomap stays out of this header): camera clouds
/// inserted with ray casting bounded by max_range, the enclosures stamped as occupied volumes, .bt I/O.
#pragma once

#include "substation_perception/common/cloud_view.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief octomap_server's parameters (resolution, sensor_model/*) plus how a frame is reduced before ray casting.
struct OccupancyMapConfig
{
  double resolution = 0.05;  ///< voxel size (m)
  double max_range = 5.0;  ///< sensor_model/max_range: farther points clear free space up to here only; <= 0: no limit
  double hit = 0.7;        ///< sensor_model/hit probability
  double miss = 0.4;       ///< sensor_model/miss
  double min = 0.12;       ///< sensor_model/min clamping
  double max = 0.97;       ///< sensor_model/max clamping
  /// Read every n-th pixel in u and v (1 = all). The endpoints are then merged per voxel, so a frame costs one
  /// ray per occupied voxel rather than one per pixel; 1 costs ~1.4x the time of 2 (doc/enclosure_map.md).
  int cloud_decimation = 2;
  /// A point whose 4-neighbour differs in depth by more than edge_jump_rel * its depth is on a depth edge, where
  /// cameras put flying pixels (depths between the two surfaces, voxels in the air): not inserted. 0: off.
  /// 0.05 (25 cm at 5 m) stays above the stereo noise of neighbours up to max_range (doc/enclosure_map.md).
  double edge_jump_rel = 0.05;

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
};

/// \brief An occupied leaf (centre and edge length), with its depth in the tree.
struct OccupiedVoxel
{
  Eigen::Vector3f centre;
  float size = 0.0f;
  int depth = 0;
};

/// \brief Statistics of one insertCloud call.
struct InsertStats
{
  int valid_points = 0;  ///< finite points read (after decimation)
  int endpoints = 0;     ///< distinct endpoint voxels ray-cast
  double milliseconds = 0.0;
};

/// \brief The occupancy octree. Not thread-safe: the nodelet guards it with its mutex.
class OccupancyMap
{
public:
  /// \brief Throws ConfigError when the config is invalid.
  explicit OccupancyMap(const OccupancyMapConfig& config = OccupancyMapConfig());
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  /// \brief Inserts an organized cloud (camera frame) seen from T_map_cam: free space along each ray to its
  /// endpoint voxel (or to max_range), the endpoint occupied. Non-finite points are skipped.
  InsertStats insertCloud(const CloudView& cloud, const Eigen::Isometry3d& T_map_cam);
  /// \brief Marks every voxel whose centre lies inside the box as occupied (clamped at max).
  int insertBox(const Eigen::Isometry3d& T_map_box, const Eigen::Vector3d& dimensions);
  /// \brief Marks the occupied voxels inside the axis-aligned box free (octomap_server's clear_bbx); returns how many.
  int clearBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max);
  void clear();

  std::vector<OccupiedVoxel> occupiedVoxels() const;
  std::size_t leafCount() const;
  std::size_t memoryBytes() const;
  int treeDepth() const;
  double resolution() const;
  /// \brief Occupancy probability at a point; negative when unknown.
  double occupancy(const Eigen::Vector3d& point) const;
  const OccupancyMapConfig& config() const { return config_; }

  /// \brief The tree as an octomap binary (.bt) stream.
  std::string toBinary() const;
  /// \brief The tree's binary node data without the file header (octomap_msgs/Octomap `data`, binary: true).
  std::string toBinaryData() const;
  /// \brief Reads a .bt stream into a new map with this config; throws ConfigError (corrupt, other resolution).
  static OccupancyMap fromBinary(const std::string& bytes, const OccupancyMapConfig& config);

private:
  struct Impl;
  OccupancyMapConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace core
}  // namespace substation_perception
