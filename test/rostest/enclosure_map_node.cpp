// rostest of the EnclosureMap nodelet: in this process's nodelet::Loader, plus one `nodelet standalone` child
// process that is killed with SIGKILL and restarted.
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/map_store.h"
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/ros/common/conversions.h"

#include <substation_perception/ClearBox.h>
#include <substation_perception/CuboidArray.h>
#include <substation_perception/GetInspectionPath.h>
#include <substation_perception/ListEnclosures.h>
#include <substation_perception/LoadMap.h>
#include <substation_perception/SaveMap.h>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include "recorder.h"

#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace sp = substation_perception;

namespace
{

LogCatcher g_log;
nodelet::Loader* g_loader = nullptr;
std::string g_dir;

sp::Cuboid box(std::uint16_t id, double x, double z)
{
  sp::Cuboid c;
  c.id = id;
  c.class_name = "cabinet_large";
  c.dimensions_known = true;
  c.dimensions.x = 0.8;
  c.dimensions.y = 0.6;
  c.dimensions.z = 2.0;
  c.pose.pose.position.x = x;  // camera optical frame: x right, z forward
  c.pose.pose.position.z = z;
  // Box z axis up = camera -y: rotation about camera x by +90 deg.
  c.pose.pose.orientation.x = std::sqrt(0.5);
  c.pose.pose.orientation.w = std::sqrt(0.5);
  for (int i = 0; i < 6; ++i) c.pose.covariance[i * 7] = 1e-4;
  c.face = "-y";
  return c;
}

/// Publishes `n` frames of the two boxes (1 cm apart) in frame `cam`.
void feed(ros::Publisher& pub, int n, const std::string& frame = "cam", double x0 = 0.0)
{
  for (int i = 0; i < n; ++i)
  {
    sp::CuboidArrayPtr m = boost::make_shared<sp::CuboidArray>();
    m->header.frame_id = frame;
    m->header.stamp = ros::Time::now();
    m->cuboids = {box(1, x0, 3.0), box(2, x0 + 0.81, 3.0)};
    pub.publish(m);
    ros::WallDuration(0.03).sleep();
  }
}

std::vector<sp::Enclosure> list(const std::string& ns, bool tentative = false)
{
  sp::ListEnclosures srv;
  srv.request.include_tentative = tentative;
  EXPECT_TRUE(ros::service::waitForService(ns + "/list_enclosures", 5000));
  EXPECT_TRUE(ros::service::call(ns + "/list_enclosures", srv));
  return srv.response.enclosures.enclosures;
}

/// map -> camera: at (0, -3, 1), looking along map +y, an optical frame, stamped now.
geometry_msgs::TransformStamped mapToCamera(const std::string& camera_frame)
{
  geometry_msgs::TransformStamped t;
  t.header.frame_id = "map";
  t.child_frame_id = camera_frame;
  t.header.stamp = ros::Time::now();
  t.transform.translation.y = -3.0;
  t.transform.translation.z = 1.0;
  // optical (x right, y down, z forward) -> map: x_map = x_opt, y_map = z_opt, z_map = -y_opt
  t.transform.rotation.x = -std::sqrt(0.5);
  t.transform.rotation.w = std::sqrt(0.5);
  return t;
}

class EnclosureMap : public ::testing::Test
{
protected:
  static void SetUpTestCase()
  {
    g_log.start();
    char tmpl[] = "/tmp/rostest_enclosure_map_XXXXXX";
    g_dir = ::mkdtemp(tmpl);
    static tf2_ros::StaticTransformBroadcaster tf;
    tf.sendTransform(mapToCamera("cam"));
    ros::NodeHandle p("/map");
    p.setParam("map_directory", g_dir);
    p.setParam("map_name", "bay");
    p.setParam("confirm_sightings", 3);
    p.setParam("insert_cloud", false);
    p.setParam("publish_period", 0.2);
    p.setParam("autosave_period", 0.0);
    g_loader = new nodelet::Loader(false);
    ASSERT_TRUE(g_loader->load("/map", "substation_perception/EnclosureMap", {{"/map/cuboids", "/cuboids"}}, {}));
    ros::WallDuration(0.5).sleep();
  }
};

TEST_F(EnclosureMap, EnclosuresAppearInMapAndAdjacentOnesStaySeparate)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sp::CuboidArray>("/cuboids", 10);
  ros::WallDuration(0.5).sleep();
  feed(pub, 10);
  ros::WallDuration(0.3).sleep();
  const auto e = list("/map");
  ASSERT_EQ(e.size(), 2u);
  // cam (0, 0, 3) -> map (0, 0, 1); the second 0.81 m to its right.
  EXPECT_NEAR(e[0].pose.pose.position.x, 0.0, 1e-6);
  EXPECT_NEAR(e[0].pose.pose.position.y, 0.0, 1e-6);
  EXPECT_NEAR(e[0].pose.pose.position.z, 1.0, 1e-6);
  EXPECT_NEAR(e[1].pose.pose.position.x, 0.81, 1e-6);
  EXPECT_NEAR(std::abs(e[0].pose.pose.orientation.w), 1.0, 1e-6);  // box axes along map axes
  EXPECT_EQ(e[0].times_seen, 10u);
  EXPECT_TRUE(e[0].confirmed);
  EXPECT_EQ(e[0].most_seen_face, "-y");

