// Core <-> message conversions: ground-truth poses round-trip through the Cuboid message, face sides' and box
// bounds travel in the messages and colour the markers, and the in-place views of PointCloud2 / label images accept
// what they should and name what they reject.
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/cuboid_markers.h"
#include "substation_perception/ros/common/conversions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace sp = substation_perception;

TEST(Conversions, GroundTruthPoseRoundTripsThroughTheCuboidMessage)
{
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial)
  {
    sp::core::GroundTruthBox box;
    box.instance_id = static_cast<std::uint16_t>(trial + 1);
    box.class_name = "cabinet_large";
    box.dimensions = Eigen::Vector3d(0.8, 0.6, 2.0);
    box.T_cam_box = Eigen::Translation3d(u(rng), u(rng), 3.0 + u(rng)) *
                    Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    box.T_map_box =
        Eigen::Translation3d(5 * u(rng), 5 * u(rng), 1.0) * Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d::UnitZ());
    for (bool camera : {true, false})
    {
      const sp::Cuboid msg = sp::toCuboidMsg(box, camera);
      const Eigen::Isometry3d back = sp::fromPoseMsg(msg.pose.pose);
      const Eigen::Isometry3d& ref = camera ? box.T_cam_box : box.T_map_box;
      EXPECT_LT((back.matrix() - ref.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "seed 42, trial " << trial;
      EXPECT_EQ(msg.id, box.instance_id);
      EXPECT_EQ(msg.class_name, "cabinet_large");
      EXPECT_DOUBLE_EQ(msg.dimensions.x, 0.8);
      EXPECT_DOUBLE_EQ(msg.dimensions.z, 2.0);
    }
  }
}

namespace
{
sensor_msgs::PointCloud2 makeCloud(int w, int h)
{
  sensor_msgs::PointCloud2 c;
  c.width = w;
  c.height = h;
  c.point_step = 16;
  c.row_step = 16 * w;
  const char* names[] = {"x", "y", "z", "rgb"};
  for (int i = 0; i < 4; ++i)
  {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = 4 * i;
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    c.fields.push_back(f);
  }
  c.data.resize(c.row_step * h);
  for (int i = 0; i < w * h; ++i)
  {
    const float p[3] = {0.1f * i, -0.2f * i, 1.0f + i};
    std::memcpy(&c.data[16 * i], p, sizeof(p));
  }
  return c;
}
}  // namespace

TEST(Conversions, CloudViewReadsPointsInPlace)
{
  const sensor_msgs::PointCloud2 c = makeCloud(4, 3);
  sp::core::CloudView v;
  ASSERT_EQ(sp::makeCloudView(c, &v), "");
  EXPECT_EQ(v.data, c.data.data());  // a view, not a copy
  EXPECT_EQ(v.size(), 12);
  EXPECT_FLOAT_EQ(v.point(7).x(), 0.7f);
  EXPECT_FLOAT_EQ(v.point(7).y(), -1.4f);
  EXPECT_FLOAT_EQ(v.point(7).z(), 8.0f);
}

TEST(Conversions, CloudViewNamesWhatIsWrong)
{
  sp::core::CloudView v;
  sensor_msgs::PointCloud2 unorganized = makeCloud(12, 1);
  EXPECT_NE(sp::makeCloudView(unorganized, &v).find("not organized"), std::string::npos);
  sensor_msgs::PointCloud2 no_z = makeCloud(4, 3);
  no_z.fields[2].name = "intensity";
  EXPECT_NE(sp::makeCloudView(no_z, &v).find("'z' missing"), std::string::npos);
  sensor_msgs::PointCloud2 doubles = makeCloud(4, 3);
  doubles.fields[0].datatype = sensor_msgs::PointField::FLOAT64;
  EXPECT_NE(sp::makeCloudView(doubles, &v).find("not FLOAT32"), std::string::npos);
  sensor_msgs::PointCloud2 short_data = makeCloud(4, 3);
  short_data.data.resize(10);
  EXPECT_NE(sp::makeCloudView(short_data, &v).find("shorter"), std::string::npos);
}

