// rostest of the stage start (StageNodelet, SyncedCloudStage): a subscriber to the stage's output exists before the
// stage is loaded, and the stage's onInit is slow between its first advertise and its end (as a reconfigure server's
// start is). roscpp queues the connect callback at the advertise, and the nodelet's other threads run it at once; a
// stage that subscribed then did so before its health existed and counted no input while it worked (found by the
// 20-minute soak: BoxDepth "no input yet" with 35,955 outputs). Now the subscription waits for onInitPostProcess.
// Also the health thresholds from the private parameters (readHealthThresholds).
#include "substation_perception/ros/common/synced_stage.h"

#include "recorder.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <atomic>
#include <string>
#include <vector>

namespace sp = substation_perception;

namespace
{
/// A stage fed by points + an upstream result (an Image here) that republishes the upstream result; its onInit sleeps
/// after the advertise.
class SlowStartStage : public sp::SyncedCloudStage<sensor_msgs::Image>
{
public:
  std::atomic<int> subscribes{0}, subscribes_before_start_done{0}, processed{0};

private:
  void onInit() override
  {
    NodeletLazy::onInit();
    readSyncParams("upstream");
    pub_ = advertise<sensor_msgs::Image>(*nh_, "out", 1);
    ros::WallDuration(0.5).sleep();
    startHealth("SlowStart");
    start_done_ = true;
    onInitPostProcess();
  }
  void subscribe() override
  {
    ++subscribes;
    if (!start_done_) ++subscribes_before_start_done;
    SyncedCloudStage::subscribe();
  }
  void process(const sp::CameraFrame&, const UpstreamConstPtr& upstream) override
  {
    ++processed;
    pub_.publish(upstream);
  }

