#include "substation_perception/ros/common/conversions.h"

#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

namespace substation_perception
{
namespace
{
std::string findFloatField(const sensor_msgs::PointCloud2& msg, const std::string& name, int* offset)
{
  for (const auto& f : msg.fields)
  {
    if (f.name != name) continue;
    if (f.datatype != sensor_msgs::PointField::FLOAT32) return "field '" + name + "' is not FLOAT32";
    *offset = static_cast<int>(f.offset);
    return std::string();
  }
  return "field '" + name + "' missing";
}
}  // namespace

std::string makeCloudView(const sensor_msgs::PointCloud2& msg, core::CloudView* view)
{
  if (msg.height <= 1) return "cloud is not organized (height " + std::to_string(msg.height) + ")";
  if (msg.is_bigendian) return "big-endian clouds are not supported";
  core::CloudView v;
  for (const char* name : {"x", "y", "z"})
  {
    int offset = 0;
    const std::string problem = findFloatField(msg, name, &offset);
    if (!problem.empty()) return problem;
    (name[0] == 'x' ? v.x_offset : name[0] == 'y' ? v.y_offset : v.z_offset) = offset;
  }
  v.data = msg.data.data();
  v.width = static_cast<int>(msg.width);
  v.height = static_cast<int>(msg.height);
  v.point_step = static_cast<int>(msg.point_step);
  v.row_step = static_cast<int>(msg.row_step);
  if (msg.data.size() < static_cast<std::size_t>(msg.row_step) * msg.height)
    return "data is shorter than row_step * height";
  const std::string problem = v.validate();
  if (!problem.empty()) return problem;
  *view = v;
  return std::string();
}

std::string makeDepthView(const sensor_msgs::Image& msg, const sensor_msgs::CameraInfo& info, core::CloudView* view)
{
  namespace enc = sensor_msgs::image_encodings;
  core::CloudView::Encoding encoding;
  if (msg.encoding == enc::TYPE_16UC1 || msg.encoding == enc::MONO16)
    encoding = core::CloudView::Encoding::depth_u16;
  else if (msg.encoding == enc::TYPE_32FC1)
    encoding = core::CloudView::Encoding::depth_f32;
  else
    return "depth encoding '" + msg.encoding + "' is not 16UC1 (mm) or 32FC1 (m)";
  if (msg.is_bigendian) return "big-endian depth images are not supported";
  if (info.K[0] <= 0.0 || info.K[4] <= 0.0) return "camera_info K has no focal length (fx, fy must be > 0)";
  // camera_info of a binned or cropped stream still describes the full sensor: K applies to width x height only.
  if (info.width != 0 && (info.width != msg.width || info.height != msg.height))
    return "camera_info is " + std::to_string(info.width) + "x" + std::to_string(info.height) + ", the depth image " +
           std::to_string(msg.width) + "x" + std::to_string(msg.height);
  if (msg.data.size() < static_cast<std::size_t>(msg.step) * msg.height) return "data is shorter than step * height";
  const core::CloudView v = core::CloudView::depthImage(
      msg.data.data(), static_cast<int>(msg.width), static_cast<int>(msg.height), static_cast<int>(msg.step), encoding,
      static_cast<float>(info.K[0]), static_cast<float>(info.K[4]), static_cast<float>(info.K[2]),
      static_cast<float>(info.K[5]));
  const std::string problem = v.validate();
  if (!problem.empty()) return problem;
  *view = v;
  return std::string();
}

std::string makeLabelView(const sensor_msgs::Image& msg, core::LabelView* view)
{
  core::LabelView v;
  if (msg.encoding == sensor_msgs::image_encodings::MONO8 || msg.encoding == sensor_msgs::image_encodings::TYPE_8UC1)
    v.bytes_per_pixel = 1;
  else if (msg.encoding == sensor_msgs::image_encodings::MONO16 ||
           msg.encoding == sensor_msgs::image_encodings::TYPE_16UC1)
    v.bytes_per_pixel = 2;
  else
    return "label encoding '" + msg.encoding + "' is not mono8 or mono16";
  if (v.bytes_per_pixel == 2 && msg.is_bigendian) return "big-endian mono16 labels are not supported";
  v.data = msg.data.data();
  v.width = static_cast<int>(msg.width);
  v.height = static_cast<int>(msg.height);
  v.step = static_cast<int>(msg.step);
  if (msg.data.size() < static_cast<std::size_t>(msg.step) * msg.height)
    return "label data is shorter than step * height";
  const std::string problem = v.validate();
  if (!problem.empty()) return problem;
  *view = v;
  return std::string();
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& pose)
{
  return tf2::toMsg(pose);
}

Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose)
{
  Eigen::Isometry3d out;
  tf2::fromMsg(pose, out);
  return out;
}

Cuboid toCuboidMsg(const core::GroundTruthBox& box, bool camera_frame)
{
  Cuboid msg;
  msg.id = box.instance_id;
  msg.class_name = box.class_name;
  msg.score = 1.0f;
  msg.pose.pose = toPoseMsg(camera_frame ? box.T_cam_box : box.T_map_box);
  msg.dimensions.x = box.dimensions.x();
  msg.dimensions.y = box.dimensions.y();
  msg.dimensions.z = box.dimensions.z();
  msg.dimensions_known = true;
  msg.partial = box.cut_by_border;
  msg.n_points = static_cast<uint32_t>(box.visible_pixels);
  return msg;
}

Detection toDetectionMsg(const core::Detection2D& d)
{
  Detection msg;
  msg.id = d.id;
  msg.class_name = d.class_name;
  msg.score = d.score;
  msg.roi.x_offset = static_cast<uint32_t>(d.roi_x);
  msg.roi.y_offset = static_cast<uint32_t>(d.roi_y);
  msg.roi.width = static_cast<uint32_t>(d.roi_width);
  msg.roi.height = static_cast<uint32_t>(d.roi_height);
  return msg;
}

}  // namespace substation_perception
