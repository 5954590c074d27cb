/// \file
/// \brief Reads pinhole intrinsics from a camera_info YAML file.
#pragma once

#include "substation_perception/common/camera_model.h"

#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Accepts both the ROS calibration format (image_width, image_height, camera_matrix.data) and
/// the scene-folder format (width, height, K). Throws ConfigError naming the file and field; a zero
/// focal length is rejected here, not at the first frame.
CameraIntrinsics loadCameraInfoFile(const std::string& path);

/// \brief The same, from YAML text (where names the source in errors).
CameraIntrinsics parseCameraInfo(const std::string& yaml_text, const std::string& where = "camera_info");

}  // namespace core
}  // namespace substation_perception
