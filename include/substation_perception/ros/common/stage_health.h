/// \file
/// \brief A nodelet's health on /diagnostics (diagnostic_msgs/DiagnosticArray; Debian has the messages but not
/// diagnostic_updater): StageHealth counts what a stage takes in and gives out between two reports, and makes the
/// DiagnosticStatus of that window; HealthReporter publishes it every ~diagnostics_period seconds.
///
/// Levels (doc/reliability.md): OK when subscribed inputs were answered; WARN when the window held an empty result
/// (the last problem named), more than drop_warn_share of the inputs dropped, a median processing time over
/// slow_ms, or no input for stale_s while subscribed; ERROR when inputs arrived but no output for stale_s (a stage
/// that stopped). Idle (nobody subscribed to a lazy stage) is OK.
///
/// Threading: every method locks; callbacks on any thread may count while the timer reports.
#pragma once

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/time.h>
#include <ros/wall_timer.h>

#include <boost/thread/mutex.hpp>

#include <functional>
#include <string>
#include <vector>

namespace substation_perception
{
struct HealthThresholds
{
  double stale_s = 5.0;          ///< no input (WARN) or no output despite input (ERROR) for this long
  double drop_warn_share = 0.1;  ///< share of the window's inputs dropped above which it warns
  double slow_ms = 100.0;        ///< median processing time above which it warns
};

/// `defaults` with what the nodelet's private parameters change: ~diagnostics_slow_ms (a robot with a slower CPU, or a
/// sanitized build, raises it) and ~diagnostics_stale_s (a camera slower than one frame in 5 s). A value that is not
/// > 0 is logged as an error and the default kept: a threshold of the report never stops a stage.
HealthThresholds readHealthThresholds(const ros::NodeHandle& private_nh,
                                      HealthThresholds defaults = HealthThresholds());

class StageHealth
{
public:
  /// name: the status's name (the nodelet's, e.g. /perception/mask_crop); stage: what it is (MaskCrop).
  StageHealth(std::string name, std::string stage, HealthThresholds thresholds = HealthThresholds());

  /// Opens the first window and the stale clocks (HealthReporter::start does, with the stage's start); without it
  /// the first report opens them, and the inputs counted before it have no window to be a rate of.
  void start(ros::WallTime now = ros::WallTime::now());
  /// One input message arrived (before any sync or checks).
  void input(ros::WallTime now = ros::WallTime::now());
  /// One result published: its processing time and the age of its data (now - header stamp, ROS time; < 0: unknown).
  void output(double processing_s, double age_s, ros::WallTime now = ros::WallTime::now());
  /// The result was empty because of `problem` (publishEmpty).
  void empty(const std::string& problem, ros::WallTime now = ros::WallTime::now());
  /// A problem that is not a frame's (e.g. a failed autosave): WARN for the window it happened in.
  void problem(const std::string& what, ros::WallTime now = ros::WallTime::now());
  /// Inputs not processed, and why (an older frame superseded by a newer one).
  void dropped(int count, const std::string& why);
  /// For a stage behind a sync: inputs beyond this many more than the outputs were dropped by it, for `why`.
  void setUnmatched(int allowance, const std::string& why);

  /// The status of the window since the last call (and a new window). subscribed: false for a lazy stage that
  /// nobody listens to (then OK, idle).
  diagnostic_msgs::DiagnosticStatus report(bool subscribed, ros::WallTime now = ros::WallTime::now());

private:
  void open(ros::WallTime now);  // with mutex_ held

  std::string name_, stage_;
  HealthThresholds thresholds_;
  boost::mutex mutex_;
  ros::WallTime window_start_, last_input_, last_output_, last_problem_at_;
  bool started_ = false, problem_in_window_ = false;
  int inputs_ = 0, outputs_ = 0, empties_ = 0, drops_ = 0;
  long long total_inputs_ = 0, total_outputs_ = 0, total_empties_ = 0, total_drops_ = 0;
  std::vector<float> processing_ms_, age_ms_;
  std::string last_problem_, last_drop_why_;
  int unmatched_allowance_ = -1;
  std::string unmatched_why_;
};

/// One frame of a stage: counts the input (unless counted on arrival), and on leaving the scope the output with its
/// processing time and age. A null health does nothing.
class HealthFrame
{
public:
  HealthFrame(StageHealth* health, const ros::Time& stamp, bool count_input = true);
  ~HealthFrame();
  HealthFrame(const HealthFrame&) = delete;
  HealthFrame& operator=(const HealthFrame&) = delete;

private:
  StageHealth* health_;
  ros::Time stamp_;
  ros::WallTime start_;
};

/// Publishes a StageHealth's report on /diagnostics every ~diagnostics_period (default 1 s; 0 turns it off).
class HealthReporter
{
public:
  /// nh: the nodelet's node handle (for the timer's queue); private_nh: where ~diagnostics_period is read.
  /// subscribed: whether the stage is subscribed now (nullptr: always).
  void start(ros::NodeHandle& nh, ros::NodeHandle& private_nh, StageHealth* health,
             std::function<bool()> subscribed = nullptr);
  /// For a node with a status of its own (LatencyProbe): report() makes it, on the timer's thread.
  void start(ros::NodeHandle& nh, ros::NodeHandle& private_nh,
             std::function<diagnostic_msgs::DiagnosticStatus()> report);

private:
  std::function<diagnostic_msgs::DiagnosticStatus()> report_;
  ros::Publisher pub_;
  ros::WallTimer timer_;
};

}  // namespace substation_perception
