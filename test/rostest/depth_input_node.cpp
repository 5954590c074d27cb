// rostest: the chain and BoxDepth with ~depth_input, fed the simulated camera's aligned 16UC1 depth and colour
// camera_info (realsense2_camera's topics), all in this process's nodelet::Loader.
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/common/conversions.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>
#include <substation_perception/SegmentArray.h>

#include "cuboid_errors.h"
#include "recorder.h"

#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace sp = substation_perception;

namespace
{
nodelet::Loader* g_loader = nullptr;
LogCatcher g_log;
Recorder<sensor_msgs::Image> g_depth;
Recorder<sp::CuboidArray> g_cuboids, g_truth;
Recorder<sp::ObjectDistanceArray> g_distances, g_true_distances;
Recorder<sp::InstanceSegmentation> g_depth_seg;

class DepthInput : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    g_log.start();
    ros::NodeHandle cam("/camera"), per("/perception");
    g_loader = new nodelet::Loader(false);
    // realsense2_camera's names: aligned_depth_to_color/image_raw and color/camera_info.
    const ros::M_string remap = {{"/perception/depth", "/camera/aligned_depth_to_color/image_raw"},
                                 {"/perception/camera_info", "/camera/color/camera_info"},
                                 {"/perception/segmentation", "/camera/segmentation"}};
    const std::map<std::string, std::string> stages = {{"mask_crop", "MaskCrop"},
                                                       {"plane_segmentation", "PlaneSegmentation"},
                                                       {"axis_search", "AxisSearch"},
                                                       {"cuboid_pose", "CuboidPose"}};
    for (const auto& s : stages)
      ASSERT_TRUE(g_loader->load("/perception/" + s.first, "substation_perception/" + s.second, remap, {})) << s.first;
    g_depth.subscribe(cam, "aligned_depth_to_color/image_raw");
    g_truth.subscribe(cam, "ground_truth/cuboids");
    g_cuboids.subscribe(per, "cuboids");
    ros::NodeHandle approach("/approach");
    g_true_distances.subscribe(approach, "ground_truth/distances");
    g_distances.subscribe(approach, "distances");
    ASSERT_TRUE(g_loader->load("/approach/box_depth", "substation_perception/BoxDepth",
                               {{"/approach/depth", "/approach/aligned_depth_to_color/image_raw"},
                                {"/approach/camera_info", "/approach/color/camera_info"}},
                               {}));
    ros::NodeHandle segmenter("/segmenter");
    g_depth_seg.subscribe(segmenter, "segmentation");
    ASSERT_TRUE(g_loader->load("/segmenter/depth_segmenter", "substation_perception/DepthSegmenter",
                               {{"/segmenter/depth", "/camera/aligned_depth_to_color/image_raw"},
                                {"/segmenter/camera_info", "/camera/color/camera_info"}},
                               {}));
    ASSERT_TRUE(g_loader->load("/camera/simulated_camera", "substation_perception/SimulatedCamera", {}, {}));
    ASSERT_TRUE(g_loader->load("/approach/simulated_camera", "substation_perception/SimulatedCamera", {}, {}));
    ros::WallDuration(6.0).sleep();  // ~60 frames at 10 Hz
  }
};

TEST_F(DepthInput, TheCameraPublishesAlignedDepthInMillimetres)
{
  const auto depth = g_depth.snapshot();
  ASSERT_GE(depth.size(), 20u);
  EXPECT_EQ(depth.back()->encoding, "16UC1");
  EXPECT_EQ(depth.back()->step, 2 * depth.back()->width);
}

TEST_F(DepthInput, CuboidsThroughTheDepthImageMatchTheGroundTruth)
{
  // The fits first (their depth images were published before them); none before the first recorded image.
  const auto fits = g_cuboids.snapshot();
  const auto depth = g_depth.byStamp();
  ASSERT_FALSE(depth.empty());
  for (const auto& fit : fits)
    if (fit->header.stamp.toSec() >= depth.begin()->first)
    {
      EXPECT_EQ(depth.count(fit->header.stamp.toSec()), 1u) << "a cuboid message whose stamp no depth image has";
    }
  std::vector<double> trans, rot;
  const int outputs = wholeFitErrors(g_cuboids.snapshot(), g_truth.byStamp(), &trans, &rot);
  EXPECT_GE(outputs, 20);
  ASSERT_GE(trans.size(), 20u);
  std::printf("chain through 16UC1 depth vs ground truth over %zu whole fits: median %.1f mm, %.2f deg\n", trans.size(),
              trans[trans.size() / 2] * 1e3, rot[rot.size() / 2]);
  EXPECT_LT(trans[trans.size() / 2], 0.02);
  EXPECT_LT(rot[rot.size() / 2], 2.0);
}

