/// \file
/// \brief A subscriber whose messages wait in a tf2_ros::MessageFilter until their frame can be transformed into
/// the target frame; the messages tf cannot place are dropped with a throttled warning that says why.
///
/// Threading: callbacks run on the node handle's callback queue; the throttle is thread-safe.
#pragma once

#include "substation_perception/ros/common/keyed_throttle.h"

#include <message_filters/subscriber.h>
#include <ros/console.h>
#include <ros/node_handle.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/message_filter.h>

#include <boost/bind/bind.hpp>
#include <boost/function.hpp>

#include <functional>
#include <memory>
#include <string>
#include <utility>

namespace substation_perception
{
template <class M>
class TfFilteredSubscriber
{
public:
  using Callback = boost::function<void(const boost::shared_ptr<const M>&)>;

  /// \brief Subscribes to `topic` on nh; `callback` gets each message once it can be transformed into
  /// target_frame. `logger` names the warnings (the nodelet's getName()).
  void subscribe(ros::NodeHandle& nh, const std::string& topic, std::uint32_t queue_size, tf2_ros::Buffer& buffer,
                 const std::string& target_frame, const Callback& callback, const std::string& logger)
  {
    topic_ = topic;
    target_frame_ = target_frame;
    logger_ = logger;
    sub_.subscribe(nh, topic, queue_size);
    filter_.reset(new tf2_ros::MessageFilter<M>(sub_, buffer, target_frame, queue_size, nh));
    filter_->registerCallback(callback);
    filter_->registerFailureCallback(
        boost::bind(&TfFilteredSubscriber::onFailure, this, boost::placeholders::_1, boost::placeholders::_2));
  }

  /// \brief Also tells `hook` of each message dropped, with the warning's text (a stage counts it in its health:
  /// without this a missing tf looked like no input at all). Set before subscribe().
  void onDrop(std::function<void(const std::string& problem)> hook) { drop_hook_ = std::move(hook); }

  /// \brief Stops the deliveries (the filter goes first: it holds a connection to the subscriber).
  void shutdown()
  {
    filter_.reset();
    sub_.unsubscribe();
  }

private:
  void onFailure(const boost::shared_ptr<const M>& msg, tf2_ros::filter_failure_reasons::FilterFailureReason reason)
  {
    const char* why = reason == tf2_ros::filter_failure_reasons::OutTheBack     ? "older than the tf buffer"
                      : reason == tf2_ros::filter_failure_reasons::EmptyFrameID ? "empty frame_id"
                                                                                : "no transform";
    if (throttle_.pass(topic_ + ": tf " + why + msg->header.frame_id))
      ROS_WARN_NAMED(logger_, "%s: %s from '%s' to '%s' at %.3f: dropped (the map keeps what it has)", topic_.c_str(),
                     why, msg->header.frame_id.c_str(), target_frame_.c_str(), msg->header.stamp.toSec());
    if (drop_hook_)
      drop_hook_(topic_ + ": " + why + " from '" + msg->header.frame_id + "' to '" + target_frame_ + "': dropped");
  }

  std::string topic_, target_frame_, logger_;
  std::function<void(const std::string&)> drop_hook_;
  KeyedThrottle throttle_;
  message_filters::Subscriber<M> sub_;
  std::unique_ptr<tf2_ros::MessageFilter<M>> filter_;
};

}  // namespace substation_perception
