#include "substation_perception/ros/common/stage_health.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <diagnostic_msgs/KeyValue.h>
#include <ros/console.h>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace substation_perception
{
namespace
{
diagnostic_msgs::KeyValue kv(const std::string& key, const std::string& value)
{
  diagnostic_msgs::KeyValue v;
  v.key = key;
  v.value = value;
  return v;
}

std::string fixed(double x, int digits)
{
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, x);
  return buf;
}

/// The median of v (reordered); 0 when empty.
double median(std::vector<float>& v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

StageHealth::StageHealth(std::string name, std::string stage, HealthThresholds thresholds)
  : name_(std::move(name)), stage_(std::move(stage)), thresholds_(thresholds)
{
}

void StageHealth::start(ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  open(now);
}

void StageHealth::open(ros::WallTime now)
{
  if (started_) return;
  started_ = true;
  window_start_ = now;
  last_input_ = last_output_ = now;  // the stale clocks start with the window
}

void StageHealth::input(ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  ++inputs_;
  ++total_inputs_;
  last_input_ = now;
}

void StageHealth::output(double processing_s, double age_s, ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  ++outputs_;
  ++total_outputs_;
  last_output_ = now;
  processing_ms_.push_back(static_cast<float>(1000.0 * processing_s));
  if (age_s >= 0.0) age_ms_.push_back(static_cast<float>(1000.0 * age_s));
}

void StageHealth::empty(const std::string& problem, ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  ++empties_;
  ++total_empties_;
  last_problem_ = problem;
  last_problem_at_ = now;
  problem_in_window_ = true;
}

void StageHealth::dropped(int count, const std::string& why)
{
  if (count <= 0) return;
  boost::mutex::scoped_lock lock(mutex_);
  drops_ += count;
  total_drops_ += count;
  last_drop_why_ = why;
}

void StageHealth::setUnmatched(int allowance, const std::string& why)
{
  boost::mutex::scoped_lock lock(mutex_);
  unmatched_allowance_ = allowance;
  unmatched_why_ = why;
}

void StageHealth::problem(const std::string& what, ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  last_problem_ = what;
  last_problem_at_ = now;
  problem_in_window_ = true;
}

diagnostic_msgs::DiagnosticStatus StageHealth::report(bool subscribed, ros::WallTime now)
{
  boost::mutex::scoped_lock lock(mutex_);
  open(now);
  if (unmatched_allowance_ >= 0)
  {
    // More inputs waiting than the sync holds: those beyond it were dropped.
    const long long excess = total_inputs_ - total_outputs_ - unmatched_allowance_ - total_drops_;
    if (excess > 0)
    {
      drops_ += static_cast<int>(excess);
      total_drops_ += excess;
      last_drop_why_ = unmatched_why_;
    }
  }
  const double window = std::max(1e-3, (now - window_start_).toSec());
  const double since_input = (now - last_input_).toSec(), since_output = (now - last_output_).toSec();
  const double processing = median(processing_ms_), age = median(age_ms_);
  const float processing_max =
      processing_ms_.empty() ? 0.0f : *std::max_element(processing_ms_.begin(), processing_ms_.end());

  diagnostic_msgs::DiagnosticStatus s;
  s.name = name_ + ": " + stage_;
  s.hardware_id = name_;
  s.level = diagnostic_msgs::DiagnosticStatus::OK;
  s.message = "ok";
  const auto worse = [&s](unsigned char level, const std::string& message)
  {
    if (level <= s.level) return;  // the first of the worst level names it
    s.level = level;
    s.message = message;
  };
  if (!subscribed)
    s.message = "idle: no subscriber";
  else
  {
    if (since_input > thresholds_.stale_s)
      worse(diagnostic_msgs::DiagnosticStatus::WARN,
            (total_inputs_ ? "no input for " : "no input yet, waited ") + fixed(since_input, 0) + " s");
    else if (since_output > thresholds_.stale_s)
      worse(diagnostic_msgs::DiagnosticStatus::ERROR, "inputs but no output for " + fixed(since_output, 0) + " s" +
                                                          (drops_ ? " (dropped: " + last_drop_why_ + ")" : ""));
    if (problem_in_window_) worse(diagnostic_msgs::DiagnosticStatus::WARN, last_problem_);
    if (inputs_ > 0 && drops_ > thresholds_.drop_warn_share * inputs_)
      worse(diagnostic_msgs::DiagnosticStatus::WARN,
            std::to_string(drops_) + " of " + std::to_string(inputs_) + " inputs dropped: " + last_drop_why_);
    if (processing > thresholds_.slow_ms)
      worse(diagnostic_msgs::DiagnosticStatus::WARN, "slow: median processing " + fixed(processing, 1) + " ms");
  }
  s.values.push_back(kv("input rate (Hz)", fixed(inputs_ / window, 1)));
  s.values.push_back(kv("output rate (Hz)", fixed(outputs_ / window, 1)));
  s.values.push_back(kv("empty results", std::to_string(empties_)));
  s.values.push_back(kv("dropped", std::to_string(drops_)));
  s.values.push_back(kv("processing median (ms)", fixed(processing, 2)));
  s.values.push_back(kv("processing max (ms)", fixed(processing_max, 2)));
  s.values.push_back(kv("age at output median (ms)", age_ms_.empty() ? "-" : fixed(age, 1)));
  s.values.push_back(kv("inputs total", std::to_string(total_inputs_)));
  s.values.push_back(kv("outputs total", std::to_string(total_outputs_)));
  s.values.push_back(kv("empty results total", std::to_string(total_empties_)));
  s.values.push_back(kv("dropped total", std::to_string(total_drops_)));
  s.values.push_back(kv("last drop reason", last_drop_why_.empty() ? "-" : last_drop_why_));
  s.values.push_back(kv("last problem", last_problem_.empty() ? "-" : last_problem_));
  s.values.push_back(
      kv("last problem age (s)", last_problem_.empty() ? "-" : fixed((now - last_problem_at_).toSec(), 1)));

  window_start_ = now;
  inputs_ = outputs_ = empties_ = drops_ = 0;
  problem_in_window_ = false;
  processing_ms_.clear();
  age_ms_.clear();
  return s;
}

HealthFrame::HealthFrame(StageHealth* health, const ros::Time& stamp, bool count_input)
  : health_(health), stamp_(stamp), start_(ros::WallTime::now())
{
  if (health_ && count_input) health_->input(start_);
}

HealthFrame::~HealthFrame()
{
  if (!health_) return;
  const double age = stamp_.isZero() ? -1.0 : (ros::Time::now() - stamp_).toSec();
  health_->output((ros::WallTime::now() - start_).toSec(), age);
}

HealthThresholds readHealthThresholds(const ros::NodeHandle& private_nh, HealthThresholds defaults)
{
  const auto read = [&private_nh](const char* name, double& value)
  {
    double x = value;
    if (!private_nh.getParam(name, x)) return;
    if (x > 0.0)
      value = x;
    else
      ROS_ERROR("%s/%s: %g must be > 0: the default %g kept", private_nh.getNamespace().c_str(), name, x, value);
  };
  read("diagnostics_slow_ms", defaults.slow_ms);
  read("diagnostics_stale_s", defaults.stale_s);
  return defaults;
}

void HealthReporter::start(ros::NodeHandle& nh, ros::NodeHandle& private_nh, StageHealth* health,
                           std::function<bool()> subscribed)
{
  health->start();  // the first report's window runs from here (the stage's inputs come after its start)
  start(nh, private_nh, [health, subscribed] { return health->report(!subscribed || subscribed()); });
}

void HealthReporter::start(ros::NodeHandle& nh, ros::NodeHandle& private_nh,
                           std::function<diagnostic_msgs::DiagnosticStatus()> report)
{
  report_ = std::move(report);
  double period = 1.0;
  private_nh.param("diagnostics_period", period, 1.0);
  if (!(period > 0.0)) return;  // off
  pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  timer_ = nh.createWallTimer(ros::WallDuration(period),
                              [this](const ros::WallTimerEvent&)
                              {
                                diagnostic_msgs::DiagnosticArray array;
                                array.header.stamp = ros::Time::now();
                                array.status.push_back(report_());
                                pub_.publish(array);
                              });
}

}  // namespace substation_perception
