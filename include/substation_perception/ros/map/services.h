/// \file
/// \brief The enclosure map's services (save_map, load_map, reset, clear_bbx, list_enclosures,
/// get_inspection_path) and its persistence (load on start, autosave, the save on shutdown), operating on a
/// MapState the caller owns. The handlers take Request / Response, so they run without a master; advertise()
/// puts them on a node handle.
///
/// Threading: every handler and save / load takes state->mutex. The
/// autosave block is atomic, as the autosave timer and the services may run on different threads.
#pragma once

#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/inspection_path.h"
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/ros/common/keyed_throttle.h"

#include <substation_perception/ClearBox.h>
#include <substation_perception/GetInspectionPath.h>
#include <substation_perception/ListEnclosures.h>
#include <substation_perception/LoadMap.h>
#include <substation_perception/SaveMap.h>

#include <ros/node_handle.h>
#include <ros/service_server.h>
#include <std_srvs/Empty.h>

#include <boost/thread/mutex.hpp>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
/// \brief The map and the registry, and the mutex guarding both.
struct MapState
{
  MapState(const core::OccupancyMapConfig& map_config, const core::EnclosureRegistryConfig& registry_config)
    : map(map_config), registry(registry_config)
  {
  }
  boost::mutex mutex;
  core::OccupancyMap map;
  core::EnclosureRegistry registry;
};

/// \brief Where the map is saved and what the services default to (nodelet: ~map_frame, ~map_directory,
/// ~map_name, ~inspection/*).
struct MapServicesConfig
{
  std::string map_frame = "map";
  std::string directory;  ///< "": nowhere to save or load
  std::string name = "map";
  core::InspectionPathRequest inspection;
};

class MapServices
{
public:
  /// \brief `logger` names the log messages (the nodelet's getName()). state must outlive this object.
  MapServices(MapState* state, const MapServicesConfig& config, const std::string& logger);

  /// \brief Advertises the six services on pnh (private: ~save_map, ...).
  void advertise(ros::NodeHandle& pnh);

  /// \brief ~load_on_start: loads the map named config.name when it exists. A map that exists but cannot be read
  /// blocks the autosave (never overwrite what may be the only copy of a day's work) until save_map, load_map or
  /// reset. Logs what happened.
  void loadOnStart();
  /// \brief The autosave timer: saves config.name unless blocked. The problem when it did not save ("" when it did),
  /// for the nodelet's health; the next period tries again.
  std::string autosave();
  /// \brief The last save when the nodelet is unloaded (when a directory is set).
  void saveOnShutdown();
  bool autosaveBlocked() const { return autosave_blocked_; }

  /// \brief Saves as `name`; `why` ("requested", "autosave", "shutdown") starts the message. False and the
  /// reason (logged, throttled) when it fails.
  bool save(const std::string& name, const std::string& why, std::string* message = nullptr);
  /// \brief Loads `name` only when it reads and checks completely; otherwise the current map is unchanged.
  bool load(const std::string& name, std::string* message);

  bool onSave(SaveMap::Request& req, SaveMap::Response& res);
  bool onLoad(LoadMap::Request& req, LoadMap::Response& res);
  bool onReset(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool onClearBox(ClearBox::Request& req, ClearBox::Response& res);
  bool onList(ListEnclosures::Request& req, ListEnclosures::Response& res);
  bool onGetPath(GetInspectionPath::Request& req, GetInspectionPath::Response& res);

  const MapServicesConfig& config() const { return config_; }

private:
  MapState* state_;
  const MapServicesConfig config_;
  const std::string logger_;
  KeyedThrottle throttle_;
  std::atomic<bool> autosave_blocked_{false};
  std::vector<ros::ServiceServer> servers_;
};

}  // namespace substation_perception
