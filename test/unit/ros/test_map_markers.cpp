// EnclosureMap's rviz views built from core objects: height colours, voxels inside confirmed enclosures left out
// of the marker view (not of the cloud), CUBE_LIST per depth, enclosure boxes a voxel larger with their sightings,
// the inspection path line, and cuboids observed from a rotated sensor.
#include "substation_perception/ros/map/markers.h"
#include "substation_perception/ros/map/messages.h"

#include <sensor_msgs/point_cloud2_iterator.h>

#include <gtest/gtest.h>

#include <cmath>

namespace sp = substation_perception;

namespace
{
const Eigen::Vector3d kCabinet(0.80, 0.60, 2.00);

sp::core::EnclosureObservation obs(const Eigen::Vector3d& p, double stamp)
{
  sp::core::EnclosureObservation o;
  o.class_name = "cabinet_large";
  o.dimensions = kCabinet;
  o.position = p;
  for (int i = 0; i < 6; ++i) o.covariance[i * 7] = 1e-4;
  o.face = "-y";
  o.stamp = stamp;
  return o;
}

/// A registry with one confirmed cabinet at (0, 0, 1) seen 5 times and one tentative at (3, 0, 1).
sp::core::EnclosureRegistry registryWithCabinets()
{
  sp::core::EnclosureRegistry r;
  for (int i = 0; i < r.config().confirm_sightings; ++i) r.observe(obs(Eigen::Vector3d(0, 0, 1), i));
  r.observe(obs(Eigen::Vector3d(3, 0, 1), 0));
  return r;
}

sp::core::OccupiedVoxel voxel(float x, float y, float z, int depth = 16)
{
  sp::core::OccupiedVoxel v;
  v.centre = Eigen::Vector3f(x, y, z);
  v.size = 0.05f;
  v.depth = depth;
  return v;
}

void expectColor(const std_msgs::ColorRGBA& c, float r, float g, float b)
{
  EXPECT_NEAR(c.r, r, 1e-6);
  EXPECT_NEAR(c.g, g, 1e-6);
  EXPECT_NEAR(c.b, b, 1e-6);
  EXPECT_NEAR(c.a, 1.0, 1e-6);
}

std_msgs::Header mapHeader()
{
  std_msgs::Header h;
  h.frame_id = "map";
  h.stamp = ros::Time(12.5);
  return h;
}
}  // namespace

TEST(MapMarkers, HeightColoursRunFromBlueLowToRedHighAndClamp)
{
  // h = 0 exactly gives cyan, not blue: hue 4 falls through to the last segment with f = 0 (as before the move;
  // the screenshot test sees these colours). Just above 0 it is blue.
  expectColor(sp::heightColor(0.0), 0, 1, 1);
  expectColor(sp::heightColor(1e-9), 0, 0, 1);
  expectColor(sp::heightColor(0.25), 0, 1, 1);
  expectColor(sp::heightColor(0.5), 0, 1, 0);
  expectColor(sp::heightColor(0.75), 1, 1, 0);
  expectColor(sp::heightColor(1.0), 1, 0, 0);
  expectColor(sp::heightColor(-3.0), 0, 1, 1);  // clamped to 0
  expectColor(sp::heightColor(7.0), 1, 0, 0);
}

