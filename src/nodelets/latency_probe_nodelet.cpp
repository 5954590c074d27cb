// LatencyProbe: the chain's latency from the cloud's arrival in the manager to the results with the same stamp
// (cuboids, distances), p50 / p90 / p99 / max, and the clouds that got no result, on /diagnostics. In the camera's
// manager it sees the cloud zero-copy as it is published, so the figure leaves out the simulator's rendering (which
// stamp-to-result includes). See doc/reliability.md (Latency).
#include "substation_perception/common/latency_tracker.h"
#include "substation_perception/ros/common/latency_status.h"
#include "substation_perception/ros/common/stage_health.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/ObjectDistanceArray.h>

#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <pluginlib/class_list_macros.hpp>

#include <boost/thread/mutex.hpp>

#include <memory>
#include <stdexcept>

namespace substation_perception
{
class LatencyProbeNodelet : public nodelet::Nodelet
{
private:
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    double timeout = 1.0;
    pnh.param("timeout", timeout, timeout);
    pnh.param("warn_p99_ms", warn_p99_ms_, warn_p99_ms_);
    if (!(timeout > 0.0) || !(warn_p99_ms_ > 0.0))
    {
      NODELET_ERROR("LatencyProbe not started: ~timeout (%g s) and ~warn_p99_ms (%g) must be > 0", timeout,
                    warn_p99_ms_);
      throw std::invalid_argument("LatencyProbe: bad parameters");  // the load fails, as the stages' do
    }
    cuboids_.reset(new core::LatencyTracker(timeout));
    distances_.reset(new core::LatencyTracker(timeout));
    points_sub_ = nh.subscribe("points", 10, &LatencyProbeNodelet::onPoints, this);
    cuboids_sub_ = nh.subscribe<CuboidArray>("cuboids", 10,
                                             [this](const CuboidArrayConstPtr& m)
                                             { answered(cuboids_.get(), &saw_cuboids_, m->header.stamp); });
    distances_sub_ = nh.subscribe<ObjectDistanceArray>(
        "distances", 10,
        [this](const ObjectDistanceArrayConstPtr& m) { answered(distances_.get(), &saw_distances_, m->header.stamp); });
    reporter_.start(nh, pnh, [this] { return report(); });
  }

  void onPoints(const sensor_msgs::PointCloud2ConstPtr& m)
  {
    const double now = ros::WallTime::now().toSec();
    boost::mutex::scoped_lock lock(mutex_);
    cuboids_->input(m->header.stamp.toSec(), now);
    distances_->input(m->header.stamp.toSec(), now);
  }

  void answered(core::LatencyTracker* tracker, bool* seen, const ros::Time& stamp)
  {
    const double now = ros::WallTime::now().toSec();
    boost::mutex::scoped_lock lock(mutex_);
    *seen = true;
    tracker->output(stamp.toSec(), now);
  }

  diagnostic_msgs::DiagnosticStatus report()
  {
    const double now = ros::WallTime::now().toSec();
    boost::mutex::scoped_lock lock(mutex_);
    std::vector<LatencyReport> reports;
    // An output nobody publishes (no BoxDepth running) is left out, not reported as losing every cloud.
    const auto add = [&](core::LatencyTracker* t, bool seen, const ros::Subscriber& sub, const char* name)
    {
      t->expire(now);
      LatencyReport r;
      r.output = name;
      r.window = t->takeWindow();
      r.total = t->total();
      if (seen || sub.getNumPublishers() > 0) reports.push_back(r);
    };
    add(cuboids_.get(), saw_cuboids_, cuboids_sub_, "cuboids");
    add(distances_.get(), saw_distances_, distances_sub_, "distances");
    return latencyStatus(getName(), "points", reports, warn_p99_ms_);
  }

  double warn_p99_ms_ = 100.0;
  boost::mutex mutex_;
  std::unique_ptr<core::LatencyTracker> cuboids_, distances_;
  bool saw_cuboids_ = false, saw_distances_ = false;
  ros::Subscriber points_sub_, cuboids_sub_, distances_sub_;
  HealthReporter reporter_;
};
}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::LatencyProbeNodelet, nodelet::Nodelet)
