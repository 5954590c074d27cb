/// \file
/// \brief rviz views of the enclosure map built from the core objects: the enclosure boxes with their sightings,
/// the occupied voxels (octomap_server's occupied_cells_vis_array and octomap_point_cloud_centers) coloured by
/// height, and the inspection path as a line. Pure functions: no publishing, no state.
#pragma once

#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/occupancy_map.h"

#include <substation_perception/CuboidArray.h>

#include <nav_msgs/Path.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/ColorRGBA.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include <vector>

namespace substation_perception
{
/// \brief Blue (h = 0, low) -> cyan -> green -> yellow -> red (h = 1, high), as octomap_server's height colours;
/// h is clamped to [0, 1].
std_msgs::ColorRGBA heightColor(double h);

/// \brief The enclosure markers (makeCuboidMarkers, namespaces "enclosure*"): boxes opaque and one voxel larger
/// than the enclosure (its own occupied voxels reach up to half a voxel outside it and would hide it), labels
/// "class #id (Nx sightings)" raised above the box (map z is up).
visualization_msgs::MarkerArrayPtr makeEnclosureMarkers(const CuboidArray& enclosures,
                                                        const core::EnclosureRegistry& registry, double resolution);

/// \brief A box whose voxels the marker view leaves out: map -> box transform and half extents.
struct HiddenBox
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  Eigen::Isometry3d box_from_map;
  Eigen::Vector3d half;
};
using HiddenBoxes = std::vector<HiddenBox, Eigen::aligned_allocator<HiddenBox>>;

/// \brief The confirmed enclosures (finite dimensions), grown by one voxel on every side: their voxels and the
/// surface voxels next to them would hide the enclosure boxes drawn by makeEnclosureMarkers.
HiddenBoxes enclosureBoxesToHide(const core::EnclosureRegistry& registry, double resolution);

/// \brief One CUBE_LIST per tree depth 0..tree_depth (ns "occupied_cells", id the depth, cube edge
/// resolution * 2^(tree_depth - depth)), as octomap_server: ADD when it has voxels, else DELETE. Voxels whose
/// centre lies inside a hidden box are left out; colours by height over all voxels' z range (blue lowest).
visualization_msgs::MarkerArrayPtr makeVoxelMarkers(const std::vector<core::OccupiedVoxel>& voxels, int tree_depth,
                                                    double resolution, const HiddenBoxes& hidden,
                                                    const std_msgs::Header& header);

/// \brief The centres of all occupied voxels as an unorganized x/y/z cloud (nothing hidden).
sensor_msgs::PointCloud2Ptr makeVoxelCloud(const std::vector<core::OccupiedVoxel>& voxels,
                                           const std_msgs::Header& header);

/// \brief The path as a magenta LINE_STRIP (ns "inspection_path"; no class colour is magenta), 2 cm wide.
visualization_msgs::MarkerPtr makePathMarker(const nav_msgs::Path& path);

}  // namespace substation_perception
