// rostest of the SimulatedCamera nodelet, loaded into an in-process nodelet::Loader (a manager):
// every topic at the configured rate, identical stamps, organized cloud the size of the labels,
// zero-copy delivery, ground truth consistent with the cloud, and refusal to start on bad input.
#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>

#include "recorder.h"

#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

namespace sp = substation_perception;

namespace
{
const char* kCamera = "/camera/simulated_camera";  // private namespace of the .test params
const char* kCameraNs = "/camera";                 // its topics live in the parent namespace

template <class M>
std::set<double> stamps(const std::vector<boost::shared_ptr<const M>>& messages)
{
  std::set<double> s;
  for (const auto& m : messages) s.insert(m->header.stamp.toSec());
  return s;
}

class SimulatedCameraTest : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    loader_ = new nodelet::Loader(false);  // in-process manager, no ROS API
    ros::NodeHandle nh(kCameraNs);
    cloud_.subscribe(nh, "points");
    cloud_twin_.subscribe(nh, "points");
    image_.subscribe(nh, "color/image_raw");
    info_.subscribe(nh, "color/camera_info");
    seg_.subscribe(nh, "segmentation");
    gt_cam_.subscribe(nh, "ground_truth/cuboids");
    gt_map_.subscribe(nh, "ground_truth/cuboids_map");
    markers_.subscribe(nh, "ground_truth/markers");
    ASSERT_TRUE(loader_->load(kCamera, "substation_perception/SimulatedCamera", ros::M_string(), {}));
    start_ = ros::WallTime::now();
    ros::WallDuration(4.0).sleep();  // 40 frames at 10 Hz
    duration_ = (ros::WallTime::now() - start_).toSec();
  }
  static void TearDownTestCase()
  {
    loader_->clear();
    delete loader_;
  }

  static nodelet::Loader* loader_;
  static ros::WallTime start_;
  static double duration_;
  static Recorder<sensor_msgs::PointCloud2> cloud_, cloud_twin_;
  static Recorder<sensor_msgs::Image> image_;
  static Recorder<sensor_msgs::CameraInfo> info_;
  static Recorder<sp::InstanceSegmentation> seg_;
  static Recorder<sp::CuboidArray> gt_cam_, gt_map_;
  static Recorder<visualization_msgs::MarkerArray> markers_;
};
nodelet::Loader* SimulatedCameraTest::loader_ = nullptr;
ros::WallTime SimulatedCameraTest::start_;
double SimulatedCameraTest::duration_ = 0.0;
Recorder<sensor_msgs::PointCloud2> SimulatedCameraTest::cloud_, SimulatedCameraTest::cloud_twin_;
Recorder<sensor_msgs::Image> SimulatedCameraTest::image_;
Recorder<sensor_msgs::CameraInfo> SimulatedCameraTest::info_;
Recorder<sp::InstanceSegmentation> SimulatedCameraTest::seg_;
Recorder<sp::CuboidArray> SimulatedCameraTest::gt_cam_, SimulatedCameraTest::gt_map_;
Recorder<visualization_msgs::MarkerArray> SimulatedCameraTest::markers_;

TEST_F(SimulatedCameraTest, PublishesEveryTopicAtTheConfiguredRate)
{
  const double expected = 10.0 * duration_;
  const std::map<std::string, std::size_t> counts = {{"points", cloud_.snapshot().size()},
                                                     {"color/image_raw", image_.snapshot().size()},
                                                     {"color/camera_info", info_.snapshot().size()},
                                                     {"segmentation", seg_.snapshot().size()},
                                                     {"ground_truth/cuboids", gt_cam_.snapshot().size()},
                                                     {"ground_truth/cuboids_map", gt_map_.snapshot().size()},
                                                     {"ground_truth/markers", markers_.snapshot().size()}};
  for (const auto& kv : counts)
  {
    // Wide band: a loaded CI machine delays timers, but a wrong rate (e.g. 30 Hz or 1 Hz) fails.
    EXPECT_GE(kv.second, 0.6 * expected) << kv.first << " over " << duration_ << " s";
    EXPECT_LE(kv.second, 1.1 * expected + 2) << kv.first << " over " << duration_ << " s";
  }
  // Measured rate from the stamps of the clouds.
  const std::set<double> s = stamps(cloud_.snapshot());
  ASSERT_GE(s.size(), 10u);
  const double rate = (s.size() - 1) / (*s.rbegin() - *s.begin());
  EXPECT_NEAR(rate, 10.0, 2.0);
}

