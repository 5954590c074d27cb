/// \file
/// \brief SimulatedCamera's messages, laid out as an RGB-D driver's: the organized x/y/z/rgb cloud, the RGB image
/// and MONO16 label image (allocated for the renderer to fill in place), the camera info, the equipment's true
/// distances, the ground-truth markers and the tf of the camera body.
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/sim/equipment.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/ObjectDistance.h>

#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace substation_perception
{
/// \brief An organized width x height cloud of FLOAT32 x, y, z, rgb (16 bytes a point, little endian, not
/// dense), its data allocated and zeroed.
sensor_msgs::PointCloud2Ptr makeOrganizedCloud(const std_msgs::Header& header, int width, int height);

/// \brief An RGB8 image, its data allocated.
sensor_msgs::ImagePtr makeRgbImage(const std_msgs::Header& header, int width, int height);

/// \brief The 16UC1 depth image (millimetres, 0 = no return) of a 16-byte x, y, z, rgb cloud from
/// makeOrganizedCloud, with its header: what realsense2_camera publishes as aligned depth.
sensor_msgs::ImagePtr makeDepthImage(const sensor_msgs::PointCloud2& cloud);

/// \brief Makes *image a MONO16 label image (little endian), its data allocated and zeroed.
void initLabelImage(const std_msgs::Header& header, int width, int height, sensor_msgs::Image* image);

/// \brief The pinhole camera info of the intrinsics (plumb_bob, no distortion, R identity).
sensor_msgs::CameraInfoPtr makeCameraInfo(const core::CameraIntrinsics& intrinsics, const std_msgs::Header& header);

/// \brief The true distance of an equipment object (method "ground_truth", status "ok", valid when seen).
ObjectDistance toGroundTruthDistanceMsg(const core::EquipmentTruth& truth);

/// \brief camera_link (x forward, y left, z up) -> the optical frame (x right, y down, z forward), REP-103.
geometry_msgs::TransformStamped makeOpticalTransform(const std::string& body_frame, const std::string& optical_frame,
                                                     const ros::Time& stamp);

/// \brief map -> base (on the floor under the camera body, yaw only) and base -> body (height, pitch, roll), for
/// the optical frame at T_map_optical.
std::vector<geometry_msgs::TransformStamped> makeBodyTransforms(const Eigen::Isometry3d& T_map_optical,
                                                                double floor_height, const ros::Time& stamp,
                                                                const std::string& map_frame,
                                                                const std::string& base_frame,
                                                                const std::string& body_frame);

/// \brief DELETEALL, then per cuboid a translucent green CUBE (ns ground_truth) and a white label "class id" above
/// it (ns ground_truth_labels), both with the cuboid's id.
visualization_msgs::MarkerArrayPtr makeGroundTruthMarkers(const CuboidArray& ground_truth);

}  // namespace substation_perception
