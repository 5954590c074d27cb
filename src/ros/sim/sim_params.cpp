#include "substation_perception/ros/sim/sim_params.h"

#include "substation_perception/common/config_error.h"

#include <string>

namespace substation_perception
{
core::DepthNoiseModel readDepthNoiseModel(const ros::NodeHandle& pnh)
{
  core::DepthNoiseModel noise;
  pnh.param("noise/enabled", noise.enabled, noise.enabled);
  pnh.param("noise/baseline", noise.baseline_m, noise.baseline_m);
  pnh.param("noise/disparity_sigma_px", noise.disparity_sigma_px, noise.disparity_sigma_px);
  pnh.param("noise/min_range", noise.min_range_m, noise.min_range_m);
  pnh.param("noise/max_range", noise.max_range_m, noise.max_range_m);
  pnh.param("noise/max_incidence_deg", noise.max_incidence_deg, noise.max_incidence_deg);
  pnh.param("noise/dropout_probability", noise.dropout_probability, noise.dropout_probability);
  pnh.param("noise/flying_pixel_probability", noise.flying_pixel_probability, noise.flying_pixel_probability);
  pnh.param("noise/edge_jump", noise.edge_jump_m, noise.edge_jump_m);
  return noise;
}

core::SegmentationDegradation readSegmentationDegradation(const ros::NodeHandle& pnh)
{
  core::SegmentationDegradation d;
  pnh.param("segmentation/erode_px", d.erode_px, 0);
  pnh.param("segmentation/dilate_px", d.dilate_px, 0);
  pnh.param("segmentation/shift_u_px", d.shift_u_px, 0);
  pnh.param("segmentation/shift_v_px", d.shift_v_px, 0);
  pnh.param("segmentation/drop_probability", d.drop_probability, 0.0);
  pnh.param("segmentation/false_positives", d.false_positives, 0);
  const std::string problem = d.validate();
  if (!problem.empty()) throw core::ConfigError("~segmentation", problem);
  return d;
}

}  // namespace substation_perception
