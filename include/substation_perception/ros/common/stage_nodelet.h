/// \file
/// \brief What every stage nodelet of the chain shares: lazy subscription (NodeletLazy), an onInit step that
/// fails loudly, problems throttled per kind, and the rule that a frame-level problem still publishes an empty
/// result with the input's header (downstream sees one output per input), and its health on /diagnostics
/// (stage_health.h).
///
/// Threading: KeyedThrottle is thread-safe; the helpers hold no other state.
#pragma once

#include "substation_perception/ros/common/keyed_throttle.h"
#include "substation_perception/ros/common/stage_health.h"

#include <nodelet_topic_tools/nodelet_lazy.h>
#include <ros/publisher.h>
#include <ros/wall_timer.h>

#include <exception>
#include <memory>
#include <string>

namespace substation_perception
{
class StageNodelet : public nodelet_topic_tools::NodeletLazy
{
protected:
  /// \brief Runs read() (parameter reading that throws, e.g. core::ConfigError naming the parameter); on a
  /// throw logs "<stage> not started: <why>" and rethrows, so that nodelet::Loader refuses the nodelet.
  template <class Read>
  void readParamsOrFail(const char* stage, Read&& read)
  {
    try
    {
      read();
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("%s not started: %s", stage, e.what());
      // NodeletLazy::onInit started a wall timer on this nodelet's callback queue; nodelet::Loader frees that
      // queue before the refused nodelet, whose destructor would then stop the timer in freed memory (SIGSEGV,
      // the whole manager down). Stop it while the queue lives.
      timer_ever_subscribed_.stop();
      timer_ever_subscribed_ = ros::WallTimer();
      throw;
    }
  }

  /// \brief A problem with the whole frame: warned as "<problem>: result empty" once per kind and period, and
  /// `out` (the empty result, already carrying the input's header) published.
  template <class MsgPtr>
  void publishEmpty(const ros::Publisher& pub, const MsgPtr& out, const std::string& problem)
  {
    if (throttle_.pass(problem)) NODELET_WARN("%s: result empty", problem.c_str());
    if (health_) health_->empty(problem);
    pub.publish(out);
  }

  /// \brief Reports the stage's health on /diagnostics from now on (~diagnostics_period); call in onInit once the
  /// parameters are read (~diagnostics_slow_ms, ~diagnostics_stale_s: readHealthThresholds). Idle while nobody
  /// subscribes to a lazy stage.
  void startHealth(const char* stage)
  {
    health_.reset(new StageHealth(getName(), stage, readHealthThresholds(*pnh_)));
    health_reporter_.start(*nh_, *pnh_, health_.get(),
                           [this]
                           {
                             boost::mutex::scoped_lock lock(connection_mutex_);
                             return !lazy_ || connection_status_ == nodelet_topic_tools::SUBSCRIBED;
                           });
  }

  /// \brief The end of onInit: from here on a subscriber of an output subscribes the inputs. NodeletLazy's, and then:
  /// subscribe at once when a publisher already has a subscriber. Debian 11's roscpp (1.15.9) calls no connect
  /// callback for a subscriber in the same process that existed before the advertise (a nodelet loaded after its
  /// consumer in one manager), and the callbacks that came before this point were ignored (connectionCallback).
  void onInitPostProcess() override
  {
    NodeletLazy::onInitPostProcess();
    boost::mutex::scoped_lock lock(connection_mutex_);
    started_ = true;
    if (!lazy_ || connection_status_ == nodelet_topic_tools::SUBSCRIBED) return;
    for (const ros::Publisher& pub : publishers_)
      if (pub.getNumSubscribers() > 0)
      {
        subscribe();
        connection_status_ = nodelet_topic_tools::SUBSCRIBED;
        ever_subscribed_ = true;
        return;
      }
  }

  KeyedThrottle throttle_;
  std::unique_ptr<StageHealth> health_;  // before the reporter: its timer stops first
  HealthReporter health_reporter_;

private:
  /// roscpp queues a connect callback at the advertise, and the nodelet's other threads run it while onInit is still
  /// setting up what subscribe() and the frames need (the health, the reconfigure server): a stage subscribed then
  /// counted no input (the 20-minute soak: BoxDepth "no input yet" with 35,955 outputs). Until onInitPostProcess the
  /// callbacks are ignored; it subscribes for the subscribers that came meanwhile.
  void connectionCallback(const ros::SingleSubscriberPublisher& pub) override
  {
    {
      boost::mutex::scoped_lock lock(connection_mutex_);
      if (!started_) return;
    }
    NodeletLazy::connectionCallback(pub);
  }

  bool started_ = false;  // guarded by connection_mutex_
};

}  // namespace substation_perception