TEST_F(DepthInput, BoxDepthThroughTheDepthImageMeasuresTheTrueDistances)
{
  const auto truth = g_true_distances.byStamp();
  int compared = 0;
  double worst = 0.0;
  for (const auto& out : g_distances.snapshot())
  {
    const auto it = truth.find(out->header.stamp.toSec());
    if (it == truth.end()) continue;
    for (const sp::ObjectDistance& d : out->objects)
      for (const sp::ObjectDistance& t : it->second->objects)
      {
        if (d.id != t.id || !d.valid || !t.valid) continue;
        ++compared;
        worst = std::max(worst, static_cast<double>(std::abs(d.distance - t.distance) / t.distance));
      }
  }
  int objects = 0, valid = 0;
  for (const auto& out : g_distances.snapshot())
    for (const sp::ObjectDistance& d : out->objects)
    {
      ++objects;
      valid += d.valid;
    }
  std::printf(
      "BoxDepth through 16UC1 depth: %zu outputs, %d objects (%d valid), %zu truths, %d distances compared, "
      "worst error %.2f %%\n",
      g_distances.snapshot().size(), objects, valid, truth.size(), compared, 100.0 * worst);
  ASSERT_GE(compared, 20);
  EXPECT_LT(worst, 0.1);
}

TEST_F(DepthInput, TheDepthSegmenterSegmentsTheDepthImage)
{
  const auto segs = g_depth_seg.snapshot();  // before the images: each one's image was published before it
  const auto depth = g_depth.byStamp();
  ASSERT_GE(segs.size(), 10u);
  ASSERT_FALSE(depth.empty());
  int catalog = 0;
  for (const auto& s : segs)
  {
    if (s->header.stamp.toSec() >= depth.begin()->first)
    {
      EXPECT_EQ(depth.count(s->header.stamp.toSec()), 1u) << "a segmentation whose stamp no depth image has";
    }
    EXPECT_EQ(s->labels.width, 640u);
    EXPECT_EQ(s->labels.height, 480u);
    for (const sp::Detection& d : s->detections) catalog += d.class_name != "unknown";
  }
  EXPECT_GE(catalog, static_cast<int>(segs.size()));  // the bay's cabinets, named from the depth image alone
}

TEST_F(DepthInput, ADepthImageOfAnotherEncodingGetsOneWarningAndAnEmptyResult)
{
  ros::NodeHandle bad("/bad");
  Recorder<sp::SegmentArray> out;
  out.subscribe(bad, "segments");
  ASSERT_TRUE(g_loader->load("/bad/mask_crop", "substation_perception/MaskCrop", {}, {}));
  ros::Publisher depth_pub = bad.advertise<sensor_msgs::Image>("depth", 2);
  ros::Publisher info_pub = bad.advertise<sensor_msgs::CameraInfo>("camera_info", 2);
  ros::Publisher seg_pub = bad.advertise<sp::InstanceSegmentation>("segmentation", 2);
  // MaskCrop's sync needs all three inputs connected before the first frame (not a fixed wait).
  for (int i = 0; i < 200 && (depth_pub.getNumSubscribers() == 0 || info_pub.getNumSubscribers() == 0 ||
                              seg_pub.getNumSubscribers() == 0);
       ++i)
    ros::WallDuration(0.05).sleep();
  ASSERT_GT(depth_pub.getNumSubscribers() * info_pub.getNumSubscribers() * seg_pub.getNumSubscribers(), 0u);
  for (int i = 0; i < 3; ++i)
  {
    sensor_msgs::Image depth;
    depth.header.stamp = ros::Time(100 + i);
    depth.header.frame_id = "camera";
    depth.width = 8;
    depth.height = 6;
    depth.encoding = "rgb8";
    depth.step = 24;
    depth.data.assign(24 * 6, 0);
    sensor_msgs::CameraInfo info;
    info.header = depth.header;
    info.width = 8;
    info.height = 6;
    info.K = {500.0, 0.0, 4.0, 0.0, 500.0, 3.0, 0.0, 0.0, 1.0};
    sp::InstanceSegmentation seg;
    seg.header = depth.header;
    seg.labels.width = 8;
    seg.labels.height = 6;
    seg.labels.encoding = "mono16";
    seg.labels.step = 16;
    seg.labels.data.assign(16 * 6, 0);
    depth_pub.publish(depth);
    info_pub.publish(info);
    seg_pub.publish(seg);
    // The next frame only after this one's result: with the cameras' renders on the loader's threads (slow under the
    // sanitizers) a frame sent sooner could supersede this one (a counted drop, not what this test is about).
    for (int k = 0; k < 200 && out.snapshot().size() < static_cast<std::size_t>(i + 1); ++k)
      ros::WallDuration(0.05).sleep();
  }
  const auto results = out.snapshot();
  ASSERT_EQ(results.size(), 3u);
  for (const auto& r : results)
  {
    EXPECT_TRUE(r->segments.empty());
    EXPECT_EQ(r->header.frame_id, "camera");
  }
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "depth: depth encoding 'rgb8' is not 16UC1"));
}
}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "depth_input_test");
  ros::AsyncSpinner spinner(4);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  if (g_loader != nullptr) g_loader->clear();
  ros::shutdown();
  return rc;
}
