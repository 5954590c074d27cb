/// \file
/// \brief The run-time reconfigurable config of a nodelet: the core config, the mutex guarding it and the
/// dynamic_reconfigure::Server. The nodelet supplies only how the .cfg fields apply to a core config.
///
/// Threading: the server calls back on its own thread; get() may be called from any callback thread at the
/// same time. A rejected change (apply throws, or Config::validate() names a problem) keeps the last accepted
/// config and logs "reconfigure rejected: <why>" under the nodelet's logger name.
#pragma once

#include <dynamic_reconfigure/server.h>
#include <ros/console.h>
#include <ros/node_handle.h>

#include <boost/bind/bind.hpp>
#include <boost/thread/mutex.hpp>
#include <boost/thread/recursive_mutex.hpp>

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>

namespace substation_perception
{
/// Config: copyable, with `std::string validate() const` ("" when valid). Fields: the generated .cfg type.
template <class Config, class Fields>
class ReconfigurableConfig
{
public:
  /// Writes the .cfg fields into *config (which holds the last accepted config); may throw to reject.
  using Apply = std::function<void(const Fields&, Config*)>;

  /// \brief Starts the server on pnh with `initial` as the config. `logger` is the nodelet's getName(), so the
  /// messages are named as NODELET_ERROR names them. `fields`, when given, is pushed to the server before the
  /// callback is set (the server then shows the values read from parameters, not the .cfg defaults). The
  /// server calls apply once from here with its current fields, as dynamic_reconfigure always does.
  void start(ros::NodeHandle& pnh, const Config& initial, Apply apply, const std::string& logger,
             const Fields* fields = nullptr)
  {
    {
      boost::mutex::scoped_lock lock(mutex_);
      config_ = initial;
    }
    apply_ = std::move(apply);
    logger_ = logger;
    server_.reset(new dynamic_reconfigure::Server<Fields>(server_mutex_, pnh));
    if (fields != nullptr) server_->updateConfig(*fields);
    server_->setCallback(
        boost::bind(&ReconfigurableConfig::onReconfigure, this, boost::placeholders::_1, boost::placeholders::_2));
  }

  /// \brief A copy of the config in force; *version (when given) grows by one with every accepted change, so a
  /// caller can tell when to pass a new config on to a stateful core object.
  Config get(std::uint64_t* version = nullptr) const
  {
    boost::mutex::scoped_lock lock(mutex_);
    if (version != nullptr) *version = version_;
    return config_;
  }

private:
  void onReconfigure(const Fields& fields, uint32_t)
  {
    Config c = get();
    std::string problem;
    try
    {
      apply_(fields, &c);
      problem = c.validate();
    }
    catch (const std::exception& e)
    {
      problem = e.what();
    }
    if (!problem.empty())
    {
      ROS_ERROR_NAMED(logger_, "reconfigure rejected: %s", problem.c_str());
      return;
    }
    boost::mutex::scoped_lock lock(mutex_);
    config_ = c;
    ++version_;
  }

  mutable boost::mutex mutex_;
  Config config_;
  std::uint64_t version_ = 0;
  Apply apply_;
  std::string logger_;
  boost::recursive_mutex server_mutex_;  // dynamic_reconfigure's own, held while it calls back
  std::unique_ptr<dynamic_reconfigure::Server<Fields>> server_;
};

}  // namespace substation_perception
