// StageHealth: the levels and figures of a stage's DiagnosticStatus (doc/reliability.md's thresholds), on a clock
// the test sets.
#include "substation_perception/ros/common/stage_health.h"

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <gtest/gtest.h>

#include <string>

namespace sp = substation_perception;
using diagnostic_msgs::DiagnosticStatus;

namespace
{
std::string value(const DiagnosticStatus& s, const std::string& key)
{
  for (const auto& kv : s.values)
    if (kv.key == key) return kv.value;
  return "(missing)";
}

/// n frames of 10 ms each at 30 Hz from t, answered (one output per input).
ros::WallTime frames(sp::StageHealth& h, ros::WallTime t, int n)
{
  for (int i = 0; i < n; ++i)
  {
    t += ros::WallDuration(1.0 / 30.0);
    h.input(t);
    h.output(0.010, 0.020, t);
  }
  return t;
}
}  // namespace

TEST(StageHealth, TheFirstReportsRatesRunFromTheStart)
{
  // A stage reloaded into a running chain gets inputs from its start on; its first report, a period later, showed
  // 29000 Hz (29 inputs over the 1 ms floor of a window opened by that report) before start() opened it.
  sp::StageHealth h("/perception/axis_search", "AxisSearch");
  ros::WallTime t(1000.0);
  h.start(t);
  t = frames(h, t, 30);
  const DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(value(s, "input rate (Hz)"), "30.0");
  EXPECT_EQ(value(s, "output rate (Hz)"), "30.0");
  EXPECT_EQ(value(s, "inputs total"), "30");
  h.start(t + ros::WallDuration(5.0));  // once only: a second start does not reopen the window
  t = frames(h, t, 30);
  EXPECT_EQ(value(h.report(true, t), "input rate (Hz)"), "30.0");
}

TEST(StageHealth, AnsweredInputsAreOkWithRatesAndTimes)
{
  sp::StageHealth h("/perception/mask_crop", "MaskCrop");
  ros::WallTime t(1000.0);
  h.report(true, t);  // the first report opens the window
  t = frames(h, t, 30);
  const DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::OK) << s.message;
  EXPECT_EQ(s.name, "/perception/mask_crop: MaskCrop");
  EXPECT_EQ(value(s, "input rate (Hz)"), "30.0");
  EXPECT_EQ(value(s, "output rate (Hz)"), "30.0");
  EXPECT_EQ(value(s, "processing median (ms)"), "10.00");
  EXPECT_EQ(value(s, "age at output median (ms)"), "20.0");
  EXPECT_EQ(value(s, "dropped"), "0");
}

TEST(StageHealth, AnEmptyResultWarnsForItsWindowNamingTheProblem)
{
  sp::StageHealth h("/p/mask_crop", "MaskCrop");
  ros::WallTime t(1000.0);
  h.report(true, t);
  t = frames(h, t, 10);
  h.empty("segmentation: label image 320x240 differs from the cloud's 640x480", t);
  DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::WARN);
  EXPECT_NE(s.message.find("label image 320x240"), std::string::npos) << s.message;
  EXPECT_EQ(value(s, "empty results"), "1");
  // The next window without problems is OK again; the last problem stays readable.
  t = frames(h, t, 30);
  s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::OK) << s.message;
  EXPECT_NE(value(s, "last problem").find("320x240"), std::string::npos);
  EXPECT_EQ(value(s, "empty results total"), "1");
}

TEST(StageHealth, NoInputWhileSubscribedWarnsAndIdleIsOk)
{
  sp::StageHealth h("/p/plane_segmentation", "PlaneSegmentation");
  ros::WallTime t(1000.0);
  h.report(true, t);
  t = frames(h, t, 30);
  h.report(true, t);
  t += ros::WallDuration(6.0);
  DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::WARN);
  EXPECT_NE(s.message.find("no input for 6 s"), std::string::npos) << s.message;
  s = h.report(false, t + ros::WallDuration(1.0));
  EXPECT_EQ(s.level, DiagnosticStatus::OK);
  EXPECT_EQ(s.message, "idle: no subscriber");
}

TEST(StageHealth, InputsWithoutOutputsAreAnErrorAndCountAsDropsBeyondTheSyncQueue)
{
  sp::StageHealth h("/p/axis_search", "AxisSearch");
  h.setUnmatched(10, "no cloud with the stamp of the faces result (sync)");
  ros::WallTime t(1000.0);
  h.report(true, t);
  for (int i = 0; i < 180; ++i)  // 6 s of inputs, none answered
  {
    t += ros::WallDuration(1.0 / 30.0);
    h.input(t);
  }
  const DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::ERROR) << s.message;
  EXPECT_NE(s.message.find("no output for 6 s"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("(sync)"), std::string::npos) << s.message;
  EXPECT_EQ(value(s, "dropped"), "170");  // all but the 10 the sync may still hold
}

TEST(StageHealth, ManyDropsOrSlowProcessingWarn)
{
  sp::StageHealth h("/p/box_depth", "BoxDepth");
  ros::WallTime t(1000.0);
  h.report(true, t);
  t = frames(h, t, 30);
  h.dropped(5, "an older frame superseded by a newer one");
  DiagnosticStatus s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::WARN);
  EXPECT_NE(s.message.find("5 of 30 inputs dropped"), std::string::npos) << s.message;
  for (int i = 0; i < 10; ++i)
  {
    t += ros::WallDuration(0.1);
    h.input(t);
    h.output(0.150, 0.2, t);
  }
  s = h.report(true, t);
  EXPECT_EQ(s.level, DiagnosticStatus::WARN);
  EXPECT_NE(s.message.find("slow: median processing 150.0 ms"), std::string::npos) << s.message;
}
