// rostest of the cuboid chain's wiring, all nodelets in this process's nodelet::Loader (one manager).
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/common/conversions.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/FaceArray.h>
#include <substation_perception/FitCuboids.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/RectangleArray.h>
#include <substation_perception/SegmentArray.h>

#include "cuboid_errors.h"
#include "recorder.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_broadcaster.h>

#include <boost/make_shared.hpp>

#include <algorithm>
#include <cmath>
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
Recorder<sp::InstanceSegmentation> g_seg;
Recorder<sp::SegmentArray> g_segments;
Recorder<sp::FaceArray> g_faces;
Recorder<sp::RectangleArray> g_rects;
Recorder<sp::CuboidArray> g_cuboids, g_truth;
Recorder<diagnostic_msgs::DiagnosticArray> g_diagnostics;

/// The statuses named `name` (e.g. "/perception/mask_crop: MaskCrop") on /diagnostics so far.
std::vector<diagnostic_msgs::DiagnosticStatus> statusesOf(const std::string& name)
{
  std::vector<diagnostic_msgs::DiagnosticStatus> out;
  for (const auto& a : g_diagnostics.snapshot())
    for (const auto& s : a->status)
      if (s.name == name) out.push_back(s);
  return out;
}

std::string valueOf(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key)
{
  for (const auto& kv : s.values)
    if (kv.key == key) return kv.value;
  return "";
}

void load(const std::string& name, const std::string& type)
{
  ASSERT_TRUE(g_loader->load(name, "substation_perception/" + type, ros::M_string(), {})) << name;
}

class CuboidChain : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    g_log.start();
    // DEBUG for our loggers: every stage logs the address of the cloud it received.
    if (ros::console::set_logger_level(ROSCONSOLE_DEFAULT_NAME, ros::console::levels::Debug))
      ros::console::notifyLoggerLevelsChanged();
    ros::NodeHandle cam("/camera"), per("/perception");
    ros::NodeHandle("/perception/mask_crop").setParam("lazy", true);
#ifdef __SANITIZE_ADDRESS__
    // The sanitizers make the render ~5 times slower (a median of 101-106 ms, over the 100 ms of "slow"): speed is the
    // benchmarks' business, these tests want every other health figure OK.
    for (const char* name : {"/camera/simulated_camera", "/perception/mask_crop", "/perception/plane_segmentation",
                             "/perception/axis_search", "/perception/cuboid_pose"})
      ros::NodeHandle(name).setParam("diagnostics_slow_ms", 1000.0);
#endif
    // 4 worker threads, as demo.launch's manager: with one a core (Loader(false)) a stage's callback can wait behind
    // the camera's render on the same thread, and under the sanitizers (a render of 50 ms and more) the next frame
    // superseded it (a counted drop these tests do not expect at 10 Hz). The loader's services go to ~loader.
    ros::NodeHandle loader_nh("~loader");
    loader_nh.setParam("num_worker_threads", 4);
    g_loader = new nodelet::Loader(loader_nh);
    // Stages see /camera/points and /camera/segmentation as points / segmentation through the remaps.
    ros::M_string remap = {{"/perception/points", "/camera/points"},
                           {"/perception/segmentation", "/camera/segmentation"}};
    for (const char* stage : {"MaskCrop", "PlaneSegmentation", "AxisSearch", "CuboidPose", "FitCuboidsServer"})
    {
      static const std::map<std::string, std::string> names = {{"MaskCrop", "mask_crop"},
                                                               {"PlaneSegmentation", "plane_segmentation"},
                                                               {"AxisSearch", "axis_search"},
                                                               {"CuboidPose", "cuboid_pose"},
                                                               {"FitCuboidsServer", "fit_cuboids_server"}};
      ASSERT_TRUE(
          g_loader->load("/perception/" + names.at(stage), std::string("substation_perception/") + stage, remap, {}));
    }
    g_cloud.subscribe(cam, "points");
    g_seg.subscribe(cam, "segmentation");
    g_truth.subscribe(cam, "ground_truth/cuboids");
    g_segments.subscribe(per, "segments");
    g_faces.subscribe(per, "faces");
    g_rects.subscribe(per, "rectangles");
    g_cuboids.subscribe(per, "cuboids");
    g_diagnostics.subscribe(per, "/diagnostics", 1000);
    ASSERT_TRUE(g_loader->load("/perception/latency_probe", "substation_perception/LatencyProbe",
                               {{"/perception/points", "/camera/points"}}, {}));
    load("/camera/simulated_camera", "SimulatedCamera");
    ros::WallDuration(6.0).sleep();  // ~60 frames at 10 Hz
  }
};