namespace
{
/// A 4 x 2 16UC1 depth image of zeros and its camera_info (fx = fy = 500, cx 1.5, cy 0.5).
sensor_msgs::Image depthImage()
{
  sensor_msgs::Image depth;
  depth.width = 4;
  depth.height = 2;
  depth.encoding = "16UC1";
  depth.step = 8;
  depth.data.assign(16, 0);
  return depth;
}
sensor_msgs::CameraInfo cameraInfo()
{
  sensor_msgs::CameraInfo info;
  info.width = 4;
  info.height = 2;
  info.K = {500.0, 0.0, 1.5, 0.0, 500.0, 0.5, 0.0, 0.0, 1.0};
  return info;
}
}  // namespace

TEST(Conversions, DepthViewReadsDriversDepthImagesInPlace)
{
  // realsense2_camera's aligned depth: 16UC1 millimetres, its colour camera_info.
  sensor_msgs::Image depth = depthImage();
  const std::uint16_t mm = 1500;
  std::memcpy(&depth.data[2 * 6], &mm, 2);  // pixel (2, 1)
  const sensor_msgs::CameraInfo info = cameraInfo();
  substation_perception::core::CloudView view;
  ASSERT_EQ(substation_perception::makeDepthView(depth, info, &view), "");
  EXPECT_EQ(view.data, depth.data.data());  // in place
  const Eigen::Vector3f p = view.point(6);
  EXPECT_NEAR(p.x(), 0.5f * 1.5f / 500.0f, 1e-7f);
  EXPECT_NEAR(p.y(), 0.5f * 1.5f / 500.0f, 1e-7f);
  EXPECT_FLOAT_EQ(p.z(), 1.5f);
  EXPECT_FALSE(view.isValid(0));  // 0 mm
  // openni's 32FC1 metres.
  sensor_msgs::Image metres = depth;
  metres.encoding = "32FC1";
  metres.step = 16;
  metres.data.assign(32, 0);
  const float z = 2.25f;
  std::memcpy(&metres.data[4 * 6], &z, 4);
  ASSERT_EQ(substation_perception::makeDepthView(metres, info, &view), "");
  EXPECT_FLOAT_EQ(view.point(6).z(), 2.25f);
}

TEST(Conversions, DepthViewNamesWhatIsWrong)
{
  const sensor_msgs::Image depth = depthImage();
  const sensor_msgs::CameraInfo info = cameraInfo();
  substation_perception::core::CloudView view;
  const auto problem = [&](const sensor_msgs::Image& d, const sensor_msgs::CameraInfo& i)
  { return substation_perception::makeDepthView(d, i, &view); };
  sensor_msgs::Image bgr = depth;
  bgr.encoding = "bgr8";
  EXPECT_NE(problem(bgr, info).find("'bgr8' is not 16UC1"), std::string::npos);
  sensor_msgs::CameraInfo no_k = info;
  no_k.K = {};
  EXPECT_NE(problem(depth, no_k).find("K has no focal length"), std::string::npos);
  sensor_msgs::CameraInfo other = info;
  other.width = 640;
  other.height = 480;
  EXPECT_NE(problem(depth, other).find("camera_info is 640x480, the depth image 4x2"), std::string::npos);
  sensor_msgs::Image shorter = depth;
  shorter.data.resize(10);
  EXPECT_NE(problem(shorter, info).find("shorter"), std::string::npos);
}

TEST(Conversions, LabelViewAcceptsMono8AndMono16Only)
{
  sensor_msgs::Image img;
  img.width = 4;
  img.height = 2;
  img.encoding = "mono16";
  img.step = 8;
  img.data.assign(16, 0);
  img.data[2 * 5] = 3;  // pixel (1, 1) = 3 (little endian)
  sp::core::LabelView v;
  ASSERT_EQ(sp::makeLabelView(img, &v), "");
  EXPECT_EQ(v.at(1, 1), 3);
  EXPECT_EQ(v.at(0, 0), 0);
  img.encoding = "rgb8";
  EXPECT_NE(sp::makeLabelView(img, &v).find("rgb8"), std::string::npos);
  img.encoding = "mono8";
  img.step = 4;
  img.data.assign(8, 0);
  img.data[6] = 9;
  ASSERT_EQ(sp::makeLabelView(img, &v), "");
  EXPECT_EQ(v.at(2, 1), 9);
}

