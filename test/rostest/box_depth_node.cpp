// rostest of the BoxDepth nodelet in an in-process nodelet::Loader: next to the SimulatedCamera (one
// output per input with its stamp, distances close to ground truth, a proximity alert entering when the
// camera comes within the disconnector's clearance and clearing after, with hysteresis), and on
// hand-made bad input (boxes outside the image, zero-size, NaN only, mask of another size, a class not
// in the alert table): a throttled warning naming the topic and problem, a flagged result, others computed.
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>
#include <substation_perception/ProximityAlert.h>

#include "recorder.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace sp = substation_perception;

namespace
{

LogCatcher g_log;

TEST(BoxDepthWithCamera, DistancesAndAlerts)
{
  nodelet::Loader loader(false);
  ros::NodeHandle nh("/depth");
  Recorder<sp::InstanceSegmentation> detections;
  Recorder<sp::ObjectDistanceArray> distances, truth;
  Recorder<sp::ProximityAlert> alerts;
  detections.subscribe(nh, "detections");
  truth.subscribe(nh, "ground_truth/distances");
  alerts.subscribe(nh, "proximity_alerts");
  distances.subscribe(nh, "distances");
  Recorder<diagnostic_msgs::DiagnosticArray> diagnostics;
  diagnostics.subscribe(nh, "/diagnostics");
  ASSERT_TRUE(loader.load("/depth/box_depth", "substation_perception/BoxDepth", ros::M_string(), {}));
  ASSERT_TRUE(loader.load("/depth/simulated_camera", "substation_perception/SimulatedCamera", ros::M_string(), {}));
  // The whole 8 s approach and retreat: the scene's time is the frame count (10 Hz), so wait for the frames, not a
  // fixed time (under the sanitizers the render is slower than the rate).
  const std::size_t frames = 85;
  for (int i = 0; i < 600 && detections.snapshot().size() < frames; ++i) ros::WallDuration(0.05).sleep();
  loader.clear();
  ros::WallDuration(0.3).sleep();

  const auto in = detections.snapshot();
  const auto out = distances.snapshot();
  const auto gt = truth.snapshot();
  ASSERT_GE(in.size(), frames) << "the camera did not finish the approach in 30 s";
  // One output per input, same stamp, one entry per detection (the last frames may be in flight).
  std::map<double, boost::shared_ptr<const sp::InstanceSegmentation>> in_by_stamp;
  for (const auto& m : in) in_by_stamp[m->header.stamp.toSec()] = m;
  std::map<double, boost::shared_ptr<const sp::ObjectDistanceArray>> gt_by_stamp;
  for (const auto& m : gt) gt_by_stamp[m->header.stamp.toSec()] = m;
  EXPECT_GE(out.size() + 2, in.size());
  EXPECT_LE(out.size(), in.size());
  int compared = 0;
  double worst = 0.0;
  for (const auto& o : out)
  {
    const auto it = in_by_stamp.find(o->header.stamp.toSec());
    ASSERT_TRUE(it != in_by_stamp.end()) << "an output without an input of its stamp";
    ASSERT_EQ(o->objects.size(), it->second->detections.size());
    const auto g = gt_by_stamp.find(o->header.stamp.toSec());
    ASSERT_TRUE(g != gt_by_stamp.end());
    for (std::size_t i = 0; i < o->objects.size(); ++i)
    {
      const sp::ObjectDistance& d = o->objects[i];
      EXPECT_EQ(d.id, g->second->objects[i].id);
      if (!d.valid || d.status != "ok" || g->second->objects[i].n_points < 300) continue;  // tiny slivers
      EXPECT_EQ(d.method, "robust_mask");
      const double error = std::abs(d.distance - g->second->objects[i].distance) / g->second->objects[i].distance;
      worst = std::max(worst, error);
      EXPECT_LT(error, 0.02) << d.class_name << " at " << g->second->objects[i].distance << " m";
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
  std::printf("BoxDepth with the camera: %zu inputs, %zu outputs, %d distances compared, worst error %.2f %%\n",
              in.size(), out.size(), compared, 100.0 * worst);

  // Its health on /diagnostics counted those outputs (its last report up to a second, ~10 frames, before the end).
  std::map<std::string, std::string> health = lastStatusValues(diagnostics, "/depth/box_depth");
  ASSERT_FALSE(health.empty()) << "no status of BoxDepth";
  const double reported_in = std::atof(health["inputs total"].c_str());
  const double reported_out = std::atof(health["outputs total"].c_str());
  std::printf("BoxDepth's last status: %.0f inputs, %.0f outputs\n", reported_in, reported_out);
  EXPECT_GE(reported_out + 12.0, static_cast<double>(out.size()));
  EXPECT_LE(reported_out, static_cast<double>(out.size()));
  EXPECT_GE(reported_in, reported_out);

  // The disconnector's alert enters below 1.5 m and clears above 1.7 m, once each: no flicker.
  const auto a = alerts.snapshot();
  ASSERT_GE(a.size(), 2u);
  EXPECT_EQ(a[0]->class_name, "disconnector");
  EXPECT_TRUE(a[0]->active);
  EXPECT_LT(a[0]->distance, 1.5f);
  EXPECT_FALSE(a[1]->active);
  EXPECT_GT(a[1]->distance, 1.7f);
  EXPECT_EQ(a.size(), 2u);
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "PROXIMITY ALERT: disconnector"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "~alerts/transfomer", "unknown class"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "class 'trench' is not in the alert table"));
}

constexpr int kW = 64;
constexpr int kH = 48;

sensor_msgs::PointCloud2Ptr makeCloud(const ros::Time& stamp)
{
  sensor_msgs::PointCloud2Ptr c = boost::make_shared<sensor_msgs::PointCloud2>();
  c->header.stamp = stamp;
  c->header.frame_id = "camera";
  c->width = kW;
  c->height = kH;
  c->point_step = 12;
  c->row_step = 12 * kW;
  const char* names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
  {
    sensor_msgs::PointField f;
    f.name = names[i];
    f.offset = 4 * i;
    f.datatype = sensor_msgs::PointField::FLOAT32;
    f.count = 1;
    c->fields.push_back(f);
  }
  c->data.resize(12 * kW * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
    {
      const bool hole = u < 16 && v < 16;  // NaN only
      const float z = 2.0f;
      float p[3] = {(u - 32) / 60.0f * z, (v - 24) / 60.0f * z, z};
      if (hole) p[0] = p[1] = p[2] = std::numeric_limits<float>::quiet_NaN();
      std::memcpy(&c->data[12 * (v * kW + u)], p, 12);
    }
  return c;
}

sp::Detection det(int id, const std::string& cls, int x, int y, int w, int h)
{
  sp::Detection d;
  d.id = id;
  d.class_name = cls;
  d.score = 0.9f;
  d.roi.x_offset = x;
  d.roi.y_offset = y;
  d.roi.width = w;
  d.roi.height = h;
  return d;
}

TEST(BoxDepthBadParameters, ABadAlertIsRefusedWithItsNameAndTheManagerLives)
{
  // The alert settings were checked after the parameter reading that refuses a nodelet, so a bad one threw past
  // the timer stop that keeps a refused nodelet from taking the manager down (found by the issue 15 audit).
  nodelet::Loader loader(false);
  ros::NodeHandle("/refused/box_depth").setParam("alert_hysteresis", -0.5);
  EXPECT_FALSE(loader.load("/refused/box_depth", "substation_perception/BoxDepth", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "BoxDepth not started", "hysteresis"));
  ros::WallDuration(1.5).sleep();  // the refused nodelet's timers would fire here
  // The manager still loads and runs a good one.
  ASSERT_TRUE(loader.load("/ok/box_depth", "substation_perception/BoxDepth", ros::M_string(), {}));
  EXPECT_TRUE(loader.unload("/ok/box_depth"));
}

TEST(BoxDepthBadInput, FlaggedResultsAndNamedWarnings)
{
  nodelet::Loader loader(false);
  ros::NodeHandle nh("/bad");
  Recorder<sp::ObjectDistanceArray> distances;
  distances.subscribe(nh, "distances");
  ros::Publisher cloud_pub = nh.advertise<sensor_msgs::PointCloud2>("points", 5);
  ros::Publisher det_pub = nh.advertise<sp::InstanceSegmentation>("detections", 5);
  ASSERT_TRUE(loader.load("/bad/box_depth", "substation_perception/BoxDepth", ros::M_string(), {}));
  for (int i = 0; i < 50 && (cloud_pub.getNumSubscribers() == 0 || det_pub.getNumSubscribers() == 0); ++i)
    ros::WallDuration(0.1).sleep();
  ASSERT_GT(det_pub.getNumSubscribers(), 0u);

  for (int frame = 0; frame < 2; ++frame)
  {
    const ros::Time stamp = ros::Time::now();
    sp::InstanceSegmentationPtr seg = boost::make_shared<sp::InstanceSegmentation>();
    seg->header.stamp = stamp;
    seg->detections = {det(1, "disconnector", 30, 20, 20, 20), det(2, "disconnector", 100, 10, 10, 10),
                       det(3, "disconnector", 40, 30, 0, 5), det(4, "disconnector", 0, 0, 16, 16),
                       det(5, "trench", 50, 30, 30, 30)};
    if (frame == 1)  // a mask of another size than the cloud
    {
      seg->labels.width = kW / 2;
      seg->labels.height = kH;
      seg->labels.encoding = sensor_msgs::image_encodings::MONO8;
      seg->labels.step = kW / 2;
      seg->labels.data.assign(kW / 2 * kH, 1);
    }
    cloud_pub.publish(makeCloud(stamp));
    det_pub.publish(seg);
    ros::WallDuration(0.5).sleep();
  }
  const auto out = distances.snapshot();
  ASSERT_EQ(out.size(), 2u);
  const std::vector<std::string> expected = {"ok", "outside_image", "zero_size", "no_valid_points", "clipped"};
  for (std::size_t f = 0; f < 2; ++f)
  {
    ASSERT_EQ(out[f]->objects.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i)
    {
      const std::string want = (f == 1 && (i == 0 || i == 4)) ? "mask_size_mismatch" : expected[i];
      EXPECT_EQ(out[f]->objects[i].status, want) << "frame " << f << " detection " << i;
    }
    EXPECT_TRUE(out[f]->objects[0].valid);
    EXPECT_NEAR(out[f]->objects[0].position.z, 2.0, 1e-3);
    EXPECT_TRUE(out[f]->objects[4].valid);
    EXPECT_FALSE(out[f]->objects[1].valid);
    EXPECT_FALSE(out[f]->objects[2].valid);
    EXPECT_FALSE(out[f]->objects[3].valid);
    EXPECT_EQ(out[f]->objects[4].clearance, 0.0f);
    EXPECT_EQ(out[f]->objects[0].clearance, 1.5f);
  }
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "detections: id 2", "outside_image"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "detections: id 3", "zero_size"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "detections: id 4", "no_valid_points"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "detections: id 5", "clipped"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "detections: label image 32x48 differs from the cloud's 64x48"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "class 'trench' is not in the alert table"));
  EXPECT_EQ(g_log.count("detections: id 2 (disconnector): outside_image"), 1);  // throttled: once, not per frame
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "box_depth_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  g_log.start();
  ros::WallDuration(0.3).sleep();  // let the /rosout subscription connect
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}
