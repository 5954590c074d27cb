// Shared by the rostest nodes: records every message of a topic (thread-safe) for later assertions, and the
// /rosout lines of the process (LogCatcher).
#pragma once

#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>

#include <boost/function.hpp>
#include <boost/shared_ptr.hpp>

#include <cstdint>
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

  void subscribe(ros::NodeHandle& nh, const std::string& topic, std::uint32_t queue_size = 200)
  {
    // An explicit boost::function: a lambda alone makes NodeHandle::subscribe ambiguous.
    const boost::function<void(const boost::shared_ptr<const M>&)> cb = [this](const boost::shared_ptr<const M>& m)
    {
      std::lock_guard<std::mutex> lock(mutex);
      messages.push_back(m);
    };
    sub = nh.subscribe<M>(topic, queue_size, cb);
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

/// The figures of the latest /diagnostics status of the nodelet `hardware_id` (a Recorder of DiagnosticArray), by key;
/// "level" its level. Empty when none came.
template <class Array>
std::map<std::string, std::string> lastStatusValues(Recorder<Array>& diagnostics, const std::string& hardware_id)
{
  std::map<std::string, std::string> values;
  for (const auto& array : diagnostics.snapshot())
    for (const auto& status : array->status)
      if (status.hardware_id == hardware_id)
      {
        values.clear();
        values["level"] = std::to_string(static_cast<int>(status.level));
        for (const auto& kv : status.values) values[kv.key] = kv.value;
      }
  return values;
}

/// /rosout lines of this process.
struct LogCatcher : Recorder<rosgraph_msgs::Log>
{
  void start()
  {
    ros::NodeHandle nh;
    subscribe(nh, "/rosout", 10000);  // bad-input tests log bursts
  }
  /// Waits up to 4 s for a line of at least min_level holding a and b.
  bool saw(std::uint8_t min_level, const std::string& a, const std::string& b = "")
  {
    for (int i = 0; i < 80; ++i)
    {
      for (const auto& l : snapshot())
        if (l->level >= min_level && l->msg.find(a) != std::string::npos && l->msg.find(b) != std::string::npos)
          return true;
      ros::WallDuration(0.05).sleep();
    }
    return false;
  }
  /// Lines holding a so far.
  int count(const std::string& a)
  {
    int n = 0;
    for (const auto& l : snapshot()) n += l->msg.find(a) != std::string::npos ? 1 : 0;
    return n;
  }
};