TEST_F(CuboidChain, EveryAcceptedInputYieldsExactlyOneOutputPerStage)
{
  const auto clouds = g_cloud.snapshot();
  ASSERT_GE(clouds.size(), 20u);
  const auto segments = g_segments.byStamp();
  const auto faces = g_faces.byStamp();
  const auto rects = g_rects.byStamp();
  const auto cuboids = g_cuboids.byStamp();
  EXPECT_EQ(g_segments.snapshot().size(), segments.size()) << "two segment messages for one stamp";
  EXPECT_EQ(g_cuboids.snapshot().size(), cuboids.size()) << "two cuboid messages for one stamp";
  int complete = 0;
  // The first frames may predate the lazy subscriptions, the last may still be in flight.
  for (std::size_t i = 3; i + 3 < clouds.size(); ++i)
  {
    const double t = clouds[i]->header.stamp.toSec();
    EXPECT_EQ(segments.count(t), 1u) << "no segments for " << t;
    EXPECT_EQ(faces.count(t), 1u) << "no faces for " << t;
    EXPECT_EQ(rects.count(t), 1u) << "no rectangles for " << t;
    EXPECT_EQ(cuboids.count(t), 1u) << "no cuboids for " << t;
    if (cuboids.count(t)) ++complete;
  }
  EXPECT_GE(complete, 10);
  for (const auto& kv : segments) EXPECT_EQ(kv.second->cloud_width * kv.second->cloud_height, 640u * 480u);
}

TEST_F(CuboidChain, EveryStageReportsItsHealthOnDiagnostics)
{
  // Each nodelet publishes its status once a second; after 6 s of the 10 Hz camera the chain's are OK and count
  // what went through.
  for (const char* name : {"/perception/mask_crop: MaskCrop", "/perception/plane_segmentation: PlaneSegmentation",
                           "/perception/axis_search: AxisSearch", "/perception/cuboid_pose: CuboidPose",
                           "/camera/simulated_camera: SimulatedCamera"})
  {
    const auto statuses = statusesOf(name);
    ASSERT_GE(statuses.size(), 3u) << name;
    const diagnostic_msgs::DiagnosticStatus& last = statuses.back();
    EXPECT_EQ(last.level, diagnostic_msgs::DiagnosticStatus::OK) << name << ": " << last.message;
    const double in = std::atof(valueOf(last, "input rate (Hz)").c_str());
    const double out = std::atof(valueOf(last, "output rate (Hz)").c_str());
    EXPECT_GT(out, 5.0) << name;
    EXPECT_NEAR(in, out, 2.5) << name;
    EXPECT_EQ(valueOf(last, "dropped total"), "0") << name;
    EXPECT_GT(std::atof(valueOf(last, "outputs total").c_str()), 20.0) << name;
    std::printf("%s: %s, %s / %s Hz, median %s ms\n", name, last.message.c_str(),
                valueOf(last, "input rate (Hz)").c_str(), valueOf(last, "output rate (Hz)").c_str(),
                valueOf(last, "processing median (ms)").c_str());
  }
  // The service is not stale for being uncalled.
  const auto server = statusesOf("/perception/fit_cuboids_server: FitCuboidsServer");
  ASSERT_FALSE(server.empty());
  EXPECT_EQ(server.back().level, diagnostic_msgs::DiagnosticStatus::OK) << server.back().message;
}

TEST_F(CuboidChain, RosdiagnosticShowsEveryStageAsTheOperatorReadsIt)
{
  // scripts/health (Debian's rosdiagnostic) following /diagnostics for 6 s: each stage's status with its figures. The
  // sanitizers' runtimes stay out of the child (the script's tools need none).
  const std::string command = "env -u LD_PRELOAD PYTHONUNBUFFERED=1 timeout 6 " + std::string(SP_SOURCE_DIR) +
                              "/scripts/health -f -d --nocolor 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  ::pclose(pipe);
  for (const char* line :
       {"[  OK   ] /perception/mask_crop: MaskCrop - ok", "[  OK   ] /perception/axis_search: AxisSearch - ok",
        "[  OK   ] /perception/cuboid_pose: CuboidPose - ok",
        "[  OK   ] /camera/simulated_camera: SimulatedCamera - ok", "    hardware_id: /perception/plane_segmentation",
        "    - outputs total: "})
    EXPECT_NE(text.find(line), std::string::npos) << "no '" << line << "' in:\n" << text.substr(0, 3000);
}

TEST_F(CuboidChain, LatencyProbeMatchesEveryCloudToItsCuboids)
{
  const auto statuses = statusesOf("/perception/latency_probe");
  ASSERT_GE(statuses.size(), 3u);
  const diagnostic_msgs::DiagnosticStatus& last = statuses.back();
  EXPECT_EQ(last.level, diagnostic_msgs::DiagnosticStatus::OK) << last.message;
  const auto figure = [&](const std::string& key)
  { return std::atof(valueOf(last, "points->cuboids " + key).c_str()); };
  const double inputs = figure("inputs total"), answered = figure("answered total"), lost = figure("lost total");
  std::printf("latency probe: %.0f clouds, %.0f answered, %.0f lost; p50 %.1f ms, p99 %.1f ms, max %.1f ms\n", inputs,
              answered, lost, figure("p50 total (ms)"), figure("p99 total (ms)"), figure("max total (ms)"));
  EXPECT_GE(inputs, 30.0);
  EXPECT_GE(answered, inputs - 3.0);  // the last may be in flight
  EXPECT_LE(answered + lost, inputs);
  EXPECT_EQ(figure("outputs without input total"), 0.0);
  EXPECT_GT(figure("p50 total (ms)"), 0.0);
  EXPECT_LE(figure("p50 total (ms)"), figure("p99 total (ms)"));
  EXPECT_LE(figure("p99 total (ms)"), figure("max total (ms)"));
  // Nothing publishes distances here: the probe leaves that output out instead of reporting every cloud lost.
  EXPECT_EQ(valueOf(last, "points->distances inputs total"), "");
}

