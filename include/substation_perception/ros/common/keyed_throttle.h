/// \file
/// \brief Throttling per kind of problem rather than per call site: a user sees each distinct problem
/// (an unorganized cloud, then a label image of the wrong size) once per period, not only the first.
#pragma once

#include <ros/time.h>

#include <boost/thread/mutex.hpp>

#include <cctype>
#include <map>
#include <string>

namespace substation_perception
{
class KeyedThrottle
{
public:
  explicit KeyedThrottle(double period_s = 5.0) : period_(period_s) {}

  /// \brief True when a message of this kind may be logged now. The kind is the text with its digits
  /// removed, so "id 3 all_invalid" and "id 7 all_invalid" are one kind.
  bool pass(const std::string& text)
  {
    std::string key;
    key.reserve(text.size());
    for (const char c : text)
      if (!std::isdigit(static_cast<unsigned char>(c))) key.push_back(c);
    const ros::WallTime now = ros::WallTime::now();
    boost::mutex::scoped_lock lock(mutex_);
    if (last_.size() > 256) last_.clear();  // bounded, whatever the inputs
    const auto it = last_.find(key);
    if (it != last_.end() && (now - it->second).toSec() < period_) return false;
    last_[key] = now;
    return true;
  }

private:
  double period_;
  boost::mutex mutex_;
  std::map<std::string, ros::WallTime> last_;
};

}  // namespace substation_perception