  sp::GetInspectionPath path;
  path.request.id = e[0].id;
  path.request.standoff = 0.2;
  path.request.step = 0.1;
  ASSERT_TRUE(ros::service::call("/map/get_inspection_path", path));
  ASSERT_TRUE(path.response.success) << path.response.message;
  EXPECT_EQ(path.response.face, "-y");
  ASSERT_EQ(path.response.path.poses.size(), 57u);  // (0.8 + 2.0) * 2 / 0.1 + 1
  EXPECT_EQ(path.response.path.header.frame_id, "map");
  for (const auto& p : path.response.path.poses) EXPECT_NEAR(p.pose.position.y, -0.5, 1e-6);
  path.request.id = 999;
  ASSERT_TRUE(ros::service::call("/map/get_inspection_path", path));
  EXPECT_FALSE(path.response.success);
}

TEST_F(EnclosureMap, BadInputsAreReportedAndLoseNothing)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sp::CuboidArray>("/cuboids", 10);
  Recorder<diagnostic_msgs::DiagnosticArray> diagnostics;
  diagnostics.subscribe(nh, "/diagnostics");
  ros::WallDuration(0.5).sleep();
  feed(pub, 5);
  const auto before = list("/map");
  ASSERT_EQ(before.size(), 2u);
  // No transform to map.
  feed(pub, 15, "nowhere");  // more than ~queue_size: the filter gives up on them
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "cuboids", "nowhere"));
  // ... and the map's health counts them as dropped, saying why (before: not counted, and "no input" after 5 s).
  std::map<std::string, std::string> health;
  for (int i = 0; i < 60 && health["last drop reason"].find("'nowhere'") == std::string::npos; ++i)
  {
    ros::WallDuration(0.05).sleep();
    health = lastStatusValues(diagnostics, "/map");
  }
  EXPECT_EQ(health["last drop reason"], "cuboids: no transform from 'nowhere' to 'map': dropped");
  EXPECT_GT(std::atoi(health["dropped total"].c_str()), 0) << "dropped total " << health["dropped total"];
  // NaN pose, zero and negative dimensions.
  sp::CuboidArrayPtr m = boost::make_shared<sp::CuboidArray>();
  m->header.frame_id = "cam";
  m->header.stamp = ros::Time::now();
  m->cuboids = {box(1, 0, 3), box(2, 0.81, 3), box(3, 2, 3)};
  m->cuboids[0].pose.pose.position.x = NAN;
  m->cuboids[1].dimensions.z = 0.0;
  m->cuboids[2].dimensions.x = -0.8;
  pub.publish(m);
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "non-finite"));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::WARN, "dimensions must be > 0"));
  // Save paths with '..' or '/'.
  for (const char* bad : {"../evil", "a/b", "/tmp/abs"})
  {
    sp::SaveMap save;
    save.request.name = bad;
    ASSERT_TRUE(ros::service::call("/map/save_map", save));
    EXPECT_FALSE(save.response.success) << bad;
    EXPECT_FALSE(save.response.message.empty());
  }
  EXPECT_NE(::access((g_dir + "/../evil.yaml").c_str(), F_OK), 0);
  // A corrupt map and one of another resolution.
  std::ofstream(g_dir + "/corrupt.yaml") << "format: substation_perception/enclosure_map\nversion: 1\nresolution: [";
  {
    sp::core::OccupancyMapConfig c;
    c.resolution = 0.1;
    sp::core::saveMap(g_dir, "coarse", sp::core::OccupancyMap(c), sp::core::EnclosureRegistry(), "map");
  }
  for (const char* name : {"corrupt", "coarse", "missing"})
  {
    sp::LoadMap load;
    load.request.name = name;
    ASSERT_TRUE(ros::service::call("/map/load_map", load));
    EXPECT_FALSE(load.response.success) << name;
    EXPECT_NE(load.response.message.find("unchanged"), std::string::npos) << load.response.message;
  }
  sp::LoadMap coarse;
  coarse.request.name = "coarse";
  ros::service::call("/map/load_map", coarse);
  EXPECT_NE(coarse.response.message.find("resolution"), std::string::npos) << coarse.response.message;
  // Nothing lost, still running.
  const auto after = list("/map");
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0].times_seen, before[0].times_seen);
  EXPECT_EQ(after[0].pose.pose.position.x, before[0].pose.pose.position.x);
  feed(pub, 2);
  EXPECT_EQ(list("/map")[0].times_seen, before[0].times_seen + 2);
}