TEST_F(CuboidChain, FittedCuboidsMatchTheGroundTruth)
{
  std::vector<double> trans, rot;
  wholeFitErrors(g_cuboids.snapshot(), g_truth.byStamp(), &trans, &rot);
  ASSERT_GE(trans.size(), 20u);
  std::printf("chain vs ground truth over %zu whole fits: median %.1f mm, %.2f deg\n", trans.size(),
              trans[trans.size() / 2] * 1e3, rot[rot.size() / 2]);
  EXPECT_LT(trans[trans.size() / 2], 0.02);
  EXPECT_LT(rot[rot.size() / 2], 2.0);
}

TEST_F(CuboidChain, EveryStageReadsTheCloudTheCameraPublished)
{
  // The camera's pointer, as seen by a subscriber in this manager (the simulated camera test shows
  // that this is the published object), against the address each stage logs at DEBUG.
  std::map<std::string, const void*> by_stamp;
  char key[64];
  for (const auto& c : g_cloud.snapshot())
  {
    std::snprintf(key, sizeof(key), "%.6f", c->header.stamp.toSec());
    by_stamp[key] = c.get();
  }
  std::map<std::string, int> checked;
  for (const auto& l : g_log.snapshot())
  {
    void* p = nullptr;
    char stage[64], stamp[64];
    if (std::sscanf(l->msg.c_str(), "%63[^:]: received cloud %p stamp %63s", stage, &p, stamp) != 3) continue;
    const auto it = by_stamp.find(stamp);
    if (it == by_stamp.end()) continue;
    EXPECT_EQ(it->second, p) << stage << " got a copy of the cloud of " << stamp;
    ++checked[stage];
  }
  EXPECT_EQ(checked.size(), 3u) << "MaskCrop, PlaneSegmentation and AxisSearch should each report";
  for (const auto& kv : checked) EXPECT_GE(kv.second, 10) << kv.first;
}

TEST_F(CuboidChain, ServiceGivesTheSameCuboidsAsTheTopics)
{
  ros::NodeHandle nh;
  ros::ServiceClient client = nh.serviceClient<sp::FitCuboids>("/perception/fit_cuboids");
  ASSERT_TRUE(client.waitForExistence(ros::Duration(5.0)));
  const auto clouds = g_cloud.byStamp();
  const auto segs = g_seg.byStamp();
  const auto cuboids = g_cuboids.byStamp();
  int compared = 0;
  for (const auto& kv : cuboids)
  {
    if (!clouds.count(kv.first) || !segs.count(kv.first) || compared >= 5) continue;
    sp::FitCuboids srv;
    srv.request.cloud = *clouds.at(kv.first);
    srv.request.segmentation = *segs.at(kv.first);
    ASSERT_TRUE(client.call(srv));
    EXPECT_EQ(srv.response.status.size(), srv.request.segmentation.detections.size());
    EXPECT_EQ(srv.response.cuboids.header.stamp, srv.request.cloud.header.stamp);
    ASSERT_EQ(srv.response.cuboids.cuboids.size(), kv.second->cuboids.size());
    for (std::size_t i = 0; i < kv.second->cuboids.size(); ++i)
    {
      const auto& a = srv.response.cuboids.cuboids[i].pose.pose.position;
      const auto& b = kv.second->cuboids[i].pose.pose.position;
      EXPECT_EQ(srv.response.cuboids.cuboids[i].id, kv.second->cuboids[i].id);
      // The service fits each call alone; CuboidPose's track may have picked the face of an undecided fit.
      EXPECT_FALSE(srv.response.cuboids.cuboids[i].face_from_track);
      if (kv.second->cuboids[i].face_from_track) continue;
      EXPECT_NEAR(a.x, b.x, 1e-3);
      EXPECT_NEAR(a.y, b.y, 1e-3);
      EXPECT_NEAR(a.z, b.z, 1e-3);
    }
    ++compared;
  }
  EXPECT_GE(compared, 3);
}

// ------------------------------------------------------------------------------------------------ bad input
// A second chain in /bad, fed by hand. Each bad input must give a throttled warning naming the topic
// and the problem, an output with the input's stamp, and the chain must keep running.

