// SimulatedCamera's messages: the cloud / image / label layouts a driver would publish, the camera info matrices,
// the camera body tf (base on the floor under the camera, yaw only, composing back to the optical pose), the
// optical rotation of REP-103, ground-truth markers and distances.
#include "substation_perception/ros/sim/sim_messages.h"

#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

#include <gtest/gtest.h>

#include <cmath>

namespace sp = substation_perception;

namespace
{
std_msgs::Header cameraHeader()
{
  std_msgs::Header h;
  h.frame_id = "camera_color_optical_frame";
  h.stamp = ros::Time(3.0);
  return h;
}
}  // namespace

TEST(SimMessages, CloudImageAndLabelsHaveTheDriversLayout)
{
  const sensor_msgs::PointCloud2Ptr cloud = sp::makeOrganizedCloud(cameraHeader(), 64, 48);
  EXPECT_EQ(cloud->width, 64u);
  EXPECT_EQ(cloud->height, 48u);
  EXPECT_EQ(cloud->point_step, 16u);
  EXPECT_EQ(cloud->row_step, 64u * 16u);
  EXPECT_FALSE(cloud->is_dense);
  EXPECT_FALSE(cloud->is_bigendian);
  EXPECT_EQ(cloud->data.size(), 64u * 48u * 16u);
  ASSERT_EQ(cloud->fields.size(), 4u);
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (std::size_t i = 0; i < 4; ++i)
  {
    EXPECT_EQ(cloud->fields[i].name, names[i]);
    EXPECT_EQ(cloud->fields[i].offset, 4 * i);
    EXPECT_EQ(cloud->fields[i].datatype, sensor_msgs::PointField::FLOAT32);
    EXPECT_EQ(cloud->fields[i].count, 1u);
  }
  const sensor_msgs::ImagePtr rgb = sp::makeRgbImage(cameraHeader(), 64, 48);
  EXPECT_EQ(rgb->encoding, sensor_msgs::image_encodings::RGB8);
  EXPECT_EQ(rgb->step, 192u);
  EXPECT_EQ(rgb->data.size(), 192u * 48u);
  sensor_msgs::Image labels;
  sp::initLabelImage(cameraHeader(), 64, 48, &labels);
  EXPECT_EQ(labels.encoding, sensor_msgs::image_encodings::MONO16);
  EXPECT_EQ(labels.step, 128u);
  EXPECT_EQ(labels.data.size(), 128u * 48u);
  EXPECT_EQ(labels.header.frame_id, "camera_color_optical_frame");
}

TEST(SimMessages, CameraInfoCarriesTheIntrinsics)
{
  sp::core::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 615.0;
  k.fy = 616.0;
  k.cx = 319.5;
  k.cy = 239.5;
  const sensor_msgs::CameraInfoPtr info = sp::makeCameraInfo(k, cameraHeader());
  EXPECT_EQ(info->width, 640u);
  EXPECT_EQ(info->height, 480u);
  EXPECT_EQ(info->distortion_model, "plumb_bob");
  EXPECT_EQ(info->D, std::vector<double>(5, 0.0));
  EXPECT_DOUBLE_EQ(info->K[0], 615.0);
  EXPECT_DOUBLE_EQ(info->K[2], 319.5);
  EXPECT_DOUBLE_EQ(info->K[4], 616.0);
  EXPECT_DOUBLE_EQ(info->K[5], 239.5);
  EXPECT_DOUBLE_EQ(info->K[8], 1.0);
  EXPECT_DOUBLE_EQ(info->P[0], 615.0);
  EXPECT_DOUBLE_EQ(info->P[6], 239.5);
  EXPECT_DOUBLE_EQ(info->P[3], 0.0);  // monocular: no baseline term
  EXPECT_DOUBLE_EQ(info->R[0] + info->R[4] + info->R[8], 3.0);
}

