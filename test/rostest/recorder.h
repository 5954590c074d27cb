// Shared by the rostest nodes: records every message of a topic (thread-safe) for later assertions.
#pragma once

#include <ros/ros.h>

#include <boost/function.hpp>
#include <boost/shared_ptr.hpp>

#include <map>
#include <mutex>
#include <string>
#include <vector>

template <class M>
struct Recorder
{
  std::mutex mutex;
  std::vector<boost::shared_ptr<const M>> messages;
  ros::Subscriber sub;

  void subscribe(ros::NodeHandle& nh, const std::string& topic)
  {
    // An explicit boost::function: a lambda alone makes NodeHandle::subscribe ambiguous.
    const boost::function<void(const boost::shared_ptr<const M>&)> cb = [this](const boost::shared_ptr<const M>& m)
    {
      std::lock_guard<std::mutex> lock(mutex);
      messages.push_back(m);
    };
    sub = nh.subscribe<M>(topic, 200, cb);
  }
  std::vector<boost::shared_ptr<const M>> snapshot()
  {
    std::lock_guard<std::mutex> lock(mutex);
    return messages;
  }
  /// The latest message of each stamp.
  std::map<double, boost::shared_ptr<const M>> byStamp()
  {
    std::map<double, boost::shared_ptr<const M>> out;
    for (const auto& m : snapshot()) out[m->header.stamp.toSec()] = m;
    return out;
  }
};