TEST_F(SimulatedCameraTest, StampsAreIdenticalAcrossCloudSegmentationAndGroundTruth)
{
  const auto clouds = cloud_.snapshot();
  ASSERT_GE(clouds.size(), 10u);
  const std::set<double> seg = stamps(seg_.snapshot());
  const std::set<double> gtc = stamps(gt_cam_.snapshot());
  const std::set<double> gtm = stamps(gt_map_.snapshot());
  const std::set<double> img = stamps(image_.snapshot());
  const std::set<double> info = stamps(info_.snapshot());
  // Every cloud but the last (its companions may still be in flight) has each companion with its exact stamp.
  for (std::size_t i = 0; i + 1 < clouds.size(); ++i)
  {
    const double t = clouds[i]->header.stamp.toSec();
    EXPECT_EQ(seg.count(t), 1u) << "segmentation missing for stamp " << t;
    EXPECT_EQ(gtc.count(t), 1u) << "camera-frame ground truth missing for stamp " << t;
    EXPECT_EQ(gtm.count(t), 1u) << "map-frame ground truth missing for stamp " << t;
    EXPECT_EQ(img.count(t), 1u) << "image missing for stamp " << t;
    EXPECT_EQ(info.count(t), 1u) << "camera_info missing for stamp " << t;
  }
  for (const auto& m : seg_.snapshot()) EXPECT_EQ(m->labels.header.stamp, m->header.stamp);
}

TEST_F(SimulatedCameraTest, CloudIsOrganizedAndTheSizeOfTheLabelImage)
{
  const auto clouds = cloud_.snapshot();
  const auto segs = seg_.snapshot();
  ASSERT_FALSE(clouds.empty());
  ASSERT_FALSE(segs.empty());
  const auto& c = *clouds.front();
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_EQ(c.data.size(), static_cast<std::size_t>(c.row_step) * c.height);
  std::vector<std::string> names;
  for (const auto& f : c.fields) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z", "rgb"}));
  for (const auto& s : segs)
  {
    EXPECT_EQ(s->labels.width, c.width);
    EXPECT_EQ(s->labels.height, c.height);
    EXPECT_EQ(s->labels.encoding, "mono16");
    EXPECT_FALSE(s->detections.empty());
  }
  const auto& info = *info_.snapshot().front();
  EXPECT_EQ(info.width, c.width);
  EXPECT_GT(info.K[0], 0.0);
  EXPECT_EQ(info.header.frame_id, c.header.frame_id);
}

