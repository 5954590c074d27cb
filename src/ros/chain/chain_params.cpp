#include "substation_perception/ros/chain/chain_params.h"

#include "substation_perception/common/config_error.h"

#include <string>

namespace substation_perception
{
namespace
{
template <class Config>
const Config& validated(const Config& config, const ros::NodeHandle& pnh)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw core::ConfigError(pnh.getNamespace(), problem);
  return config;
}
}  // namespace

core::MaskCropConfig readMaskCropConfig(const ros::NodeHandle& pnh)
{
  core::MaskCropConfig c;
  pnh.param("erode_px", c.erode_px, c.erode_px);
  pnh.param("min_points", c.min_points, c.min_points);
  pnh.param("depth_gating", c.depth_gating, c.depth_gating);
  pnh.param("depth_gap", c.depth_gap_m, c.depth_gap_m);
  pnh.param("depth_gap_rel", c.depth_gap_rel, c.depth_gap_rel);
  pnh.param("max_depth_spread", c.max_depth_spread_m, c.max_depth_spread_m);
  return validated(c, pnh);
}

core::FrameCropOptions readFrameCropOptions(const ros::NodeHandle& pnh)
{
  core::FrameCropOptions o;
  pnh.param("use_detection_roi", o.use_detection_roi, o.use_detection_roi);
  pnh.param("gate_by_catalog", o.gate_by_catalog, o.gate_by_catalog);
  return o;
}

core::PlaneSegmentationConfig readPlaneSegmentationConfig(const ros::NodeHandle& pnh)
{
  core::PlaneSegmentationConfig c;
  pnh.param("distance_threshold", c.distance_threshold, c.distance_threshold);
  pnh.param("threshold_grows_with_range", c.threshold_grows_with_range, c.threshold_grows_with_range);
  pnh.param("max_iterations", c.max_iterations, c.max_iterations);
  pnh.param("max_planes", c.max_planes, c.max_planes);
  pnh.param("min_inliers", c.min_inliers, c.min_inliers);
  pnh.param("orthogonality_tolerance_deg", c.orthogonality_tolerance_deg, c.orthogonality_tolerance_deg);
  pnh.param("noise_along_ray", c.noise_along_ray, c.noise_along_ray);
  pnh.param("final_inverse_depth_refit", c.final_inverse_depth_refit, c.final_inverse_depth_refit);
  pnh.param("upright_surface", c.upright_surface, c.upright_surface);
  int seed = static_cast<int>(c.seed);
  pnh.param("seed", seed, seed);
  c.seed = static_cast<std::uint64_t>(seed);
  return validated(c, pnh);
}

core::AxisSearchConfig readAxisSearchConfig(const ros::NodeHandle& pnh)
{
  core::AxisSearchConfig c;
  pnh.param("refine_edges", c.refine_edges, c.refine_edges);
  pnh.param("edge_band_px", c.edge_band_px, c.edge_band_px);
  pnh.param("erode_px", c.mask_erode_px, c.mask_erode_px);
  return validated(c, pnh);
}

core::CuboidPoseConfig readCuboidPoseConfig(const ros::NodeHandle& pnh)
{
  core::CuboidPoseConfig c;
  pnh.param("partial_tolerance", c.partial_tolerance_rel, c.partial_tolerance_rel);
  pnh.param("symmetry_tolerance", c.symmetry_tolerance_rel, c.symmetry_tolerance_rel);
  pnh.param("upright", c.upright, c.upright);
  pnh.param("upright_tolerance", c.upright_tolerance_deg, c.upright_tolerance_deg);
  pnh.param("up_sigma", c.up_sigma_deg, c.up_sigma_deg);
  pnh.param("edge_sigma_px", c.edge_sigma_px, c.edge_sigma_px);
  pnh.param("plane_offset_sigma", c.plane_offset_sigma_rel, c.plane_offset_sigma_rel);
  return validated(c, pnh);
}

core::Catalog readCatalog(const ros::NodeHandle& pnh, bool required)
{
  std::string path;
  pnh.param<std::string>("catalog_file", path, "");
  if (path.empty())
  {
    if (required) throw core::ConfigError(pnh.resolveName("catalog_file"), "parameter is required (catalog YAML)");
    return core::Catalog();
  }
  return core::Catalog::load(path);
}

}  // namespace substation_perception
