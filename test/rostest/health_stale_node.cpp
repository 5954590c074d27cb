// rostest of STALE statuses (HealthBoard on /diagnostics, health_stale.test): a nodelet manager hosts MaskCrop and
// PlaneSegmentation; PlaneSegmentation is unloaded over the manager's unload_nodelet service (what the manager
// does itself when the loader's bond breaks) and loaded again over load_nodelet. And a respawned loader (the .test's
// respawned_crop, respawn="true" as robot.launch sets it) that is killed loads its stage again.
#include "substation_perception/ros/common/health_board.h"

#include <gtest/gtest.h>
#include <nodelet/NodeletList.h>
#include <nodelet/NodeletLoad.h>
#include <nodelet/NodeletUnload.h>
#include <ros/ros.h>

#include <dirent.h>
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>

namespace sp = substation_perception;
using diagnostic_msgs::DiagnosticStatus;

namespace
{
const double kStaleAfter = 2.0;  // the stages report every second (~diagnostics_period)
const char* kManager = "/health_manager";

std::mutex g_mutex;
sp::HealthBoard g_board(kStaleAfter);

double now()
{
  return ros::WallTime::now().toSec();
}

void onDiagnostics(const diagnostic_msgs::DiagnosticArrayConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_board.add(*m, now());
}

/// The level of the status of the nodelet `nodelet` (its status name starts with it), or -1 when none came yet.
int levelOf(const std::string& nodelet, int* reports = nullptr, std::string* message = nullptr)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  for (const auto& kv : g_board.entries())
    if (kv.first.compare(0, nodelet.size() + 1, nodelet + ":") == 0)
    {
      if (reports) *reports = kv.second.reports;
      if (message) *message = g_board.message(kv.second, now());
      return g_board.level(kv.second, now());
    }
  return -1;
}

bool waitFor(const std::function<bool()>& done, double timeout_s)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < end)
  {
    if (done()) return true;
    ros::WallDuration(0.05).sleep();
  }
  return done();
}

bool load(const std::string& name, const std::string& type)
{
  nodelet::NodeletLoad srv;
  srv.request.name = name;
  srv.request.type = type;  // no bond_id: the test, not a loader process, owns it
  return ros::service::call(std::string(kManager) + "/load_nodelet", srv) && srv.response.success;
}

bool unload(const std::string& name)
{
  nodelet::NodeletUnload srv;
  srv.request.name = name;
  return ros::service::call(std::string(kManager) + "/unload_nodelet", srv) && srv.response.success;
}
bool loaded(const std::string& name)
{
  nodelet::NodeletList srv;
  if (!ros::service::call(std::string(kManager) + "/list", srv)) return false;
  return std::find(srv.response.nodelets.begin(), srv.response.nodelets.end(), name) != srv.response.nodelets.end();
}

/// The pid of the `nodelet load` process of the nodelet `name` (its node name: an argument `__name:=<name>` in its
/// /proc/PID/cmdline), or 0. Read here, not with pgrep: pgrep hangs with the sanitizers' runtimes preloaded.
int loaderPid(const std::string& name)
{
  const std::string wanted = "__name:=" + name;
  DIR* proc = opendir("/proc");
  if (!proc) return 0;
  int found = 0;
  while (dirent* entry = readdir(proc))
  {
    const int pid = std::atoi(entry->d_name);
    if (pid <= 0) continue;
    std::ifstream cmdline(std::string("/proc/") + entry->d_name + "/cmdline", std::ios::binary);
    std::string arg;
    while (std::getline(cmdline, arg, '\0'))
      if (arg == wanted) found = pid;
    if (found) break;
  }
  closedir(proc);
  return found;
}
}  // namespace