TEST(MapMarkers, VoxelsInsideConfirmedEnclosuresAreLeftOutOfTheMarkersOnly)
{
  const sp::core::EnclosureRegistry registry = registryWithCabinets();
  const double res = 0.05;
  const std::vector<sp::core::OccupiedVoxel> voxels = {
      voxel(5, 5, 0.0),      // low, outside: blue
      voxel(5, 5, 2.0),      // high, outside: red
      voxel(0, 0, 1.0),      // inside the confirmed cabinet: hidden
      voxel(0.42f, 0, 1.0),  // within a voxel of its +x face (half 0.40 + 0.05): hidden
      voxel(0.47f, 0, 1.0),  // beyond that: shown
      voxel(3, 0, 1.0),      // inside the tentative one: shown
      voxel(5, 5, 1.0, 14),  // a coarser leaf: marker of depth 14
  };
  const sp::HiddenBoxes hidden = sp::enclosureBoxesToHide(registry, res);
  ASSERT_EQ(hidden.size(), 1u);
  const visualization_msgs::MarkerArrayPtr m = sp::makeVoxelMarkers(voxels, 16, res, hidden, mapHeader());
  ASSERT_EQ(m->markers.size(), 17u);
  std::size_t shown = 0;
  for (int d = 0; d <= 16; ++d)
  {
    const visualization_msgs::Marker& k = m->markers[d];
    EXPECT_EQ(k.ns, "occupied_cells");
    EXPECT_EQ(k.id, d);
    EXPECT_EQ(k.type, visualization_msgs::Marker::CUBE_LIST);
    EXPECT_EQ(k.header.frame_id, "map");
    EXPECT_NEAR(k.scale.x, res * std::pow(2.0, 16 - d), 1e-12);
    EXPECT_EQ(k.action, k.points.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD);
    EXPECT_EQ(k.points.size(), k.colors.size());
    shown += k.points.size();
  }
  EXPECT_EQ(shown, 5u);
  ASSERT_EQ(m->markers[14].points.size(), 1u);
  const visualization_msgs::Marker& leaves = m->markers[16];
  ASSERT_EQ(leaves.points.size(), 4u);
  EXPECT_DOUBLE_EQ(leaves.points[0].z, 0.0);
  expectColor(leaves.colors[0], 0, 1, 1);  // the lowest voxel of all: heightColor(0)
  expectColor(leaves.colors[1], 1, 0, 0);  // the highest
  EXPECT_NEAR(leaves.points[2].x, 0.47, 1e-6);
  EXPECT_NEAR(leaves.points[3].x, 3.0, 1e-6);
  expectColor(leaves.colors[3], 0, 1, 0);  // z = 1 of 0..2

  // Nothing hidden without boxes; the cloud of centres holds every voxel.
  const visualization_msgs::MarkerArrayPtr all = sp::makeVoxelMarkers(voxels, 16, res, sp::HiddenBoxes(), mapHeader());
  EXPECT_EQ(all->markers[16].points.size(), 6u);
  const sensor_msgs::PointCloud2Ptr cloud = sp::makeVoxelCloud(voxels, mapHeader());
  EXPECT_EQ(cloud->header.frame_id, "map");
  ASSERT_EQ(cloud->width * cloud->height, voxels.size());
  sensor_msgs::PointCloud2ConstIterator<float> z(*cloud, "z");
  EXPECT_FLOAT_EQ(*(z + 1), 2.0f);
}

TEST(MapMarkers, EnclosureBoxesAreOpaqueAVoxelLargerWithTheirSightingsAbove)
{
  const sp::core::EnclosureRegistry registry = registryWithCabinets();
  const sp::CuboidArrayPtr enclosures = sp::makeEnclosureArray(registry, mapHeader());
  ASSERT_EQ(enclosures->cuboids.size(), 1u);  // the tentative one is not published
  const sp::core::Enclosure& e = registry.enclosures().front();
  const visualization_msgs::MarkerArrayPtr m = sp::makeEnclosureMarkers(*enclosures, registry, 0.05);
  int cubes = 0, texts = 0;
  for (const visualization_msgs::Marker& k : m->markers)
  {
    if (k.action == visualization_msgs::Marker::DELETEALL) continue;
    EXPECT_EQ(k.ns.compare(0, 9, "enclosure"), 0) << k.ns;
    if (k.type == visualization_msgs::Marker::CUBE)
    {
      ++cubes;
      EXPECT_EQ(k.id, static_cast<int>(e.id));
      EXPECT_NEAR(k.scale.x, 0.85, 1e-9);
      EXPECT_NEAR(k.scale.y, 0.65, 1e-9);
      EXPECT_NEAR(k.scale.z, 2.05, 1e-9);
      EXPECT_FLOAT_EQ(k.color.a, 1.0f);
    }
    else if (k.type == visualization_msgs::Marker::TEXT_VIEW_FACING)
    {
      ++texts;
      EXPECT_EQ(k.text, "cabinet_large #" + std::to_string(e.id) + " (5x)");
      EXPECT_NEAR(k.pose.position.z, 1.0 + 1.0 + 0.12, 1e-6);
    }
  }
  EXPECT_EQ(cubes, 1);
  EXPECT_EQ(texts, 1);

  const std::vector<geometry_msgs::TransformStamped> frames =
      sp::makeEnclosureFrames(registry, mapHeader(), "enclosure_");
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].child_frame_id, "enclosure_" + std::to_string(e.id));
  EXPECT_EQ(frames[0].header.frame_id, "map");
  EXPECT_NEAR(frames[0].transform.translation.z, 1.0, 1e-6);
}