TEST_F(EnclosureMap, SaveLoadClearResetAndRestartFromTheDirectory)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sp::CuboidArray>("/cuboids", 10);
  ros::WallDuration(0.5).sleep();
  feed(pub, 4);
  const auto saved = list("/map");
  ASSERT_EQ(saved.size(), 2u);
  sp::SaveMap save;
  save.request.name = "snapshot";
  ASSERT_TRUE(ros::service::call("/map/save_map", save));
  ASSERT_TRUE(save.response.success) << save.response.message;
  // clear_bbx removes the first; reset removes everything; load brings the snapshot back.
  sp::ClearBox clear;
  clear.request.min.x = -0.5;
  clear.request.min.y = -0.5;
  clear.request.max.x = 0.5;
  clear.request.max.y = 0.5;
  clear.request.max.z = 3.0;
  ASSERT_TRUE(ros::service::call("/map/clear_bbx", clear));
  EXPECT_EQ(clear.response.removed_enclosures, 1u);
  EXPECT_EQ(list("/map").size(), 1u);
  std_srvs::Empty reset;
  ASSERT_TRUE(ros::service::call("/map/reset", reset));
  EXPECT_TRUE(list("/map", true).empty());
  sp::LoadMap load;
  load.request.name = "snapshot";
  ASSERT_TRUE(ros::service::call("/map/load_map", load));
  ASSERT_TRUE(load.response.success) << load.response.message;
  const auto loaded = list("/map");
  ASSERT_EQ(loaded.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
  {
    EXPECT_EQ(loaded[i].id, saved[i].id);
    EXPECT_EQ(loaded[i].times_seen, saved[i].times_seen);
    EXPECT_EQ(loaded[i].pose.pose.position.x, saved[i].pose.pose.position.x);
  }
  // Unload (saves as map_name on shutdown), then a new instance starts from the directory.
  ASSERT_TRUE(g_loader->unload("/map"));
  // The destructor saves. Once (1 run in 5 on 2 cores) the file was not there right after unload() returned; the
  // cause is not established (a destructor that runs later?): wait up to 3 s for it.
  for (int i = 0; i < 60 && !sp::core::mapExists(g_dir, "bay"); ++i) ros::WallDuration(0.05).sleep();
  ASSERT_TRUE(sp::core::mapExists(g_dir, "bay"));
  ASSERT_TRUE(g_loader->load("/map", "substation_perception/EnclosureMap", {{"/map/cuboids", "/cuboids"}}, {}));
  const auto restarted = list("/map");
  ASSERT_EQ(restarted.size(), 2u);
  EXPECT_EQ(restarted[1].pose.pose.position.x, saved[1].pose.pose.position.x);
}

