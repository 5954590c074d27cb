// rostest of the DepthSegmenter front end feeding the chain and the map, all nodelets in this process's
// nodelet::Loader (one manager); the simulator's own masks are published but nobody reads them.
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/common/conversions.h"

#include <sensor_msgs/image_encodings.h>
#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ListEnclosures.h>

#include "recorder.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace sp = substation_perception;

namespace
{
nodelet::Loader* g_loader = nullptr;
LogCatcher g_log;
Recorder<sensor_msgs::PointCloud2> g_cloud;
Recorder<sp::InstanceSegmentation> g_seg, g_bad_seg;
Recorder<sp::CuboidArray> g_cuboids, g_truth, g_truth_map;
Recorder<diagnostic_msgs::DiagnosticArray> g_diagnostics;

class DepthSegmenterChain : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    g_log.start();
    ros::NodeHandle cam("/camera"), per("/perception"), bad("/bad");
    g_diagnostics.subscribe(per, "/diagnostics");
    g_loader = new nodelet::Loader(false);
    // The chain reads the DepthSegmenter's masks, not the simulator's /camera/segmentation.
    const ros::M_string remap = {{"/perception/points", "/camera/points"},
                                 {"/perception/segmentation", "/perception/depth_segmentation"}};
    ASSERT_TRUE(g_loader->load("/perception/depth_segmenter", "substation_perception/DepthSegmenter", remap, {}));
    for (const auto& stage :
         std::vector<std::pair<std::string, std::string>>{{"mask_crop", "MaskCrop"},
                                                          {"plane_segmentation", "PlaneSegmentation"},
                                                          {"axis_search", "AxisSearch"},
                                                          {"cuboid_pose", "CuboidPose"},
                                                          {"enclosure_map", "EnclosureMap"}})
      ASSERT_TRUE(g_loader->load("/perception/" + stage.first, "substation_perception/" + stage.second, remap, {}));
    ASSERT_TRUE(g_loader->load("/bad/depth_segmenter", "substation_perception/DepthSegmenter", {}, {}));
    g_cloud.subscribe(cam, "points");
    g_truth.subscribe(cam, "ground_truth/cuboids");
    g_truth_map.subscribe(cam, "ground_truth/cuboids_map");
    g_seg.subscribe(per, "depth_segmentation");
    g_cuboids.subscribe(per, "cuboids");
    g_bad_seg.subscribe(bad, "segmentation");
    ASSERT_TRUE(g_loader->load("/camera/simulated_camera", "substation_perception/SimulatedCamera", {}, {}));
    ros::WallDuration(8.0).sleep();  // ~80 frames at 10 Hz
  }
};

TEST_F(DepthSegmenterChain, MasksComeInTheCloudsGridWithItsHeader)
{
  const auto clouds = g_cloud.byStamp();
  const auto segs = g_seg.snapshot();
  ASSERT_GE(segs.size(), 20u);
  int with_instance = 0;
  for (const auto& s : segs)
  {
    const auto it = clouds.find(s->header.stamp.toSec());
    ASSERT_NE(it, clouds.end()) << "a segmentation whose stamp no cloud has";
    EXPECT_EQ(s->header.frame_id, it->second->header.frame_id);
    EXPECT_EQ(s->labels.width, it->second->width);
    EXPECT_EQ(s->labels.height, it->second->height);
    EXPECT_EQ(s->labels.encoding, sensor_msgs::image_encodings::MONO16);
    for (const sp::Detection& d : s->detections)
    {
      EXPECT_GT(d.id, 0u);
      EXPECT_LE(d.roi.x_offset + d.roi.width, s->labels.width);
      EXPECT_LE(d.roi.y_offset + d.roi.height, s->labels.height);
    }
    with_instance += s->detections.empty() ? 0 : 1;
  }
  EXPECT_GE(with_instance, static_cast<int>(segs.size()) / 2);
}