TEST_F(SimulatedCameraTest, SubscribersInTheManagerReceiveThePublishedPointer)
{
  // A serialized hand-over deserializes one new message per subscription; a zero-copy one hands both
  // subscriptions the very object the nodelet published. So equal addresses <=> no copy.
  const auto a = cloud_.snapshot();
  const auto b = cloud_twin_.snapshot();
  std::map<double, const sensor_msgs::PointCloud2*> by_stamp;
  for (const auto& m : a) by_stamp[m->header.stamp.toSec()] = m.get();
  int compared = 0;
  for (const auto& m : b)
  {
    const auto it = by_stamp.find(m->header.stamp.toSec());
    if (it == by_stamp.end()) continue;
    EXPECT_EQ(it->second, m.get()) << "cloud was copied between publisher and subscriber";
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

TEST_F(SimulatedCameraTest, GroundTruthBoxesContainTheirLabelledPoints)
{
  const auto clouds = cloud_.snapshot();
  const auto segs = seg_.snapshot();
  const auto gts = gt_cam_.snapshot();
  std::map<double, sp::CuboidArrayConstPtr> gt_by_stamp;
  for (const auto& g : gts) gt_by_stamp[g->header.stamp.toSec()] = g;
  std::map<double, sp::InstanceSegmentationConstPtr> seg_by_stamp;
  for (const auto& s : segs) seg_by_stamp[s->header.stamp.toSec()] = s;
  int checked_points = 0, inside = 0;
  for (std::size_t f = 0; f < clouds.size(); f += 5)
  {
    const auto& c = *clouds[f];
    const double t = c.header.stamp.toSec();
    if (!gt_by_stamp.count(t) || !seg_by_stamp.count(t)) continue;
    const auto& labels = seg_by_stamp[t]->labels;
    for (const auto& box : gt_by_stamp[t]->cuboids)
    {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      const auto& p = box.pose.pose;
      T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
      T.linear() = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
                       .normalized()
                       .toRotationMatrix();
      const Eigen::Vector3d half(box.dimensions.x / 2, box.dimensions.y / 2, box.dimensions.z / 2);
      for (std::size_t i = 0; i < static_cast<std::size_t>(c.width) * c.height; i += 37)
      {
        uint16_t l;
        std::memcpy(&l, &labels.data[2 * i], 2);
        if (l != box.id) continue;
        float xyz[3];
        std::memcpy(xyz, &c.data[i * c.point_step], sizeof(xyz));
        if (!std::isfinite(xyz[2])) continue;
        const Eigen::Vector3d q = T.inverse() * Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
        // Stereo noise at <= 4 m is below 3 cm; flying pixels at edges are the rare exception.
        ++checked_points;
        if ((q.cwiseAbs() - half).maxCoeff() < 0.03) ++inside;
      }
    }
  }
  ASSERT_GT(checked_points, 500);
  EXPECT_GT(static_cast<double>(inside) / checked_points, 0.97) << inside << " of " << checked_points;
}

// ----------------------------------------------------------------------------- bad input

std::string writeTemp(const std::string& name, const std::string& text)
{
  const std::string path = "/tmp/sp_sim_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

void expectRefusal(const std::string& name, const std::string& scene_file, const std::string& expected_text,
                   double fx = 615.0)
{
  ros::NodeHandle pnh("/" + name);
  pnh.setParam("scene_file", scene_file);
  pnh.setParam("fx", fx);
  LogCatcher log;
  log.start();
  ros::WallDuration(0.3).sleep();  // let the /rosout subscription connect
  nodelet::Loader loader(false);
  EXPECT_FALSE(loader.load("/" + name, "substation_perception/SimulatedCamera", ros::M_string(), {}))
      << name << ": the nodelet started on bad input";
  EXPECT_TRUE(loader.listLoadedNodelets().empty());
  EXPECT_TRUE(log.saw(rosgraph_msgs::Log::ERROR, expected_text))
      << name << ": no error naming '" << expected_text << "'";
  EXPECT_TRUE(ros::ok());  // the manager (this process) is still alive
}

const char* kGoodScene = R"(
catalog:
  classes:
    cabinet: {dimensions: [0.8, 0.6, 2.0]}
enclosures:
  - {class: cabinet, position: [3.0, 0.0]}
camera:
  path:
    - {t: 0.0, position: [0.0, 0.0, 1.2]}
)";

TEST(SimulatedCameraBadInput, MissingSceneFile)
{
  expectRefusal("bad_missing", "/nonexistent/scene.yaml", "/nonexistent/scene.yaml");
}

TEST(SimulatedCameraBadInput, MalformedSceneFile)
{
  expectRefusal("bad_malformed", writeTemp("malformed.yaml", "enclosures: [ {class: cabinet, position: [1,"),
                "malformed");
}

TEST(SimulatedCameraBadInput, UnknownClass)
{
  std::string text = kGoodScene;
  text.replace(text.find("{class: cabinet"), std::string("{class: cabinet").size(), "{class: reactor");
  expectRefusal("bad_class", writeTemp("unknown_class.yaml", text), "reactor");
}

TEST(SimulatedCameraBadInput, ZeroFocalLength)
{
  expectRefusal("bad_focal", writeTemp("good.yaml", kGoodScene), "fx", 0.0);
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "simulated_camera_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}