class BadInput : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    for (const char* s : {"mask_crop", "plane_segmentation", "axis_search"})
      ros::NodeHandle(std::string("/bad/") + s).setParam("lazy", false);
    load("/bad/mask_crop", "MaskCrop");
    load("/bad/plane_segmentation", "PlaneSegmentation");
    load("/bad/axis_search", "AxisSearch");
    load("/bad/cuboid_pose", "CuboidPose");
    ros::NodeHandle nh("/bad");
    points_ = nh.advertise<sensor_msgs::PointCloud2>("points", 5);
    seg_ = nh.advertise<sp::InstanceSegmentation>("segmentation", 5);
    segments_.subscribe(nh, "segments");
    cuboids_.subscribe(nh, "cuboids");
    ros::WallDuration(1.0).sleep();
    const auto clouds = g_cloud.snapshot();
    const auto segs = g_seg.byStamp();
    for (auto it = clouds.rbegin(); it != clouds.rend(); ++it)
      if (segs.count((*it)->header.stamp.toSec()))
      {
        good_cloud_ = **it;
        good_seg_ = *segs.at((*it)->header.stamp.toSec());
        if (good_seg_.detections.size() >= 2) break;
      }
  }

  /// Publishes a pair with a fresh stamp; returns the segments output for it (nullptr when none came).
  sp::SegmentArrayConstPtr feed(sensor_msgs::PointCloud2 cloud, sp::InstanceSegmentation seg,
                                ros::Time stamp = ros::Time(0))
  {
    if (stamp.isZero()) stamp = next_stamp_ = next_stamp_ + ros::Duration(0.1);
    cloud.header.stamp = seg.header.stamp = seg.labels.header.stamp = stamp;
    points_.publish(cloud);
    seg_.publish(seg);
    for (int i = 0; i < 100; ++i)
    {
      const auto got = segments_.byStamp();
      if (got.count(stamp.toSec())) return got.at(stamp.toSec());
      ros::WallDuration(0.02).sleep();
    }
    return nullptr;
  }

  void expectStillRunning()
  {
    const auto out = feed(good_cloud_, good_seg_);
    ASSERT_TRUE(out != nullptr) << "the chain stopped";
    int ok = 0;
    for (const auto& s : out->segments) ok += s.status.empty() ? 1 : 0;
    EXPECT_GT(ok, 0) << "a good frame after the bad one gives no segment";
  }

  static sensor_msgs::PointCloud2 good_cloud_;
  static sp::InstanceSegmentation good_seg_;
  static ros::Publisher points_, seg_;
  static Recorder<sp::SegmentArray> segments_;
  static Recorder<sp::CuboidArray> cuboids_;
  static ros::Time next_stamp_;
};
sensor_msgs::PointCloud2 BadInput::good_cloud_;
sp::InstanceSegmentation BadInput::good_seg_;
ros::Publisher BadInput::points_, BadInput::seg_;
Recorder<sp::SegmentArray> BadInput::segments_;
Recorder<sp::CuboidArray> BadInput::cuboids_;
ros::Time BadInput::next_stamp_(1000.0);

TEST_F(BadInput, GoodFrameIsFitted)
{
  ASSERT_GE(good_seg_.detections.size(), 2u);
  expectStillRunning();
  ros::WallDuration(0.5).sleep();
  bool fitted = false;
  for (const auto& c : cuboids_.snapshot()) fitted = fitted || !c->cuboids.empty();
  EXPECT_TRUE(fitted);
}

TEST_F(BadInput, UnorganizedCloud)
{
  sensor_msgs::PointCloud2 c = good_cloud_;
  c.width = c.width * c.height;
  c.height = 1;
  c.row_step = c.width * c.point_step;
  const auto out = feed(c, good_seg_);
  ASSERT_TRUE(out != nullptr);
  EXPECT_TRUE(out->segments.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "points:", "not organized"));
  expectStillRunning();
}

TEST_F(BadInput, CloudWithoutZ)
{
  sensor_msgs::PointCloud2 c = good_cloud_;
  c.fields[2].name = "intensity";
  const auto out = feed(c, good_seg_);
  ASSERT_TRUE(out != nullptr);
  EXPECT_TRUE(out->segments.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "points:", "'z' missing"));
  expectStillRunning();
}

TEST_F(BadInput, LabelImageOfAnotherSize)
{
  sp::InstanceSegmentation s = good_seg_;
  s.labels.width /= 2;
  s.labels.height /= 2;
  s.labels.step /= 2;
  s.labels.data.resize(s.labels.step * s.labels.height);
  const auto out = feed(good_cloud_, s);
  ASSERT_TRUE(out != nullptr);
  EXPECT_TRUE(out->segments.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "segmentation:", "differs from the cloud"));
  // The operator sees it on /diagnostics too: the stage's next status is WARN and names the problem.
  bool warned = false;
  for (int i = 0; i < 40 && !warned; ++i, ros::WallDuration(0.1).sleep())
    for (const auto& st : statusesOf("/bad/mask_crop: MaskCrop"))
      warned = warned || (st.level == diagnostic_msgs::DiagnosticStatus::WARN &&
                          st.message.find("differs from the cloud") != std::string::npos);
  EXPECT_TRUE(warned) << "no WARN status of /bad/mask_crop naming the label image's size";
  expectStillRunning();
}

TEST_F(BadInput, LabelImageOfAnotherEncoding)
{
  sp::InstanceSegmentation s = good_seg_;
  s.labels.encoding = "rgb8";
  const auto out = feed(good_cloud_, s);
  ASSERT_TRUE(out != nullptr);
  EXPECT_TRUE(out->segments.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "segmentation:", "rgb8"));
  expectStillRunning();
}

TEST_F(BadInput, InstanceProblemsGiveAnEmptySegmentAndTheOthersAreStillCropped)
{
  sp::InstanceSegmentation s = good_seg_;
  sp::Detection missing = s.detections[0];
  missing.id = 999;
  missing.roi = sensor_msgs::RegionOfInterest();
  sp::Detection duplicate = s.detections[0];
  sp::Detection unknown = s.detections[1];
  unknown.class_name = "flux_capacitor";
  s.detections = {s.detections[0], missing, duplicate, unknown};
  const auto out = feed(good_cloud_, s);
  ASSERT_TRUE(out != nullptr);
  ASSERT_EQ(out->segments.size(), 4u);
  EXPECT_EQ(out->segments[0].status, "");
  EXPECT_NE(out->segments[1].status.find("id_missing"), std::string::npos) << out->segments[1].status;
  EXPECT_NE(out->segments[2].status.find("duplicate"), std::string::npos) << out->segments[2].status;
  EXPECT_EQ(out->segments[3].status, "");  // an unknown class is still cropped; CuboidPose gives its face
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "segmentation:", "999"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "rectangles:", "flux_capacitor"));
}

