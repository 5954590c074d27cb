/// \file
/// \brief The DepthSegmenter's first half (private to segment/depth/): the cloud read on a coarse grid, normals from
/// the mean 3-D gradient over a window, and planar regions grown from seeds under a depth-noise tolerance.
#pragma once

#include "substation_perception/common/cloud_view.h"
#include "substation_perception/segment/depth_segmenter.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief One grid cell per cell_px x cell_px block of the cloud: the mean of its points on the nearest surface.
struct DepthGrid
{
  int width = 0, height = 0, cell_px = 2;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> valid;
  std::vector<Eigen::Vector3f> normals;   ///< unit, facing the camera; zero where there is none
  std::vector<std::uint8_t> colour_edge;  ///< with colour: 1 where the grey changes across the cell (empty without)
  int valid_cells = 0;
  double focal_px = 0.0;  ///< estimated from the points (x/z steps by cell_px / f along a row); 0 if unknown

  int size() const { return width * height; }
  bool hasNormal(int i) const { return normals[static_cast<std::size_t>(i)].squaredNorm() > 0.5f; }
};

/// \brief A planar region of the grid and its plane (total least squares over its cells).
struct PlanarRegion
{
  std::vector<int> cells;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< facing the camera
  Eigen::Vector3d axis_long = Eigen::Vector3d::UnitX(), axis_short = Eigen::Vector3d::UnitY();
  double rms = 0.0;         ///< residual to the plane (m)
  double mean_range = 0.0;  ///< mean z (m)
  bool curved = false;      ///< a facet of a curved surface (meets a region of its size at an oblique angle)
};

/// \brief Grid, gradients and normals; reuses its buffers from frame to frame.
class PlanarRegionFinder
{
public:
  explicit PlanarRegionFinder(const DepthSegmenterConfig& config) : config_(config) {}

  /// \brief Reads the cloud onto the grid and computes the normals. False when nothing is valid.
  bool buildGrid(const CloudView& cloud, const CloudColour& colour = CloudColour());
  /// \brief Regions of at least min_face_cells cells; region_of[cell] = index or -1.
  void growRegions(std::vector<PlanarRegion>& regions, std::vector<int>& region_of);
  /// \brief Adds unassigned cells next to a region that lie on its plane (restores the rims the normal window
  /// blurred), up to `steps` cells out.
  void extendToPlanes(std::vector<PlanarRegion>& regions, std::vector<int>& region_of, int steps);

  /// \brief Total least squares plane of the region's cells (after extendToPlanes added some).
  void fitPlane(PlanarRegion& region) const;

  const DepthGrid& grid() const { return grid_; }
  double planeTolerance(double range) const
  {
    return config_.plane_distance_m + config_.plane_distance_per_m2 * range * range;
  }
  bool depthContinuous(int a, int b) const
  {
    const float za = grid_.points[static_cast<std::size_t>(a)].z(), zb = grid_.points[static_cast<std::size_t>(b)].z();
    return std::abs(za - zb) < config_.depth_jump_rel * std::min(za, zb);
  }

private:
  void computeNormals();
  void computeColourEdges(bool has_colour);

  DepthSegmenterConfig config_;
  DepthGrid grid_;
  cv::Mat du_, dv_, sum_du_[3], sum_dv_[3];  ///< gradients (x, y, z, weight) and their window sums, three radii
  std::vector<int> queue_, visited_by_, frontier_, next_frontier_;
  std::vector<double> focal_samples_;
  std::vector<float> grey_;
};

}  // namespace core
}  // namespace substation_perception