TEST(MapMarkers, InspectionPathIsAMagentaLineThroughThePoses)
{
  const sp::core::EnclosureRegistry registry = registryWithCabinets();
  nav_msgs::Path path;
  std::string face, error;
  sp::core::InspectionPathRequest req;
  ASSERT_TRUE(
      sp::makeInspectionPath(registry, registry.enclosures().front().id, req, mapHeader(), &path, &face, &error))
      << error;
  EXPECT_EQ(face, "-y");
  ASSERT_EQ(path.poses.size(), 57u);  // (0.8 + 2.0) * 2 / 0.1 + 1, as the rostest
  for (const auto& p : path.poses) EXPECT_NEAR(p.pose.position.y, -0.4, 1e-6);  // 0.3 + 0.1 standoff
  const visualization_msgs::MarkerPtr m = sp::makePathMarker(path);
  EXPECT_EQ(m->ns, "inspection_path");
  EXPECT_EQ(m->type, visualization_msgs::Marker::LINE_STRIP);
  EXPECT_EQ(m->header.frame_id, "map");
  EXPECT_EQ(m->points.size(), path.poses.size());
  EXPECT_FLOAT_EQ(m->color.r, 1.0f);
  EXPECT_FLOAT_EQ(m->color.g, 0.0f);
  EXPECT_FLOAT_EQ(m->color.b, 1.0f);
  EXPECT_FALSE(sp::makeInspectionPath(registry, 999, req, mapHeader(), &path, &face, &error));
  EXPECT_EQ(error, "no enclosure 999");
}

TEST(MapMessages, CuboidSeenFromARotatedSensorIsObservedInTheMapFrame)
{
  sp::Cuboid c;
  c.class_name = "cabinet_large";
  c.dimensions.x = 0.8;
  c.dimensions.y = 0.6;
  c.dimensions.z = 2.0;
  c.pose.pose.position.z = 3.0;  // 3 m in front of the optical frame
  c.pose.pose.orientation.w = 1.0;
  c.pose.covariance[0] = 0.04;   // sigma x 0.2 m in the sensor frame
  c.pose.covariance[14] = 0.01;  // sigma z 0.1 m
  c.face = "-y";
  Eigen::Isometry3d T_map_sensor = Eigen::Isometry3d::Identity();
  T_map_sensor.translation() = Eigen::Vector3d(1, 2, 1.5);
  T_map_sensor.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // z -> x
  sp::core::EnclosureObservation o;
  ASSERT_TRUE(sp::toEnclosureObservation(c, T_map_sensor, 4.0, &o));
  EXPECT_NEAR((o.position - Eigen::Vector3d(4, 2, 1.5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(o.covariance[0], 0.01, 1e-12);          // the sensor's z variance is now along map x
  EXPECT_NEAR(o.covariance[2 * 6 + 2], 0.04, 1e-12);  // and x along map -z
  EXPECT_EQ(o.face, "-y");
  EXPECT_DOUBLE_EQ(o.stamp, 4.0);

  c.pose.pose.orientation.w = 0.5;  // not a unit quaternion
  EXPECT_FALSE(sp::toEnclosureObservation(c, T_map_sensor, 4.0, &o));
  c.pose.pose.orientation.w = 1.0;
  c.pose.pose.position.x = std::nan("");
  EXPECT_FALSE(sp::toEnclosureObservation(c, T_map_sensor, 4.0, &o));
}