TEST_F(BadInput, AllNanSegmentEmptyMaskAndWholeImageMask)
{
  // id 1: its points NaN; id 2: no pixels; id 3 ... whole image: separate frame
  sensor_msgs::PointCloud2 c = good_cloud_;
  sp::InstanceSegmentation s = good_seg_;
  const std::uint16_t target = s.detections[0].id;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < static_cast<std::size_t>(c.width) * c.height; ++i)
  {
    std::uint16_t l;
    std::memcpy(&l, &s.labels.data[2 * i], 2);
    if (l == target)
      for (int k = 0; k < 3; ++k) std::memcpy(&c.data[i * c.point_step + 4 * k], &nan, 4);
  }
  sp::Detection empty = s.detections[1];
  empty.id = 77;  // listed, but no pixel carries it
  s.detections = {s.detections[0], empty};
  auto out = feed(c, s);
  ASSERT_TRUE(out != nullptr);
  ASSERT_EQ(out->segments.size(), 2u);
  EXPECT_NE(out->segments[0].status.find("all_invalid"), std::string::npos) << out->segments[0].status;
  EXPECT_FALSE(out->segments[1].status.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "segmentation:", "all_invalid"));

  sp::InstanceSegmentation whole = good_seg_;
  for (std::size_t i = 0; i < whole.labels.data.size(); i += 2)
  {
    whole.labels.data[i] = 5;
    whole.labels.data[i + 1] = 0;
  }
  whole.detections.resize(1);
  whole.detections[0].id = 5;
  whole.detections[0].roi = sensor_msgs::RegionOfInterest();
  out = feed(good_cloud_, whole);
  ASSERT_TRUE(out != nullptr);
  ASSERT_EQ(out->segments.size(), 1u);
  EXPECT_NE(out->segments[0].status.find("full_mask"), std::string::npos) << out->segments[0].status;
  expectStillRunning();
}

TEST_F(BadInput, StampsOutOfOrder)
{
  const auto first = feed(good_cloud_, good_seg_);
  ASSERT_TRUE(first != nullptr);
  const ros::Time older = first->header.stamp - ros::Duration(0.05);
  const auto out = feed(good_cloud_, good_seg_, older);
  ASSERT_TRUE(out != nullptr) << "an out-of-order input must still give an (empty) output";
  EXPECT_TRUE(out->segments.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "points:", "out of order"));
  expectStillRunning();
}

// ------------------------------------------------------------------------------------------------ track
// A third CuboidPose in /track, fed rectangles by hand: a cabinet's side seen whole, then cut by the image border
// to a width that its front fits too. The second frame's face comes from the first's (the track).

/// The rectangle of the box's -x face (box at R, t in the camera frame; catalog cabinet_large 0.8 x 0.6 x 2.0),
/// `seen` of its 0.6 m width from its -y edge, the rest cut by the image border.
sp::core::FaceRectangle sideOfCabinet(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double seen)
{
  sp::core::FaceRectangle r;
  r.normal = -R.col(0);
  r.axis_u = R.col(2);                  // the 2.0 m height
  r.axis_v = r.normal.cross(r.axis_u);  // box +y
  r.center = t - 0.4 * R.col(0) + (0.5 * seen - 0.3) * R.col(1);
  r.extents = Eigen::Vector2d(2.0, seen);
  const Eigen::Vector3d hu = 1.0 * r.axis_u, hv = 0.5 * seen * r.axis_v;
  r.key_points = {{r.center + hu, r.center - hu, r.center + hv, r.center - hv, r.center}};
  r.corners = {{r.center + hu + hv, r.center - hu + hv, r.center - hu - hv, r.center + hu - hv}};
  r.side_support = {{100, 100, 100, 100}};
  if (seen < 0.6)
  {
    r.side_cut[sp::core::kSideVPlus] = true;
    r.side_bound[sp::core::kSideVPlus] = sp::core::Bound::kBorder;
  }
  r.edge_rms = 0.002;
  r.plane_rms = 0.003;
  r.n_inliers = 20000;
  r.pixel_size_m = 0.004;
  r.fill_ratio = 0.97;
  return r;
}

// A camera frame of its own: the simulated camera's tf names camera_color_optical_frame too.
const char* const kTrackCamera = "track_camera_optical_frame";

sp::CuboidConstPtr fitRectangles(ros::Publisher& pub, Recorder<sp::CuboidArray>& out, std::uint16_t id,
                                 const sp::core::FaceRectangle& face, const ros::Time& stamp)
{
  sp::RectangleArray msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = kTrackCamera;
  sp::ObjectRectangles obj;
  obj.id = id;
  obj.class_name = "cabinet_large";
  obj.rectangles.push_back(sp::toFaceRectangleMsg(face));
  msg.objects.push_back(obj);
  pub.publish(msg);
  for (int i = 0; i < 100; ++i)
  {
    const auto got = out.byStamp();
    if (got.count(stamp.toSec()))
    {
      const sp::CuboidArrayConstPtr& a = got.at(stamp.toSec());
      if (a->cuboids.size() != 1u) return nullptr;
      return sp::CuboidConstPtr(a, &a->cuboids[0]);
    }
    ros::WallDuration(0.02).sleep();
  }
  return nullptr;
}

