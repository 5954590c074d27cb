#include "substation_perception/ros/chain/chain_params.h"

#include "substation_perception/common/config_error.h"

#include <initializer_list>
#include <string>

namespace substation_perception
{
namespace
{
/// A core field and the parameter that sets it, where their names differ.
struct Rename
{
  const char* field;
  const char* param;
};

/// The config, or a ConfigError naming the parameter the user set (the core names its field: `~upright_tolerance: 60`
/// was refused as "upright_tolerance_deg: ...", a parameter that does not exist).
template <class Config>
const Config& validated(const Config& config, const ros::NodeHandle& pnh, std::initializer_list<Rename> renames = {})
{
  std::string problem = config.validate();
  if (problem.empty()) return config;
  for (const Rename& r : renames)
  {
    const std::string field = std::string(r.field) + ":";
    if (problem.compare(0, field.size(), field) == 0)
    {
      problem = std::string(r.param) + ":" + problem.substr(field.size());
      break;
    }
  }
  throw core::ConfigError(pnh.getNamespace(), problem);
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
  return validated(c, pnh, {{"depth_gap_m", "depth_gap"}, {"max_depth_spread_m", "max_depth_spread"}});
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
  return validated(c, pnh, {{"mask_erode_px", "erode_px"}});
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
  return validated(c, pnh,
                   {{"partial_tolerance_rel", "partial_tolerance"},
                    {"symmetry_tolerance_rel", "symmetry_tolerance"},
                    {"upright_tolerance_deg", "upright_tolerance"},
                    {"up_sigma_deg", "up_sigma"},
                    {"plane_offset_sigma_rel", "plane_offset_sigma"}});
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