TEST_F(EnclosureMap, SigkillRestoresTheLastAutosave)
{
  const std::string dir = g_dir + "/killed";
  ros::NodeHandle p("/killed_map");
  p.setParam("map_directory", dir);
  p.setParam("map_name", "bay");
  p.setParam("confirm_sightings", 3);
  p.setParam("insert_cloud", false);
  p.setParam("autosave_period", 0.5);
  const auto spawn = []
  {
    const pid_t pid = ::fork();
    if (pid == 0)
    {
      ::execl("/usr/lib/nodelet/nodelet", "nodelet", "standalone", "substation_perception/EnclosureMap",
              "__name:=killed_map", "cuboids:=/killed_cuboids", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    return pid;
  };
  pid_t pid = spawn();
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(ros::service::waitForService("/killed_map/list_enclosures", 20000));
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sp::CuboidArray>("/killed_cuboids", 10);
  for (int i = 0; i < 50 && pub.getNumSubscribers() == 0; ++i) ros::WallDuration(0.1).sleep();
  feed(pub, 6, "cam");
  const auto before = list("/killed_map");
  ASSERT_EQ(before.size(), 2u);
  ros::WallDuration(1.5).sleep();  // at least one autosave after the last sighting
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status));
  // The directory holds a complete map: loadable, with both enclosures as they were.
  sp::core::OccupancyMap m;
  sp::core::EnclosureRegistry r;
  ASSERT_NO_THROW(sp::core::loadMap(dir, "bay", &m, &r));
  ASSERT_EQ(r.enclosures().size(), 2u);
  // Restart: the nodelet loads it at start-up.
  ros::WallDuration(0.5).sleep();  // the master forgets the dead node's services
  pid = spawn();
  ros::WallDuration(1.0).sleep();
  ASSERT_TRUE(ros::service::waitForService("/killed_map/list_enclosures", 20000));
  const auto after = list("/killed_map");
  ::kill(pid, SIGINT);
  ::waitpid(pid, &status, 0);
  ASSERT_EQ(after.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
  {
    EXPECT_EQ(after[i].id, before[i].id);
    EXPECT_EQ(after[i].times_seen, before[i].times_seen);
    EXPECT_NEAR(after[i].pose.pose.position.x, before[i].pose.pose.position.x, 1e-12);
  }
}

TEST_F(EnclosureMap, ATfGapHoldsTheCuboidsBackAndTheMapResumesWhenTfReturns)
{
  // A moving camera's tf (map -> moving_cam, 20 Hz) that stops for 2 s: cuboids stamped in the gap cannot be placed
  // (nothing integrated; beyond ~queue_size dropped and counted), and once tf comes back the map integrates again.
  std::atomic<bool> broadcast{true}, stop{false};
  std::thread tf_thread(
      [&]
      {
        tf2_ros::TransformBroadcaster tf;
        while (!stop)
        {
          if (broadcast)
          {
            tf.sendTransform(mapToCamera("moving_cam"));  // as "cam" in the set-up
          }
          ros::WallDuration(0.05).sleep();
        }
      });
  const auto seenAt = [](double x)
  {
    for (const sp::Enclosure& e : list("/map", true))
      if (std::abs(e.pose.pose.position.x - x) < 0.05) return static_cast<int>(e.times_seen);
    return 0;
  };
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<sp::CuboidArray>("/cuboids", 10);
  ros::WallDuration(1.0).sleep();  // tf and the subscription connected
  feed(pub, 5, "moving_cam", 5.0);
  ros::WallDuration(0.5).sleep();
  const int before = seenAt(5.0);
  EXPECT_EQ(before, 5);
  broadcast = false;
  ros::WallDuration(0.3).sleep();
  feed(pub, 15, "moving_cam", 5.0);  // 0.45 s of cuboids tf cannot place yet
  ros::WallDuration(1.5).sleep();
  EXPECT_EQ(seenAt(5.0), before) << "integrated without a transform";
  broadcast = true;
  ros::WallDuration(0.5).sleep();
  feed(pub, 5, "moving_cam", 5.0);
  ros::WallDuration(0.5).sleep();
  const int after = seenAt(5.0);
  std::printf("tf gap: %d sightings before, %d after the gap and 5 more frames (15 sent in the gap)\n", before, after);
  EXPECT_GE(after, before + 5) << "the map did not resume";
  stop = true;
  tf_thread.join();
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "enclosure_map_test");
  ros::AsyncSpinner spinner(4);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  if (g_loader != nullptr) g_loader->clear();
  if (!g_dir.empty() && std::system(("rm -rf " + g_dir).c_str()) != 0)
    std::fprintf(stderr, "cannot remove %s\n", g_dir.c_str());
  ros::shutdown();
  return result;
}
