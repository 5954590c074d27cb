#include "substation_perception/ros/sim/sim_messages.h"

#include "substation_perception/common/cloud_view.h"

#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

#include <boost/make_shared.hpp>

#include <cmath>

namespace substation_perception
{
sensor_msgs::PointCloud2Ptr makeOrganizedCloud(const std_msgs::Header& header, int width, int height)
{
  sensor_msgs::PointCloud2Ptr cloud = boost::make_shared<sensor_msgs::PointCloud2>();
  cloud->header = header;
  cloud->width = static_cast<uint32_t>(width);
  cloud->height = static_cast<uint32_t>(height);
  cloud->is_bigendian = false;
  cloud->is_dense = false;
  cloud->point_step = 16;
  cloud->row_step = cloud->point_step * cloud->width;
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int i = 0; i < 4; ++i)
  {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = static_cast<uint32_t>(4 * i);
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    cloud->fields.push_back(f);
  }
  cloud->data.resize(static_cast<std::size_t>(cloud->row_step) * cloud->height);
  return cloud;
}

sensor_msgs::ImagePtr makeRgbImage(const std_msgs::Header& header, int width, int height)
{
  sensor_msgs::ImagePtr image = boost::make_shared<sensor_msgs::Image>();
  image->header = header;
  image->width = static_cast<uint32_t>(width);
  image->height = static_cast<uint32_t>(height);
  image->encoding = sensor_msgs::image_encodings::RGB8;
  image->step = static_cast<uint32_t>(3 * width);
  image->data.resize(static_cast<std::size_t>(image->step) * image->height);
  return image;
}

sensor_msgs::ImagePtr makeDepthImage(const sensor_msgs::PointCloud2& cloud)
{
  sensor_msgs::ImagePtr image = boost::make_shared<sensor_msgs::Image>();
  image->header = cloud.header;
  image->width = cloud.width;
  image->height = cloud.height;
  image->encoding = sensor_msgs::image_encodings::TYPE_16UC1;
  image->step = 2 * cloud.width;
  image->data.assign(static_cast<std::size_t>(image->step) * image->height, 0);
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  for (std::size_t i = 0; i < n; ++i)
  {
    float z;
    std::memcpy(&z, cloud.data.data() + 16 * i + 8, sizeof(z));
    const std::uint16_t mm = core::toMillimetres(z);  // 0 (no return) beyond what 16 bits hold
    std::memcpy(image->data.data() + 2 * i, &mm, sizeof(mm));
  }
  return image;
}

void initLabelImage(const std_msgs::Header& header, int width, int height, sensor_msgs::Image* image)
{
  image->header = header;
  image->width = static_cast<uint32_t>(width);
  image->height = static_cast<uint32_t>(height);
  image->encoding = sensor_msgs::image_encodings::MONO16;
  image->is_bigendian = false;
  image->step = static_cast<uint32_t>(2 * width);
  image->data.resize(static_cast<std::size_t>(image->step) * image->height);
}

sensor_msgs::CameraInfoPtr makeCameraInfo(const core::CameraIntrinsics& k, const std_msgs::Header& header)
{
  sensor_msgs::CameraInfoPtr info = boost::make_shared<sensor_msgs::CameraInfo>();
  info->header = header;
  info->width = static_cast<uint32_t>(k.width);
  info->height = static_cast<uint32_t>(k.height);
  info->distortion_model = "plumb_bob";
  info->D.assign(5, 0.0);
  info->K = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
  info->R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  info->P = {k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return info;
}

ObjectDistance toGroundTruthDistanceMsg(const core::EquipmentTruth& t)
{
  ObjectDistance o;
  o.id = t.detection.id;
  o.class_name = t.detection.class_name;
  o.score = 1.0f;
  o.position.x = t.centroid.x();
  o.position.y = t.centroid.y();
  o.position.z = t.centroid.z();
  o.distance = static_cast<float>(t.distance);
  o.n_points = static_cast<uint32_t>(t.visible_pixels);
  o.method = "ground_truth";
  o.status = "ok";
  o.valid = t.distance > 0.0;
  return o;
}

geometry_msgs::TransformStamped makeOpticalTransform(const std::string& body_frame, const std::string& optical_frame,
                                                     const ros::Time& stamp)
{
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = body_frame;
  t.child_frame_id = optical_frame;
  t.transform.rotation.x = -0.5;
  t.transform.rotation.y = 0.5;
  t.transform.rotation.z = -0.5;
  t.transform.rotation.w = 0.5;
  return t;
}

std::vector<geometry_msgs::TransformStamped> makeBodyTransforms(const Eigen::Isometry3d& T_map_optical,
                                                                double floor_height, const ros::Time& stamp,
                                                                const std::string& map_frame,
                                                                const std::string& base_frame,
                                                                const std::string& body_frame)
{
  Eigen::Isometry3d T_body_optical = Eigen::Isometry3d::Identity();
  T_body_optical.linear() = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5).toRotationMatrix();
  const Eigen::Isometry3d T_map_body = T_map_optical * T_body_optical.inverse();
  const Eigen::Vector3d forward = T_map_body.linear().col(0);
  const double yaw = std::atan2(forward.y(), forward.x());
  Eigen::Isometry3d T_map_base = Eigen::Isometry3d::Identity();
  T_map_base.translation() = Eigen::Vector3d(T_map_body.translation().x(), T_map_body.translation().y(), floor_height);
  T_map_base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();

  geometry_msgs::TransformStamped base = tf2::eigenToTransform(T_map_base);
  base.header.stamp = stamp;
  base.header.frame_id = map_frame;
  base.child_frame_id = base_frame;
  geometry_msgs::TransformStamped body = tf2::eigenToTransform(T_map_base.inverse() * T_map_body);
  body.header.stamp = stamp;
  body.header.frame_id = base_frame;
  body.child_frame_id = body_frame;
  return {base, body};
}

visualization_msgs::MarkerArrayPtr makeGroundTruthMarkers(const CuboidArray& gt)
{
  visualization_msgs::MarkerArrayPtr markers = boost::make_shared<visualization_msgs::MarkerArray>();
  visualization_msgs::Marker clear;
  clear.action = visualization_msgs::Marker::DELETEALL;
  markers->markers.push_back(clear);
  for (const Cuboid& c : gt.cuboids)
  {
    visualization_msgs::Marker m;
    m.header = gt.header;
    m.ns = "ground_truth";
    m.id = c.id;
    m.type = visualization_msgs::Marker::CUBE;
    m.pose = c.pose.pose;
    m.scale = c.dimensions;
    m.color.r = 0.1f;
    m.color.g = 0.9f;
    m.color.b = 0.2f;
    m.color.a = 0.35f;
    markers->markers.push_back(m);
    m.ns = "ground_truth_labels";
    m.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    m.text = c.class_name + " " + std::to_string(c.id);
    m.pose.position.z += c.dimensions.z / 2.0 + 0.15;
    m.scale.x = m.scale.y = 0.0;
    m.scale.z = 0.12;
    m.color.r = m.color.g = m.color.b = m.color.a = 1.0f;
    markers->markers.push_back(m);
  }
  return markers;
}

}  // namespace substation_perception
