#include "substation_perception/ros/map/services.h"

#include "substation_perception/common/config_error.h"
#include "substation_perception/map/map_store.h"
#include "substation_perception/ros/map/messages.h"

#include <ros/console.h>

namespace substation_perception
{
MapServices::MapServices(MapState* state, const MapServicesConfig& config, const std::string& logger)
  : state_(state), config_(config), logger_(logger)
{
}

void MapServices::advertise(ros::NodeHandle& pnh)
{
  servers_.push_back(pnh.advertiseService("save_map", &MapServices::onSave, this));
  servers_.push_back(pnh.advertiseService("load_map", &MapServices::onLoad, this));
  servers_.push_back(pnh.advertiseService("reset", &MapServices::onReset, this));
  servers_.push_back(pnh.advertiseService("clear_bbx", &MapServices::onClearBox, this));
  servers_.push_back(pnh.advertiseService("list_enclosures", &MapServices::onList, this));
  servers_.push_back(pnh.advertiseService("get_inspection_path", &MapServices::onGetPath, this));
}

void MapServices::loadOnStart()
{
  if (config_.directory.empty() || !core::mapExists(config_.directory, config_.name)) return;
  std::string message;
  if (load(config_.name, &message))
  {
    ROS_INFO_NAMED(logger_, "EnclosureMap: %s", message.c_str());
    return;
  }
  autosave_blocked_ = true;
  ROS_ERROR_NAMED(logger_,
                  "EnclosureMap: %s; starting with an empty map, autosave off until save_map, load_map or "
                  "reset is called",
                  message.c_str());
}

std::string MapServices::autosave()
{
  if (autosave_blocked_)
    return "autosave off: the map on disk could not be loaded (save_map, load_map or reset turns it on)";
  std::string message;
  return save(config_.name, "autosave", &message) ? std::string() : message;
}

void MapServices::saveOnShutdown()
{
  if (!config_.directory.empty()) save(config_.name, "shutdown");
}

bool MapServices::save(const std::string& name, const std::string& why, std::string* message)
{
  boost::mutex::scoped_lock lock(state_->mutex);
  try
  {
    if (config_.directory.empty()) throw core::ConfigError("map_directory", "not set: nowhere to save");
    const core::SavedMapInfo info =
        core::saveMap(config_.directory, name, state_->map, state_->registry, config_.map_frame);
    const std::string m = why + " save: " + std::to_string(info.enclosures) + " enclosures, " +
                          std::to_string(info.octree_bytes) + " bytes of octree -> " + info.yaml_path;
    ROS_DEBUG_NAMED(logger_, "%s", m.c_str());
    if (message) *message = m;
    return true;
  }
  catch (const std::exception& e)
  {
    const std::string m = why + " save of '" + name + "' failed: " + e.what();
    if (throttle_.pass(m)) ROS_ERROR_NAMED(logger_, "%s", m.c_str());
    if (message) *message = m;
    return false;
  }
}

bool MapServices::load(const std::string& name, std::string* message)
{
  boost::mutex::scoped_lock lock(state_->mutex);
  try
  {
    if (config_.directory.empty()) throw core::ConfigError("map_directory", "not set: nowhere to load from");
    core::loadMap(config_.directory, name, &state_->map, &state_->registry);
    *message = "loaded '" + name + "' from " + config_.directory + ": " +
               std::to_string(state_->registry.enclosures().size()) + " enclosures, " +
               std::to_string(state_->map.leafCount()) + " leaves";
    return true;
  }
  catch (const std::exception& e)
  {
    *message = "cannot load '" + name + "': " + e.what() + " (current map unchanged)";
    return false;
  }
}

bool MapServices::onSave(SaveMap::Request& req, SaveMap::Response& res)
{
  const std::string name = req.name.empty() ? config_.name : req.name;
  const std::string bad = core::checkMapName(name);
  if (!bad.empty())
  {
    res.success = false;
    res.message = bad;
    ROS_WARN_NAMED(logger_, "save_map rejected: %s", bad.c_str());
    return true;
  }
  res.success = save(name, "requested", &res.message);
  if (res.success)
  {
    res.path = config_.directory + "/" + name + ".yaml";
    if (name == config_.name) autosave_blocked_ = false;
  }
  return true;
}

bool MapServices::onLoad(LoadMap::Request& req, LoadMap::Response& res)
{
  const std::string name = req.name.empty() ? config_.name : req.name;
  res.success = load(name, &res.message);
  if (res.success)
  {
    ROS_INFO_NAMED(logger_, "%s", res.message.c_str());
    boost::mutex::scoped_lock lock(state_->mutex);
    res.enclosures = static_cast<std::uint32_t>(state_->registry.enclosures().size());
    if (name == config_.name) autosave_blocked_ = false;
  }
  else
    ROS_WARN_NAMED(logger_, "load_map: %s", res.message.c_str());
  return true;
}

bool MapServices::onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  boost::mutex::scoped_lock lock(state_->mutex);
  state_->map.clear();
  state_->registry.clear();
  autosave_blocked_ = false;
  ROS_INFO_NAMED(logger_, "map and registry reset");
  return true;
}

bool MapServices::onClearBox(ClearBox::Request& req, ClearBox::Response& res)
{
  const Eigen::Vector3d lo(req.min.x, req.min.y, req.min.z), hi(req.max.x, req.max.y, req.max.z);
  if (!lo.allFinite() || !hi.allFinite() || (lo.array() > hi.array()).any())
  {
    res.success = false;
    res.message = "min must be finite and <= max on every axis";
    return true;
  }
  boost::mutex::scoped_lock lock(state_->mutex);
  res.cleared_voxels = static_cast<std::uint32_t>(state_->map.clearBox(lo, hi));
  res.removed_enclosures = static_cast<std::uint32_t>(state_->registry.clearBox(lo, hi));
  res.success = true;
  return true;
}

bool MapServices::onList(ListEnclosures::Request& req, ListEnclosures::Response& res)
{
  boost::mutex::scoped_lock lock(state_->mutex);
  res.enclosures.header.frame_id = config_.map_frame;
  res.enclosures.header.stamp = ros::Time::now();
  for (const core::Enclosure& e : state_->registry.enclosures())
    if (e.confirmed || req.include_tentative) res.enclosures.enclosures.push_back(toEnclosureMsg(e));
  return true;
}

bool MapServices::onGetPath(GetInspectionPath::Request& req, GetInspectionPath::Response& res)
{
  core::InspectionPathRequest r = config_.inspection;
  r.face = req.face;
  if (req.standoff > 0.0) r.standoff = req.standoff;
  if (req.step > 0.0) r.step = req.step;
  boost::mutex::scoped_lock lock(state_->mutex);
  std::string error;
  std_msgs::Header header;
  header.frame_id = config_.map_frame;
  header.stamp = ros::Time::now();
  res.success = makeInspectionPath(state_->registry, req.id, r, header, &res.path, &res.face, &error);
  res.message = error;
  return true;
}

}  // namespace substation_perception
