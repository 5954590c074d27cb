// rostest: a bag as a robot's people record it (realsense2_camera's aligned depth, colour, camera_info, and the
// segmentation), written here with the rosbag C++ API from the real scenes of ../shared/data/boxes, played with
// `rosbag play --clock` through robot.launch under use_sim_time, twice (the second play jumps the clock back, as a
// looping bag does): the cuboids must equal fit_scene's (fitCuboids on the same depth frames and labels). Two bad
// frames ride along (labels not in the depth's grid, camera_info with K = 0): a warning each, no cuboids, and the
// frames after them still fit. Skipped where ../shared is absent (a user's clone); CI always has it.
#include "recorder.h"

#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/common/cloud_view.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/io/scene_folder.h"
#include "substation_perception/ros/segment/segmentation_messages.h"
#include "substation_perception/ros/sim/sim_messages.h"
#include "substation_perception/segment/instance_masks.h"

#include <substation_perception/CuboidArray.h>

#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <Eigen/Geometry>

#include <boost/make_shared.hpp>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace sp = substation_perception;
namespace core = substation_perception::core;

namespace
{
const std::string kRoot = SP_SHARED_DIR "/data/boxes";
const std::string kCamera = "/camera/";
const double kStart = 1000.0;  // the bag's first stamp (s)
const double kPeriod = 0.25;   // between frames (s)

bool exists(const std::string& path)
{
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

std::vector<std::string> sceneDirs()
{
  std::vector<std::string> out;
  if (DIR* d = ::opendir(kRoot.c_str()))
  {
    while (const dirent* e = ::readdir(d))
      if (e->d_name[0] != '.' && exists(kRoot + "/" + e->d_name + "/camera_info.yaml")) out.push_back(e->d_name);
    ::closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// One recorded frame: what the driver and the segmenter publish at one stamp.
struct Frame
{
  sensor_msgs::ImagePtr depth, colour;
  sensor_msgs::CameraInfoPtr info;
  sp::InstanceSegmentationPtr segmentation;
};

Frame recordedFrame(const core::SceneFolder& scene, const core::InstanceMasks& masks, const std_msgs::Header& header)
{
  Frame f;
  f.depth = boost::make_shared<sensor_msgs::Image>();
  f.depth->header = header;
  f.depth->width = scene.width;
  f.depth->height = scene.height;
  f.depth->encoding = sensor_msgs::image_encodings::TYPE_16UC1;
  f.depth->step = 2 * scene.width;
  f.depth->data.resize(2u * scene.width * scene.height);
  f.colour = sp::makeRgbImage(header, scene.width, scene.height);
  for (std::size_t i = 0; i < static_cast<std::size_t>(scene.width) * scene.height; ++i)
  {
    const std::uint16_t mm = core::toMillimetres(scene.points[4 * i + 2]);
    std::memcpy(&f.depth->data[2 * i], &mm, 2);  // the host's order, as drivers publish (is_bigendian false here)
    std::uint32_t rgb;
    std::memcpy(&rgb, &scene.points[4 * i + 3], 4);
    const std::uint8_t c[3] = {static_cast<std::uint8_t>(rgb >> 16), static_cast<std::uint8_t>(rgb >> 8),
                               static_cast<std::uint8_t>(rgb)};
    std::memcpy(&f.colour->data[3 * i], c, 3);
  }
  f.info = sp::makeCameraInfo(scene.camera, header);
  f.segmentation = sp::toMessage(masks, header);
  return f;
}

void write(rosbag::Bag& bag, const Frame& f)
{
  const ros::Time t = f.depth->header.stamp;
  bag.write(kCamera + "aligned_depth_to_color/image_raw", t, *f.depth);
  bag.write(kCamera + "color/image_raw", t, *f.colour);
  bag.write(kCamera + "color/camera_info", t, *f.info);
  bag.write(kCamera + "segmentation", t, *f.segmentation);
}

/// fit_scene's result on a frame: its fitCuboids on the recorded millimetres (the frame's depth.png) and labels.
core::FrameFit fitSceneOn(const Frame& f, const core::SceneFolder& scene, const core::InstanceMasks& masks,
                          const core::Catalog& catalog)
{
  const core::CloudView depth = core::CloudView::depthImage(
      f.depth->data.data(), scene.width, scene.height, static_cast<int>(f.depth->step),
      core::CloudView::Encoding::depth_u16, static_cast<float>(scene.camera.fx), static_cast<float>(scene.camera.fy),
      static_cast<float>(scene.camera.cx), static_cast<float>(scene.camera.cy));
  const core::LabelView labels = core::LabelView::mono16(masks.labels.data(), masks.width, masks.height);
  return core::fitCuboids(depth, labels, masks.detections, catalog, core::CuboidPipelineConfig());
}

}  // namespace

TEST(BagReplay, RealScenesReplayedThroughRobotLaunchFitAsFitSceneDoes)
{
  if (!exists(kRoot + "/catalog.yaml"))
    GTEST_SKIP() << kRoot << " is absent (a clone without ../shared): the bag is made from its real scenes";
  const core::Catalog catalog = core::Catalog::load(kRoot + "/catalog.yaml");
  char bag_dir[] = "/tmp/sp_bag_replay_XXXXXX";
  ASSERT_NE(::mkdtemp(bag_dir), nullptr);
  const std::string bag_path = std::string(bag_dir) + "/real_scenes.bag";

  // The bag: each scene a frame, in the camera's optical frame; after the 4th a frame whose labels are half size,
  // after the 8th one whose camera_info has K = 0.
  std::map<double, core::FrameFit> expected;  // by stamp
  std::vector<double> bad_stamps;
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Write);
    std_msgs::Header header;
    header.frame_id = "camera_color_optical_frame";
    int k = 0;
    for (const std::string& name : sceneDirs())
    {
      const core::SceneFolder scene = core::readSceneFolder(kRoot + "/" + name);
      core::InstanceMasks masks;
      masks.width = scene.width;
      masks.height = scene.height;
      masks.labels = scene.labels;
      masks.detections = scene.instances;
      core::updateRois(masks);  // a segmenter's detections carry their boxes
      header.stamp = ros::Time(kStart + kPeriod * k++);
      const Frame f = recordedFrame(scene, masks, header);
      write(bag, f);
      expected[header.stamp.toSec()] = fitSceneOn(f, scene, masks, catalog);
      if (k == 4 || k == 9)
      {
        header.stamp = ros::Time(kStart + kPeriod * k++);
        Frame bad = recordedFrame(scene, masks, header);
        if (k == 5)
        {
          core::InstanceMasks half = core::InstanceMasks::empty(scene.width / 2, scene.height / 2);
          half.detections = masks.detections;
          bad.segmentation = sp::toMessage(half, header);
        }
        else
        {
          std::fill(bad.info->K.begin(), bad.info->K.end(), 0.0);
        }
        write(bag, bad);
        bad_stamps.push_back(header.stamp.toSec());
      }
    }
    bag.close();
  }
  ASSERT_GE(expected.size(), 10u);

  ros::NodeHandle per("/perception");
  Recorder<sp::CuboidArray> cuboids;
  cuboids.subscribe(per, "cuboids");
  LogCatcher log;
  log.start();
  ros::WallDuration(1.0).sleep();
  // -d: the player waits after advertising, so robot.launch's subscribers connect before the first frame.
  const std::string play = "rosbag play -q --clock -d 2 " + bag_path + " >/dev/null";
  for (int pass = 0; pass < 2; ++pass)
  {
    ASSERT_EQ(std::system(play.c_str()), 0) << play;
    ros::WallDuration(1.5).sleep();
  }

  std::map<double, std::vector<boost::shared_ptr<const sp::CuboidArray>>> got;
  for (const auto& m : cuboids.snapshot()) got[m->header.stamp.toSec()].push_back(m);
  double worst_t = 0.0, worst_r = 0.0, worst_d = 0.0;
  int compared = 0;
  for (const auto& e : expected)
  {
    SCOPED_TRACE("frame at " + std::to_string(e.first));
    const auto it = got.find(e.first);
    ASSERT_NE(it, got.end()) << "no cuboids for a recorded frame";
    EXPECT_EQ(it->second.size(), 2u) << "one result a play";
    for (const auto& array : it->second)
    {
      std::size_t ok = 0;
      for (const core::InstanceFit& fit : e.second.instances)
      {
        if (!fit.ok()) continue;
        ++ok;
        const auto c = std::find_if(array->cuboids.begin(), array->cuboids.end(),
                                    [&](const sp::Cuboid& x) { return x.id == fit.id; });
        ASSERT_NE(c, array->cuboids.end()) << "instance " << fit.id << " not fitted";
        EXPECT_EQ(c->class_name, fit.class_name);
        EXPECT_EQ(c->face, fit.cuboid.face);
        const Eigen::Vector3d p(c->pose.pose.position.x, c->pose.pose.position.y, c->pose.pose.position.z);
        const Eigen::Quaterniond q(c->pose.pose.orientation.w, c->pose.pose.orientation.x, c->pose.pose.orientation.y,
                                   c->pose.pose.orientation.z);
        const double t = (p - fit.cuboid.position).norm();
        const double r = Eigen::AngleAxisd(fit.cuboid.rotation.transpose() * q.toRotationMatrix()).angle() * 180 / M_PI;
        const double d = (Eigen::Vector3d(c->dimensions.x, c->dimensions.y, c->dimensions.z) - fit.cuboid.dimensions)
                             .cwiseAbs()
                             .maxCoeff();
        worst_t = std::max(worst_t, t);
        worst_r = std::max(worst_r, r);
        worst_d = std::max(worst_d, d);
        ++compared;
      }
      EXPECT_EQ(array->cuboids.size(), ok);
    }
  }
  std::printf(
      "bag replay (2 plays, %zu frames): %d cuboids against fit_scene's, largest differences %.3f mm, "
      "%.4f deg, dimensions %.3f mm\n",
      expected.size(), compared, 1e3 * worst_t, worst_r, 1e3 * worst_d);
  // The same frames through the same code: equal up to the float message fields.
  EXPECT_LT(worst_t, 1e-4);
  EXPECT_LT(worst_r, 0.01);
  EXPECT_LT(worst_d, 1e-4);
  EXPECT_GE(compared, 40);

  for (double s : bad_stamps)
  {
    const auto it = got.find(s);
    if (it == got.end()) continue;  // a stage may drop the frame; an empty result is as good
    for (const auto& array : it->second) EXPECT_TRUE(array->cuboids.empty()) << "cuboids from a bad frame";
  }
  EXPECT_TRUE(log.saw(rosgraph_msgs::Log::WARN, "segmentation: label image 320x240", "640x480"));
  EXPECT_TRUE(log.saw(rosgraph_msgs::Log::WARN, "camera_info K has no focal length"));
  // The second play starts the clock over: followed, not taken for frames out of order.
  EXPECT_TRUE(log.saw(rosgraph_msgs::Log::WARN, "time jumped back", "clock reset"));
  EXPECT_EQ(log.count("out of order"), 0);
  ::unlink(bag_path.c_str());
  ::rmdir(bag_dir);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bag_replay_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