TEST(Conversions, SideAndBoxBoundsTravelInTheMessagesAndColourTheFaceOutline)
{
  namespace core = sp::core;
  core::FaceRectangle r;
  r.side_bound = {{core::Bound::kEdge, core::Bound::kFold, core::Bound::kOccluded, core::Bound::kBorder}};
  r.side_cut = {{false, false, true, true}};
  r.corners = {
      {Eigen::Vector3d(1, 1, 3), Eigen::Vector3d(-1, 1, 3), Eigen::Vector3d(-1, -1, 3), Eigen::Vector3d(1, -1, 3)}};
  const sp::FaceRectangle m = sp::toFaceRectangleMsg(r);
  EXPECT_EQ(m.side_bound[0], sp::FaceRectangle::BOUND_EDGE);
  EXPECT_EQ(m.side_bound[1], sp::FaceRectangle::BOUND_FOLD);
  EXPECT_EQ(m.side_bound[2], sp::FaceRectangle::BOUND_OCCLUDED);
  EXPECT_EQ(m.side_bound[3], sp::FaceRectangle::BOUND_BORDER);
  EXPECT_EQ(sp::fromFaceRectangleMsg(m).side_bound, r.side_bound);

  // A message that carries no side_bound (all 0, as from an older publisher): side_cut decides.
  sp::FaceRectangle old = m;
  old.side_bound.fill(0);
  const core::FaceRectangle back = sp::fromFaceRectangleMsg(old);
  EXPECT_EQ(back.side_bound[0], core::Bound::kEdge);
  EXPECT_EQ(back.side_bound[2], core::Bound::kOccluded);

  core::CuboidEstimate e;
  e.box_bounds = {{core::Bound::kEdge, core::Bound::kOccluded, core::Bound::kFace, core::Bound::kUnseen,
                   core::Bound::kBorder, core::Bound::kFold}};
  const sp::Cuboid c = sp::toCuboidMsg(e, 3, "cabinet_large", 0.9f, 1000);
  const std::uint8_t expected[6] = {sp::Cuboid::BOUND_EDGE,   sp::Cuboid::BOUND_OCCLUDED, sp::Cuboid::BOUND_FACE,
                                    sp::Cuboid::BOUND_UNSEEN, sp::Cuboid::BOUND_BORDER,   sp::Cuboid::BOUND_FOLD};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(c.box_bounds[i], expected[i]) << "direction " << i;

  // The face outline: one line per side, yellow where the box ends (edge, fold), orange occluded, red at the border.
  sp::CuboidArray cuboids;
  cuboids.cuboids.push_back(c);
  sp::RectangleArray rects;
  rects.objects.resize(1);
  rects.objects[0].rectangles.push_back(m);
  const visualization_msgs::MarkerArrayPtr markers = sp::makeCuboidMarkers(cuboids, &rects, "cuboids");
  const visualization_msgs::Marker* outline = nullptr;
  for (const visualization_msgs::Marker& mk : markers->markers)
    if (mk.ns == "cuboids/faces") outline = &mk;
  ASSERT_NE(outline, nullptr);
  EXPECT_EQ(outline->type, visualization_msgs::Marker::LINE_LIST);
  ASSERT_EQ(outline->points.size(), 8u);
  ASSERT_EQ(outline->colors.size(), 8u);
  const float green[4] = {0.9f, 0.9f, 0.5f, 0.1f};  // per side +u, -u, +v, -v (red is 1 for all)
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_FLOAT_EQ(outline->colors[2 * k].r, 1.0f);
    EXPECT_FLOAT_EQ(outline->colors[2 * k].g, green[k]) << "side " << k;
    EXPECT_FLOAT_EQ(outline->colors[2 * k + 1].g, green[k]) << "side " << k;
  }
  // rviz rejects a marker whose colours are not one a point: the key points (copied from the outline) have none.
  for (const visualization_msgs::Marker& mk : markers->markers)
    EXPECT_TRUE(mk.colors.empty() || mk.colors.size() == mk.points.size()) << mk.ns;
  // The +u side runs between corners +u+v and +u-v.
  EXPECT_DOUBLE_EQ(outline->points[0].x, 1.0);
  EXPECT_DOUBLE_EQ(outline->points[1].x, 1.0);
}