TEST_F(DepthSegmenterChain, CuboidsThroughItsMasksMatchTheGroundTruth)
{
  // The segmenter's ids are its own: each fitted cuboid is matched to the true box of its class nearest to it.
  const auto truth = g_truth.byStamp();
  std::vector<double> trans, rot;
  int wrong_class = 0, unknown = 0;
  for (const auto& fit : g_cuboids.snapshot())
  {
    const auto it = truth.find(fit->header.stamp.toSec());
    if (it == truth.end()) continue;
    for (const sp::Cuboid& c : fit->cuboids)
    {
      const Eigen::Isometry3d a = sp::fromPoseMsg(c.pose.pose);
      const sp::Cuboid* nearest = nullptr;
      double best_d = 0.5;
      for (const sp::Cuboid& t : it->second->cuboids)
      {
        const double d = (sp::fromPoseMsg(t.pose.pose).translation() - a.translation()).norm();
        if (d < best_d) best_d = d, nearest = &t;
      }
      if (!nearest) continue;
      if (c.class_name == "unknown")
      {
        ++unknown;  // matched no catalog class: the chain gives a face pose only
        continue;
      }
      if (nearest->class_name != c.class_name) ++wrong_class;
      if (c.partial) continue;  // the map leaves them out too
      const Eigen::Isometry3d b = sp::fromPoseMsg(nearest->pose.pose);
      double best = M_PI;
      for (const auto& s : sp::core::boxSymmetries(
               Eigen::Vector3d(nearest->dimensions.x, nearest->dimensions.y, nearest->dimensions.z), 0.01))
        best = std::min(best, Eigen::AngleAxisd(b.linear().transpose() * a.linear() * s).angle());
      trans.push_back(best_d);
      rot.push_back(best * 180.0 / M_PI);
    }
  }
  int n_cuboids = 0, n_partial = 0, n_frames = 0;
  for (const auto& fit : g_cuboids.snapshot())
  {
    ++n_frames;
    for (const sp::Cuboid& c : fit->cuboids) n_cuboids += 1, n_partial += c.partial ? 1 : 0;
  }
  std::printf("%d cuboid messages, %d cuboids (%d partial), %zu ground-truth frames\n", n_frames, n_cuboids, n_partial,
              truth.size());
  ASSERT_GE(trans.size(), 15u);
  std::sort(trans.begin(), trans.end());
  std::sort(rot.begin(), rot.end());
  std::printf(
      "chain through DepthSegmenter masks vs ground truth over %zu whole fits: median %.1f mm, %.2f deg; "
      "%d of another class, %d unknown\n",
      trans.size(), trans[trans.size() / 2] * 1e3, rot[rot.size() / 2], wrong_class, unknown);
  EXPECT_LT(trans[trans.size() / 2], 0.04);
  EXPECT_LT(rot[rot.size() / 2], 2.0);
  // Class from face sizes alone: right in at least 19 of 20 fits (measured 108 of 112 here, the rest a junction box
  // seen at a grazing angle), and named at all in most.
  EXPECT_LE(20 * wrong_class, static_cast<int>(trans.size()));
  EXPECT_LT(unknown, static_cast<int>(trans.size()) / 2);
}

TEST_F(DepthSegmenterChain, TheMapHoldsBothEnclosuresWhereTheyStand)
{
  const auto truth = g_truth_map.snapshot();
  ASSERT_FALSE(truth.empty());
  ASSERT_EQ(truth.back()->cuboids.size(), 2u);
  sp::ListEnclosures srv;
  ASSERT_TRUE(ros::service::waitForService("/perception/enclosure_map/list_enclosures", 5000));
  ASSERT_TRUE(ros::service::call("/perception/enclosure_map/list_enclosures", srv));
  int confirmed = 0;
  for (const sp::Enclosure& e : srv.response.enclosures.enclosures)
  {
    if (!e.confirmed) continue;
    ++confirmed;
    double off = 1e9;
    std::string truth_class;
    for (const sp::Cuboid& t : truth.back()->cuboids)
    {
      const double d = (sp::fromPoseMsg(e.pose.pose).translation() - sp::fromPoseMsg(t.pose.pose).translation()).norm();
      if (d < off) off = d, truth_class = t.class_name;
    }
    std::printf("map: enclosure %u %s seen %u times, %.1f mm from the true %s\n", e.id, e.class_name.c_str(),
                e.times_seen, off * 1e3, truth_class.c_str());
    EXPECT_EQ(e.class_name, truth_class);
    EXPECT_LT(off, 0.05);
  }
  EXPECT_EQ(confirmed, 2);
}