double rotationErrorDeg(const sp::Cuboid& c, const Eigen::Matrix3d& R)
{
  const Eigen::Matrix3d est = sp::fromPoseMsg(c.pose.pose).linear();
  double best = 180.0;
  for (const Eigen::Matrix3d& s : sp::core::boxSymmetries(Eigen::Vector3d(0.8, 0.6, 2.0), 1e-9))
    best = std::min(best, Eigen::AngleAxisd(Eigen::Matrix3d(R.transpose() * est * s)).angle() * 180.0 / M_PI);
  return best;
}

TEST(BadParameters, CuboidPoseRefusesAQueueOfNoneAndANegativeTrackTimeout)
{
  for (const char* ns : {"/refused_queue/cuboid_pose", "/refused_track/cuboid_pose"})
    ros::NodeHandle(ns).setParam("catalog_file", std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
  ros::NodeHandle("/refused_queue/cuboid_pose").setParam("queue_size", 0);
  ros::NodeHandle("/refused_track/cuboid_pose").setParam("track_timeout", -1.0);
  EXPECT_FALSE(g_loader->load("/refused_queue/cuboid_pose", "substation_perception/CuboidPose", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "CuboidPose not started", "queue_size"));
  EXPECT_FALSE(g_loader->load("/refused_track/cuboid_pose", "substation_perception/CuboidPose", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "CuboidPose not started", "track_timeout"));
}

TEST(BadParameters, EveryChainStageAndTheMapRefuseABadParameterNamingIt)
{
  // One bad parameter each: the nodelet is refused with one error that names the parameter as the user set it
  // (before, the chain's named the core's field: upright_tolerance_deg, mask_erode_px, depth_gap_m); this process's
  // loader (the manager) carries on.
  struct Case
  {
    const char* ns;
    const char* type;
    const char* param;
    double value;
    const char* says;
  };
  const std::string catalog = std::string(SP_SOURCE_DIR) + "/config/catalog.yaml";
  for (const Case& c :
       {Case{"/refused_mc/mask_crop", "MaskCrop", "depth_gap", -1.0, "depth_gap: must be positive"},
        Case{"/refused_ps/plane_segmentation", "PlaneSegmentation", "max_planes", 4, "max_planes: must be 1, 2 or 3"},
        Case{"/refused_as/axis_search", "AxisSearch", "erode_px", -1, "erode_px: must be >= 0"},
        Case{"/refused_cp/cuboid_pose", "CuboidPose", "upright_tolerance", 60.0,
             "upright_tolerance: must be in (0, 45]"},
        Case{"/refused_fc/fit_cuboids_server", "FitCuboidsServer", "partial_tolerance", 2.0,
             "partial_tolerance: must be in (0, 1)"},
        Case{"/refused_em/enclosure_map", "EnclosureMap", "confirm_sightings", 0, "confirm_sightings: must be >= 1"}})
  {
    ros::NodeHandle pnh(c.ns);
    pnh.setParam("catalog_file", catalog);
    if (std::string(c.param) == "max_planes" || std::string(c.param) == "erode_px" ||
        std::string(c.param) == "confirm_sightings")
      pnh.setParam(c.param, static_cast<int>(c.value));
    else
      pnh.setParam(c.param, c.value);
    EXPECT_FALSE(g_loader->load(c.ns, std::string("substation_perception/") + c.type, ros::M_string(), {})) << c.type;
    EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, std::string(c.type) + " not started", c.says))
        << c.type << " did not say '" << c.says << "'";
  }
}

TEST(BadParameters, LatencyProbeRefusesANonPositiveTimeoutOrWarnP99)
{
  ros::NodeHandle("/refused/latency_probe").setParam("timeout", 0.0);
  EXPECT_FALSE(g_loader->load("/refused/latency_probe", "substation_perception/LatencyProbe", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "LatencyProbe not started", "~timeout (0 s)"));
  ros::NodeHandle("/refused_p99/latency_probe").setParam("warn_p99_ms", -1.0);
  EXPECT_FALSE(g_loader->load("/refused_p99/latency_probe", "substation_perception/LatencyProbe", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "LatencyProbe not started", "~warn_p99_ms (-1)"));
}