TEST(HealthStale, AnUnloadedStageTurnsStaleTheOthersStayAndItRecoversWhenLoadedAgain)
{
  ros::NodeHandle nh;
  ros::Subscriber sub = nh.subscribe("/diagnostics", 50, &onDiagnostics);
  ASSERT_TRUE(ros::service::waitForService(std::string(kManager) + "/load_nodelet", ros::Duration(20.0)));
  const std::string crop = "/health_test/mask_crop", plane = "/health_test/plane_segmentation";
  ASSERT_TRUE(load(crop, "substation_perception/MaskCrop"));
  ASSERT_TRUE(load(plane, "substation_perception/PlaneSegmentation"));

  // Both report (without input: "no input yet" is not asked for, only that a report came and is not stale).
  ASSERT_TRUE(waitFor([&] { return levelOf(crop) >= 0 && levelOf(plane) >= 0; }, 15.0))
      << "no /diagnostics from the stages";
  EXPECT_NE(levelOf(plane), DiagnosticStatus::STALE);

  ASSERT_TRUE(unload(plane));
  const ros::WallTime unloaded = ros::WallTime::now();
  ASSERT_TRUE(waitFor([&] { return levelOf(plane) == DiagnosticStatus::STALE; }, 10.0))
      << "the unloaded stage never turned STALE";
  const double took = (ros::WallTime::now() - unloaded).toSec();
  std::string message;
  levelOf(plane, nullptr, &message);
  std::printf("unloaded PlaneSegmentation: STALE %.1f s after the unload (timeout %.0f s): %s\n", took, kStaleAfter,
              message.c_str());
  EXPECT_GE(took, kStaleAfter - 1.1);  // its last report came at most a period before the unload
  EXPECT_EQ(message.compare(0, 14, "no report for "), 0) << message;
  EXPECT_NE(levelOf(crop), DiagnosticStatus::STALE) << "the stage still loaded must keep reporting";

  int reports_before = 0;
  levelOf(plane, &reports_before);
  ASSERT_TRUE(load(plane, "substation_perception/PlaneSegmentation"));
  ASSERT_TRUE(waitFor(
      [&]
      {
        int reports = 0;
        return levelOf(plane, &reports) != DiagnosticStatus::STALE && reports > reports_before;
      },
      10.0))
      << "loaded again, the stage did not report";
  EXPECT_TRUE(unload(plane));
  EXPECT_TRUE(unload(crop));
}

TEST(Respawn, AKilledLoaderIsStartedAgainAndLoadsItsStageOnceTheManagerLetTheOldOneGo)
{
  ros::NodeHandle nh;
  ros::Subscriber sub = nh.subscribe("/diagnostics", 50, &onDiagnostics);
  const std::string crop = "/health_test/respawned_crop";
  ASSERT_TRUE(ros::service::waitForService(std::string(kManager) + "/list", ros::Duration(20.0)));
  ASSERT_TRUE(waitFor([&] { return loaded(crop) && loaderPid("respawned_crop") > 0; }, 20.0))
      << "the launch file's loader did not load its stage";
  const int pid = loaderPid("respawned_crop");
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const ros::WallTime killed = ros::WallTime::now();
  // The manager keeps the nodelet until its side of the bond times out (bondcpp: 4 s without a heartbeat).
  ASSERT_TRUE(waitFor([&] { return !loaded(crop); }, 15.0)) << "the manager kept the killed loader's stage";
  const double unloaded_after = (ros::WallTime::now() - killed).toSec();
  ASSERT_TRUE(waitFor([&] { return loaded(crop); }, 20.0)) << "the respawned loader did not load the stage again";
  const double reloaded_after = (ros::WallTime::now() - killed).toSec();
  const int new_pid = loaderPid("respawned_crop");
  std::printf(
      "SIGKILL of the loader: the manager unloaded the stage after %.1f s, the respawned loader (pid %d, was "
      "%d) loaded it again after %.1f s\n",
      unloaded_after, new_pid, pid, reloaded_after);
  EXPECT_NE(new_pid, pid);
  EXPECT_GT(new_pid, 0);
  EXPECT_GE(reloaded_after, 5.0);  // respawn_delay
  // And it reports again.
  int reports_at_reload = 0;
  levelOf(crop, &reports_at_reload);
  EXPECT_TRUE(waitFor(
      [&]
      {
        int reports = 0;
        return levelOf(crop, &reports) != DiagnosticStatus::STALE && reports > reports_at_reload;
      },
      10.0));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "health_stale_test");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
