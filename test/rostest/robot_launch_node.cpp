// rostest: robot.launch camera:=realsense on the simulated camera standing in for realsense2_camera: cuboids
// through the aligned depth against the ground truth, the map's registry and its OctoMap from the depth images.
#include "cuboid_errors.h"
#include "recorder.h"

#include <substation_perception/CuboidArray.h>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace sp = substation_perception;

TEST(RobotLaunch, RealsensePresetFitsCuboidsFromTheAlignedDepth)
{
  ros::NodeHandle cam("/camera"), per("/perception");
  Recorder<sensor_msgs::Image> depth;
  Recorder<sp::CuboidArray> cuboids, truth, enclosures;
  Recorder<visualization_msgs::MarkerArray> cells;
  cells.subscribe(per, "occupied_cells_vis_array");
  depth.subscribe(cam, "aligned_depth_to_color/image_raw");
  truth.subscribe(cam, "ground_truth/cuboids");
  cuboids.subscribe(per, "cuboids");
  enclosures.subscribe(per, "enclosures");
  ros::WallDuration(8.0).sleep();

  // The fits first: every fit's depth image was published before it, so it is in the later snapshot unless it came
  // before this node's depth subscription connected (earlier than the first recorded image).
  const auto fits = cuboids.snapshot();
  const auto images = depth.byStamp();
  ASSERT_GE(images.size(), 20u);
  EXPECT_EQ(images.begin()->second->encoding, "16UC1");
  ASSERT_GE(fits.size(), 20u);
  for (const auto& f : fits)
    if (f->header.stamp.toSec() >= images.begin()->first)
    {
      EXPECT_EQ(images.count(f->header.stamp.toSec()), 1u) << "a fit of no depth image";
    }
  std::vector<double> trans, rot;
  wholeFitErrors(fits, truth.byStamp(), &trans, &rot);
  ASSERT_GE(trans.size(), 20u);
  std::printf("robot.launch camera:=realsense: %zu whole fits, median %.1f mm, %.2f deg\n", trans.size(),
              trans[trans.size() / 2] * 1e3, rot[rot.size() / 2]);
  EXPECT_LT(trans[trans.size() / 2], 0.02);
  EXPECT_LT(rot[rot.size() / 2], 2.0);
  // upright:=true up_frame:=map: every enclosure stands on the floor, so a fit's z is the truth's (map's up), to
  // within how far the camera turned between the frame and the newest tf when tf did not yet have the frame's.
  const auto truths = truth.byStamp();
  int level = 0, whole = 0;
  double worst = 0.0;
  for (const auto& f : fits)
  {
    const auto it = truths.find(f->header.stamp.toSec());
    if (it == truths.end()) continue;
    for (const sp::Cuboid& c : f->cuboids)
      for (const sp::Cuboid& t : it->second->cuboids)
        if (t.id == c.id && !c.partial)
        {
          ++whole;
          const Eigen::Vector3d z_fit = sp::fromPoseMsg(c.pose.pose).linear().col(2);
          const Eigen::Vector3d z_true = sp::fromPoseMsg(t.pose.pose).linear().col(2);
          const double deg = std::acos(std::min(1.0, std::abs(z_fit.dot(z_true)))) * 180.0 / M_PI;
          worst = std::max(worst, deg);
          level += deg < 0.5 ? 1 : 0;
        }
  }
  std::printf(
      "robot.launch upright:=true: %d of %d whole fits level within 0.5 deg (z along tf's up), worst %.3f deg\n", level,
      whole, worst);
  EXPECT_GE(level, whole * 95 / 100);
  // The map: its registry from the cuboids and tf, its OctoMap from the depth images.
  const auto e = enclosures.snapshot();
  ASSERT_FALSE(e.empty());
  EXPECT_FALSE(e.back()->cuboids.empty());
  const auto c = cells.snapshot();
  ASSERT_FALSE(c.empty());
  std::size_t voxels = 0;
  for (const auto& m : c.back()->markers) voxels += m.points.size();
  std::printf("robot.launch camera:=realsense: %zu enclosures, %zu occupied voxels from the depth images\n",
              e.back()->cuboids.size(), voxels);
  EXPECT_GT(voxels, 1000u);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "robot_launch_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
