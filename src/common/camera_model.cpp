#include "substation_perception/common/camera_model.h"

#include <cmath>

namespace substation_perception
{
namespace core
{
std::string CameraIntrinsics::validate() const
{
  if (width <= 0 || height <= 0) return "image width and height must be positive";
  if (!std::isfinite(fx) || fx <= 0.0) return "focal length fx (K[0]) must be positive";
  if (!std::isfinite(fy) || fy <= 0.0) return "focal length fy (K[4]) must be positive";
  if (!std::isfinite(cx) || !std::isfinite(cy)) return "principal point (K[2], K[5]) must be finite";
  return std::string();
}

}  // namespace core
}  // namespace substation_perception