TEST(Track, AnEarlierWholeViewPicksTheFaceOfACutOne)
{
  load("/track/cuboid_pose", "CuboidPose");
  ros::NodeHandle nh("/track");
  ros::Publisher pub = nh.advertise<sp::RectangleArray>("rectangles", 5);
  Recorder<sp::CuboidArray> cuboids;
  cuboids.subscribe(nh, "cuboids");
  ros::WallDuration(1.0).sleep();
  // Box z up (camera -y), its -x face towards the camera; 3 m ahead.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitZ();   // box x away from the camera: its -x face looks at it
  R.col(2) = -Eigen::Vector3d::UnitY();  // box z up
  R.col(1) = R.col(2).cross(R.col(0));
  const Eigen::Vector3d t(0.2, 0.0, 3.4);
  const ros::Time t0(2000.0);

  const sp::CuboidConstPtr whole = fitRectangles(pub, cuboids, 7, sideOfCabinet(R, t, 0.6), t0);
  ASSERT_TRUE(whole != nullptr);
  EXPECT_TRUE(whole->decided);
  EXPECT_FALSE(whole->face_from_track);
  EXPECT_LT(rotationErrorDeg(*whole, R), 0.01);

  const sp::CuboidConstPtr cut = fitRectangles(pub, cuboids, 7, sideOfCabinet(R, t, 0.3), t0 + ros::Duration(0.1));
  ASSERT_TRUE(cut != nullptr);
  EXPECT_TRUE(cut->partial);
  EXPECT_TRUE(cut->face_from_track);
  EXPECT_TRUE(cut->decided);
  EXPECT_LT(rotationErrorDeg(*cut, R), 0.01) << cut->face;
  EXPECT_LT((sp::fromPoseMsg(cut->pose.pose).translation() - t).norm(), 1e-3);
  EXPECT_EQ(cut->box_bounds.size(), 6u);

  // Another id seen only cut: nothing to go by, the frame's own guess (the larger front), not decided.
  const sp::CuboidConstPtr alone = fitRectangles(pub, cuboids, 8, sideOfCabinet(R, t, 0.3), t0 + ros::Duration(0.2));
  ASSERT_TRUE(alone != nullptr);
  EXPECT_FALSE(alone->face_from_track);
  EXPECT_FALSE(alone->decided);
  EXPECT_GT(rotationErrorDeg(*alone, R), 45.0);

  // Past ~track_timeout (1 s) the track is gone: a cut view alone again.
  const sp::CuboidConstPtr late = fitRectangles(pub, cuboids, 7, sideOfCabinet(R, t, 0.3), t0 + ros::Duration(2.0));
  ASSERT_TRUE(late != nullptr);
  EXPECT_FALSE(late->face_from_track);
}

