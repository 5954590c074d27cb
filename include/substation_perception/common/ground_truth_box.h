/// \file
/// \brief Ground truth of one enclosure in a frame: what the simulator renders and a scene folder's gt.yaml holds.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Ground truth of one catalog enclosure in a frame.
struct GroundTruthBox
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  std::uint16_t instance_id = 0;
  std::string class_name;
  Eigen::Vector3d dimensions;
  Eigen::Isometry3d T_map_box;
  Eigen::Isometry3d T_cam_box;
  int visible_pixels = 0;                                   ///< label pixels of this instance in the frame
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;  ///< bounding box of those pixels
  bool cut_by_border = false;                               ///< some of its projection falls outside the image
};

}  // namespace core
}  // namespace substation_perception