  ros::Publisher pub_;
  std::atomic<bool> start_done_{false};
};

/// The value of `key` in the latest status of the nodelet `name` (its hardware_id), or "" when none came.
std::string lastValue(Recorder<diagnostic_msgs::DiagnosticArray>& diagnostics, const std::string& name,
                      const std::string& key)
{
  std::string value;
  for (const auto& array : diagnostics.snapshot())
    for (const auto& status : array->status)
      if (status.hardware_id == name)
        for (const auto& kv : status.values)
          if (kv.key == key) value = kv.value;
  return value;
}

/// Publishes `frames` cloud + upstream pairs, stamps 100, 101, ..., `gap_s` apart.
void publishFrames(const ros::Publisher& points, const ros::Publisher& upstream, int frames, double gap_s)
{
  for (int i = 0; i < frames; ++i)
  {
    sensor_msgs::PointCloud2 cloud;
    sensor_msgs::Image result;
    cloud.header.stamp = result.header.stamp = ros::Time(100 + i);
    cloud.header.frame_id = result.header.frame_id = "camera";
    points.publish(cloud);
    upstream.publish(result);
    ros::WallDuration(gap_s).sleep();
  }
}

std::string lastValue(const std::vector<diagnostic_msgs::DiagnosticStatus>& statuses, const std::string& key)
{
  std::string value;
  for (const auto& status : statuses)
    for (const auto& kv : status.values)
      if (kv.key == key) value = kv.value;
  return value;
}

TEST(StageStart, ASubscriberBeforeTheLoadIsServedAfterTheStartAndEveryInputCounted)
{
  ros::NodeHandle nh;
  Recorder<sensor_msgs::Image> out;
  Recorder<diagnostic_msgs::DiagnosticArray> diagnostics;
  out.subscribe(nh, "/out");
  diagnostics.subscribe(nh, "/diagnostics");

  ros::CallbackQueue queue;
  ros::AsyncSpinner spinner(2, &queue);  // the nodelet's multi-threaded queue, as a manager's worker threads
  spinner.start();
  SlowStartStage stage;
  stage.init("/slow_stage", ros::M_string(), ros::V_string(), &queue, &queue);
  EXPECT_EQ(stage.subscribes_before_start_done.load(), 0) << "subscribed while onInit was still running";
  ASSERT_EQ(stage.subscribes.load(), 1);

  ros::Publisher points = nh.advertise<sensor_msgs::PointCloud2>("/points", 10);
  ros::Publisher upstream = nh.advertise<sensor_msgs::Image>("/upstream", 10);
  for (int i = 0; i < 100 && (points.getNumSubscribers() == 0 || upstream.getNumSubscribers() == 0); ++i)
    ros::WallDuration(0.02).sleep();
  ASSERT_GT(points.getNumSubscribers(), 0u);
  const int frames = 5;
  publishFrames(points, upstream, frames, 0.1);
  for (int i = 0; i < 100 && out.snapshot().size() < frames; ++i) ros::WallDuration(0.02).sleep();
  EXPECT_EQ(out.snapshot().size(), static_cast<std::size_t>(frames));
  EXPECT_EQ(stage.processed.load(), frames);
  // The health counts every upstream result as an input (reported every 0.2 s).
  std::string inputs;
  for (int i = 0; i < 100 && inputs != std::to_string(frames); ++i)
  {
    ros::WallDuration(0.05).sleep();
    inputs = lastValue(diagnostics, "/slow_stage", "inputs total");
  }
  EXPECT_EQ(inputs, std::to_string(frames));
  EXPECT_EQ(lastValue(diagnostics, "/slow_stage", "outputs total"), std::to_string(frames));
  spinner.stop();
}

/// Runs a SlowStartStage named `ns`/stage with `slow_ms` as its ~diagnostics_slow_ms, feeds it 5 frames on `ns`'s
/// topics, and returns its statuses until one counts all 5 outputs.
std::vector<diagnostic_msgs::DiagnosticStatus> statusesOfARun(const std::string& ns, double slow_ms)
{
  ros::NodeHandle nh(ns);
  const std::string name = ns + "/stage";
  ros::NodeHandle(name).setParam("diagnostics_period", 0.2);
  ros::NodeHandle(name).setParam("diagnostics_slow_ms", slow_ms);
  Recorder<sensor_msgs::Image> out;  // a lazy stage works for a subscriber
  Recorder<diagnostic_msgs::DiagnosticArray> diagnostics;
  out.subscribe(nh, "out");
  diagnostics.subscribe(nh, "/diagnostics");
  ros::CallbackQueue queue;
  ros::AsyncSpinner spinner(2, &queue);
  spinner.start();
  SlowStartStage stage;
  stage.init(name, ros::M_string(), ros::V_string(), &queue, &queue);
  ros::Publisher points = nh.advertise<sensor_msgs::PointCloud2>("points", 10);
  ros::Publisher upstream = nh.advertise<sensor_msgs::Image>("upstream", 10);
  for (int i = 0; i < 100 && (points.getNumSubscribers() == 0 || upstream.getNumSubscribers() == 0); ++i)
    ros::WallDuration(0.02).sleep();
  publishFrames(points, upstream, 5, 0.05);
  std::vector<diagnostic_msgs::DiagnosticStatus> statuses;
  for (int i = 0; i < 100 && lastValue(diagnostics, name, "outputs total") != "5"; ++i) ros::WallDuration(0.05).sleep();
  for (const auto& array : diagnostics.snapshot())
    for (const auto& status : array->status)
      if (status.hardware_id == name) statuses.push_back(status);
  spinner.stop();
  return statuses;
}

bool anySlow(const std::vector<diagnostic_msgs::DiagnosticStatus>& statuses)
{
  for (const auto& s : statuses)
    if (s.level == diagnostic_msgs::DiagnosticStatus::WARN && s.message.rfind("slow: median processing", 0) == 0)
      return true;
  return false;
}

TEST(StageHealthParameters, DiagnosticsSlowMsSetsWhenTheStageWarnsSlow)
{
  // Its callback takes far more than a microsecond: with ~diagnostics_slow_ms 0.001 a window with frames is slow.
  const auto statuses = statusesOfARun("/slow_threshold", 0.001);
  ASSERT_FALSE(statuses.empty());
  EXPECT_TRUE(anySlow(statuses)) << "last: " << statuses.back().message;
  EXPECT_EQ(lastValue(statuses, "outputs total"), "5");
}

TEST(StageHealthParameters, ANonPositiveSlowMsKeepsTheDefaultAndTheStageRuns)
{
  const auto statuses = statusesOfARun("/bad_threshold", -5.0);
  ASSERT_FALSE(statuses.empty());
  EXPECT_FALSE(anySlow(statuses)) << "-5 ms taken as the threshold";
  EXPECT_EQ(lastValue(statuses, "outputs total"), "5");
  for (const auto& s : statuses) EXPECT_EQ(s.level, diagnostic_msgs::DiagnosticStatus::OK) << s.message;
}

TEST(StageHealthParameters, BothThresholdsAreReadAndANonPositiveOneIsAnErrorKeepingTheDefault)
{
  LogCatcher log;
  log.start();
  for (int i = 0; i < 100 && log.sub.getNumPublishers() == 0; ++i) ros::WallDuration(0.02).sleep();
  ros::NodeHandle good("/thresholds_good"), bad("/thresholds_bad");
  good.setParam("diagnostics_slow_ms", 250.0);
  good.setParam("diagnostics_stale_s", 12.5);
  bad.setParam("diagnostics_slow_ms", 0.0);
  bad.setParam("diagnostics_stale_s", -1.0);
  const sp::HealthThresholds defaults;
  const sp::HealthThresholds taken = sp::readHealthThresholds(good, defaults);
  EXPECT_DOUBLE_EQ(taken.slow_ms, 250.0);
  EXPECT_DOUBLE_EQ(taken.stale_s, 12.5);
  const sp::HealthThresholds kept = sp::readHealthThresholds(bad, defaults);
  EXPECT_DOUBLE_EQ(kept.slow_ms, defaults.slow_ms);
  EXPECT_DOUBLE_EQ(kept.stale_s, defaults.stale_s);
  EXPECT_TRUE(
      log.saw(rosgraph_msgs::Log::ERROR, "/thresholds_bad/diagnostics_stale_s: -1 must be > 0", "the default 5 kept"));
  EXPECT_TRUE(
      log.saw(rosgraph_msgs::Log::ERROR, "/thresholds_bad/diagnostics_slow_ms: 0 must be > 0", "the default 100 kept"));
}

}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "stage_start_test");
  ros::AsyncSpinner spinner(1);  // the test's own subscriptions
  spinner.start();
  return RUN_ALL_TESTS();
}