TEST(SimMessages, BodyTfPutsTheBaseOnTheFloorAndComposesBackToTheCamera)
{
  // The optical frame of a camera 1.4 m up, looking along map +y, pitched down by 20 degrees.
  const Eigen::Isometry3d T_body_optical =
      tf2::transformToEigen(sp::makeOpticalTransform("camera_link", "optical", ros::Time(1.0)));
  Eigen::Isometry3d T_map_body = Eigen::Isometry3d::Identity();
  T_map_body.translation() = Eigen::Vector3d(2.0, -1.0, 1.4);
  T_map_body.linear() = (Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                            .toRotationMatrix();
  const Eigen::Isometry3d T_map_optical = T_map_body * T_body_optical;
  // Optical z (viewing direction) is body x: forward.
  EXPECT_NEAR((T_body_optical.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((T_body_optical.linear().col(0) + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);

  const std::vector<geometry_msgs::TransformStamped> tf =
      sp::makeBodyTransforms(T_map_optical, 0.05, ros::Time(2.0), "map", "base_link", "camera_link");
  ASSERT_EQ(tf.size(), 2u);
  EXPECT_EQ(tf[0].header.frame_id, "map");
  EXPECT_EQ(tf[0].child_frame_id, "base_link");
  EXPECT_EQ(tf[1].header.frame_id, "base_link");
  EXPECT_EQ(tf[1].child_frame_id, "camera_link");
  EXPECT_EQ(tf[0].header.stamp, ros::Time(2.0));
  const Eigen::Isometry3d T_map_base = tf2::transformToEigen(tf[0]);
  EXPECT_NEAR((T_map_base.translation() - Eigen::Vector3d(2.0, -1.0, 0.05)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((T_map_base.linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9);  // yaw only
  EXPECT_NEAR((T_map_base.linear().col(0) - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-9);  // facing +y
  const Eigen::Isometry3d back = T_map_base * tf2::transformToEigen(tf[1]) * T_body_optical;
  EXPECT_LT((back.matrix() - T_map_optical.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(SimMessages, GroundTruthMarkersAndDistances)
{
  sp::CuboidArray gt;
  gt.header.frame_id = "map";
  sp::Cuboid c;
  c.id = 7;
  c.class_name = "cabinet_large";
  c.pose.pose.position.z = 1.0;
  c.pose.pose.orientation.w = 1.0;
  c.dimensions.x = 0.8;
  c.dimensions.y = 0.6;
  c.dimensions.z = 2.0;
  gt.cuboids.push_back(c);
  const visualization_msgs::MarkerArrayPtr m = sp::makeGroundTruthMarkers(gt);
  ASSERT_EQ(m->markers.size(), 3u);
  EXPECT_EQ(m->markers[0].action, visualization_msgs::Marker::DELETEALL);
  EXPECT_EQ(m->markers[1].ns, "ground_truth");
  EXPECT_EQ(m->markers[1].type, visualization_msgs::Marker::CUBE);
  EXPECT_EQ(m->markers[1].id, 7);
  EXPECT_DOUBLE_EQ(m->markers[1].scale.z, 2.0);
  EXPECT_EQ(m->markers[2].ns, "ground_truth_labels");
  EXPECT_EQ(m->markers[2].text, "cabinet_large 7");
  EXPECT_NEAR(m->markers[2].pose.position.z, 1.0 + 1.0 + 0.15, 1e-12);

  sp::core::EquipmentTruth t;
  t.detection.id = 3;
  t.detection.class_name = "transformer";
  t.visible_pixels = 120;
  t.distance = 4.5;
  t.centroid = Eigen::Vector3d(0.1, 0.2, 4.49);
  sp::ObjectDistance o = sp::toGroundTruthDistanceMsg(t);
  EXPECT_EQ(o.id, 3u);
  EXPECT_EQ(o.method, "ground_truth");
  EXPECT_EQ(o.status, "ok");
  EXPECT_TRUE(o.valid);
  EXPECT_FLOAT_EQ(o.distance, 4.5f);
  EXPECT_EQ(o.n_points, 120u);
  t.distance = 0.0;  // not hit
  EXPECT_FALSE(sp::toGroundTruthDistanceMsg(t).valid);
}