TEST_F(DepthSegmenterChain, TheSegmenterAndTheMapReportTheirHealthOnDiagnostics)
{
  // Each reports once a second; after 8 s of the 10 Hz camera both count what went through, at the camera's rate.
  for (const char* nodelet : {"/perception/depth_segmenter", "/perception/enclosure_map"})
  {
    std::map<std::string, std::string> health = lastStatusValues(g_diagnostics, nodelet);
    ASSERT_FALSE(health.empty()) << nodelet << ": no status";
    const double outputs = std::atof(health["outputs total"].c_str());
    const double inputs = std::atof(health["inputs total"].c_str());
    const double rate = std::atof(health["input rate (Hz)"].c_str());
    std::printf("%s: inputs %.0f, outputs %.0f, %.1f Hz in, level %s\n", nodelet, inputs, outputs, rate,
                health["level"].c_str());
    EXPECT_GT(outputs, 20.0) << nodelet;
    EXPECT_GE(inputs, outputs) << nodelet;
    EXPECT_GT(rate, 0.5) << nodelet;  // 10 Hz; the map's 2 Hz under the sanitizers (the chain is slower there)
    EXPECT_NE(health["level"], std::to_string(diagnostic_msgs::DiagnosticStatus::ERROR)) << nodelet;
  }
}

TEST_F(DepthSegmenterChain, BadCloudsGetOneEmptyResultWithTheirHeader)
{
  ros::NodeHandle bad("/bad");
  ros::Publisher pub = bad.advertise<sensor_msgs::PointCloud2>("points", 2, true);
  ros::WallDuration(1.0).sleep();
  // Not organized (height 1), then all NaN.
  sensor_msgs::PointCloud2 flat;
  flat.header.frame_id = "cam";
  flat.header.stamp = ros::Time(100.0);
  sensor_msgs::PointField f;
  f.datatype = sensor_msgs::PointField::FLOAT32;
  f.count = 1;
  for (const char* name : {"x", "y", "z"})
  {
    f.name = name;
    flat.fields.push_back(f);
    f.offset += 4;
  }
  flat.point_step = 16;
  flat.width = 100;
  flat.height = 1;
  flat.row_step = 1600;
  flat.data.assign(1600, 0);
  pub.publish(flat);
  ros::WallDuration(0.5).sleep();
  sensor_msgs::PointCloud2 nan = flat;
  nan.header.stamp = ros::Time(101.0);
  nan.width = 64;
  nan.height = 48;
  nan.row_step = 64 * 16;
  nan.data.resize(static_cast<std::size_t>(nan.row_step) * nan.height);
  const float q = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i + 4 <= nan.data.size(); i += 4) std::memcpy(&nan.data[i], &q, 4);
  pub.publish(nan);
  ros::WallDuration(1.0).sleep();
  const auto out = g_bad_seg.byStamp();
  ASSERT_EQ(out.count(100.0), 1u);
  EXPECT_TRUE(out.at(100.0)->detections.empty());
  EXPECT_EQ(out.at(100.0)->header.frame_id, "cam");
  ASSERT_EQ(out.count(101.0), 1u);
  EXPECT_TRUE(out.at(101.0)->detections.empty());
  EXPECT_EQ(out.at(101.0)->labels.width, 64u);
  EXPECT_EQ(out.at(101.0)->labels.height, 48u);
  for (int i = 0; i < 30 && g_log.count("no valid point") == 0; ++i) ros::WallDuration(0.1).sleep();
  EXPECT_GE(g_log.count("not organized"), 1);
  EXPECT_GE(g_log.count("no valid point"), 1);
}

TEST_F(DepthSegmenterChain, AMissingCatalogRefusesToLoadAndTheManagerCarriesOn)
{
  EXPECT_FALSE(g_loader->load("/missing/depth_segmenter", "substation_perception/DepthSegmenter", {}, {}));
  for (int i = 0; i < 30 && g_log.count("DepthSegmenter not started") == 0; ++i) ros::WallDuration(0.1).sleep();
  EXPECT_GE(g_log.count("DepthSegmenter not started"), 1);
  // The chain still runs.
  const std::size_t before = g_cuboids.snapshot().size();
  ros::WallDuration(1.0).sleep();
  EXPECT_GT(g_cuboids.snapshot().size(), before);
}
}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rostest_depth_segmenter");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  if (g_loader != nullptr) g_loader->clear();
  ros::shutdown();
  return result;
}