TEST(Track, WithUpFrameTheTrackFollowsTheCameraTurningAway)
{
  // With ~up_frame (map) the track is kept in the map frame: between the two frames the camera turns 50 deg about
  // the vertical, so that in the camera frame the box's earlier pose is nearer the wrong face than the right one.
  load("/track_tf/cuboid_pose", "CuboidPose");
  ros::NodeHandle nh("/track_tf");
  ros::Publisher pub = nh.advertise<sp::RectangleArray>("rectangles", 5);
  Recorder<sp::CuboidArray> cuboids;
  cuboids.subscribe(nh, "cuboids");
  tf2_ros::TransformBroadcaster tf;
  ros::WallDuration(1.0).sleep();
  Eigen::Matrix3d R_map_cam0;  // optical frame looking along map +x
  R_map_cam0.col(0) = -Eigen::Vector3d::UnitY();
  R_map_cam0.col(1) = -Eigen::Vector3d::UnitZ();
  R_map_cam0.col(2) = Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d R_map_cam1 =
      Eigen::AngleAxisd(50.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_map_cam0;
  const ros::Time t0(3000.0), t1 = t0 + ros::Duration(0.1);
  const auto sendTf = [&](const Eigen::Matrix3d& R_map_cam, const ros::Time& stamp)
  {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R_map_cam;
    geometry_msgs::TransformStamped msg = tf2::eigenToTransform(T);
    msg.header.stamp = stamp;
    msg.header.frame_id = "map";
    msg.child_frame_id = kTrackCamera;
    tf.sendTransform(msg);
  };
  for (int i = 0; i < 3; ++i)
  {
    sendTf(R_map_cam0, t0);
    sendTf(R_map_cam1, t1);
    ros::WallDuration(0.1).sleep();
  }
  Eigen::Matrix3d R0;  // the box in the first camera frame, as in the test above
  R0.col(0) = Eigen::Vector3d::UnitZ();
  R0.col(2) = -Eigen::Vector3d::UnitY();
  R0.col(1) = R0.col(2).cross(R0.col(0));
  const Eigen::Vector3d t0_cam(0.2, 0.0, 3.4);
  const Eigen::Matrix3d turn = R_map_cam1.transpose() * R_map_cam0;  // camera 0 -> camera 1
  const Eigen::Matrix3d R1 = turn * R0;

  const sp::CuboidConstPtr whole = fitRectangles(pub, cuboids, 7, sideOfCabinet(R0, t0_cam, 0.6), t0);
  ASSERT_TRUE(whole != nullptr);
  EXPECT_TRUE(whole->decided);
  const sp::CuboidConstPtr cut = fitRectangles(pub, cuboids, 7, sideOfCabinet(R1, turn * t0_cam, 0.3), t1);
  ASSERT_TRUE(cut != nullptr);
  EXPECT_TRUE(cut->face_from_track);
  EXPECT_LT(rotationErrorDeg(*cut, R1), 0.01) << cut->face;
}

TEST(Overload, ABurstFasterThanTheChainEndsWithTheNewestFrameAndCountsEveryDrop)
{
  // A third chain in /burst, fed zero-copy from this process with N frames at once: more than the chain can take
  // before the next arrives. Newest wins: the last frame is always fitted, results come in order, and every frame
  // is either answered or counted as dropped by a stage (queues deep enough that roscpp itself drops none).
  const int n = 20;
  for (const char* s : {"mask_crop", "plane_segmentation", "axis_search", "cuboid_pose"})
  {
    ros::NodeHandle pnh(std::string("/burst/") + s);
    pnh.setParam("lazy", false);
    pnh.setParam("queue_size", 2 * n);
  }
  load("/burst/mask_crop", "MaskCrop");
  load("/burst/plane_segmentation", "PlaneSegmentation");
  load("/burst/axis_search", "AxisSearch");
  load("/burst/cuboid_pose", "CuboidPose");
  ros::NodeHandle nh("/burst");
  ros::Publisher points = nh.advertise<sensor_msgs::PointCloud2>("points", 2 * n);
  ros::Publisher seg = nh.advertise<sp::InstanceSegmentation>("segmentation", 2 * n);
  Recorder<sp::CuboidArray> cuboids;
  cuboids.subscribe(nh, "cuboids");
  ros::WallDuration(1.0).sleep();

  const auto clouds = g_cloud.snapshot();
  const auto segs = g_seg.byStamp();
  sensor_msgs::PointCloud2ConstPtr cloud;
  sp::InstanceSegmentationConstPtr labels;
  for (auto it = clouds.rbegin(); it != clouds.rend() && !cloud; ++it)
    if (segs.count((*it)->header.stamp.toSec()) && segs.at((*it)->header.stamp.toSec())->detections.size() >= 2)
    {
      cloud = *it;
      labels = segs.at(cloud->header.stamp.toSec());
    }
  ASSERT_TRUE(cloud != nullptr);
  std::vector<sensor_msgs::PointCloud2Ptr> frames;
  std::vector<sp::InstanceSegmentationPtr> masks;
  for (int i = 0; i < n; ++i)  // copied first, so that the burst itself is only pointers
  {
    frames.push_back(boost::make_shared<sensor_msgs::PointCloud2>(*cloud));
    masks.push_back(boost::make_shared<sp::InstanceSegmentation>(*labels));
    frames.back()->header.stamp = masks.back()->header.stamp = masks.back()->labels.header.stamp =
        ros::Time(2000.0 + 0.1 * i);
  }
  for (int i = 0; i < n; ++i)
  {
    points.publish(sensor_msgs::PointCloud2ConstPtr(frames[i]));
    seg.publish(sp::InstanceSegmentationConstPtr(masks[i]));
  }
  ros::WallDuration(3.0).sleep();  // the chain done, and a health report after it

  const auto got = cuboids.snapshot();
  ASSERT_FALSE(got.empty());
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_LT(got[i - 1]->header.stamp, got[i]->header.stamp);
  EXPECT_EQ(got.back()->header.stamp, ros::Time(2000.0 + 0.1 * (n - 1))) << "the newest frame was not fitted";
  EXPECT_FALSE(got.back()->cuboids.empty());
  long long dropped = 0;
  for (const char* name : {"/burst/mask_crop: MaskCrop", "/burst/plane_segmentation: PlaneSegmentation",
                           "/burst/axis_search: AxisSearch", "/burst/cuboid_pose: CuboidPose"})
  {
    const auto statuses = statusesOf(name);
    ASSERT_FALSE(statuses.empty()) << name;
    const long long d = std::atoll(valueOf(statuses.back(), "dropped total").c_str());
    std::printf("%s: %lld dropped (%s)\n", name, d, valueOf(statuses.back(), "last drop reason").c_str());
    dropped += d;
  }
  std::printf("burst of %d frames: %zu answered, %lld dropped\n", n, got.size(), dropped);
  EXPECT_EQ(static_cast<long long>(got.size()) + dropped, n) << "frames neither answered nor counted as dropped";
}

TEST(CameraRestart, TheChainResumesByItselfWhenTheCameraStopsAndRestarts)
{
  // The camera nodelet unloaded (a driver that dies) and loaded again: no stage needs a restart. Last in the file:
  // the bad-input tests take their good frame from the camera's recent ones, which a restart sends back to the
  // start of its path.
  ASSERT_TRUE(g_loader->unload("/camera/simulated_camera"));
  ros::WallDuration(1.0).sleep();
  const std::size_t before = g_cuboids.snapshot().size();
  ros::WallDuration(1.0).sleep();
  EXPECT_EQ(g_cuboids.snapshot().size(), before) << "cuboids without a camera";
  const ros::Time restarted = ros::Time::now();
  load("/camera/simulated_camera", "SimulatedCamera");
  ros::WallDuration(3.0).sleep();  // ~30 frames at 10 Hz
  int after = 0, fitted = 0;
  for (const auto& c : g_cuboids.snapshot())
    if (c->header.stamp > restarted)
    {
      ++after;
      fitted += c->cuboids.empty() ? 0 : 1;
    }
  std::printf("after the camera's restart: %d cuboid messages in 3 s, %d with cuboids\n", after, fitted);
  EXPECT_GE(after, 15);
  EXPECT_GE(fitted, 10);
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "cuboid_chain_test");
  ros::AsyncSpinner spinner(4);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  if (g_loader != nullptr) g_loader->clear();
  ros::shutdown();
  return result;
}
