#include "substation_perception/ros/segment/depth_segmenter_params.h"

#include "substation_perception/common/config_error.h"

#include <string>
#include <vector>

namespace substation_perception
{
namespace
{
template <class T, std::size_t N>
void readArray(const ros::NodeHandle& pnh, const std::string& name, T (&out)[N])
{
  std::vector<T> values;
  if (!pnh.getParam(name, values)) return;
  if (values.size() != N)
    throw core::ConfigError(pnh.resolveName(name),
                            "needs " + std::to_string(N) + " values, has " + std::to_string(values.size()));
  for (std::size_t i = 0; i < N; ++i) out[i] = values[i];
}
}  // namespace

core::DepthSegmenterConfig readDepthSegmenterConfig(const ros::NodeHandle& pnh)
{
  core::DepthSegmenterConfig c;
  pnh.param("cell_px", c.cell_px, c.cell_px);
  readArray(pnh, "normal_radius_cells", c.normal_radius_cells);
  readArray(pnh, "normal_radius_ranges", c.normal_radius_ranges_m);
  pnh.param("depth_jump_rel", c.depth_jump_rel, c.depth_jump_rel);
  pnh.param("max_normal_angle_deg", c.max_normal_angle_deg, c.max_normal_angle_deg);
  pnh.param("plane_distance", c.plane_distance_m, c.plane_distance_m);
  pnh.param("plane_distance_per_m2", c.plane_distance_per_m2, c.plane_distance_per_m2);
  pnh.param("min_face_cells", c.min_face_cells, c.min_face_cells);
  pnh.param("max_range", c.max_range_m, c.max_range_m);
  pnh.param("max_rms_ratio", c.max_rms_ratio, c.max_rms_ratio);
  pnh.param("background_margin", c.background_margin, c.background_margin);
  pnh.param("horizontal_tolerance_deg", c.horizontal_tolerance_deg, c.horizontal_tolerance_deg);
  pnh.param("orthogonal_tolerance_deg", c.orthogonal_tolerance_deg, c.orthogonal_tolerance_deg);
  pnh.param("class_tolerance", c.class_tolerance, c.class_tolerance);
  pnh.param("min_face_coverage", c.min_face_coverage, c.min_face_coverage);
  pnh.param("side_slack_cells", c.side_slack_cells, c.side_slack_cells);
  pnh.param("outline_noise_sigmas", c.outline_noise_sigmas, c.outline_noise_sigmas);
  pnh.param("colour_edge_grey", c.colour_edge_grey, c.colour_edge_grey);
  pnh.param("colour_edge_fill", c.colour_edge_fill, c.colour_edge_fill);
  pnh.param("publish_unknown", c.publish_unknown, c.publish_unknown);
  pnh.param("min_unknown_pixels", c.min_unknown_pixels, c.min_unknown_pixels);
  pnh.param("min_instance_pixels", c.min_instance_pixels, c.min_instance_pixels);
  pnh.param("rim_growth_px", c.rim_growth_px, c.rim_growth_px);
  pnh.param("min_outline_cells", c.min_outline_cells, c.min_outline_cells);
  const std::string problem = c.validate();
  if (!problem.empty()) throw core::ConfigError(pnh.getNamespace(), problem);
  return c;
}

}  // namespace substation_perception
