#include "substation_perception/ros/depth/box_depth_params.h"

#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/depth/box_depth_messages.h"

#include <cstdio>
#include <set>

namespace substation_perception
{
std::string BoxDepthSettings::validate() const
{
  const std::string problem = depth.validate();
  return !problem.empty() ? problem : proximity.validate();
}

BoxDepthSettings readBoxDepthSettings(const ros::NodeHandle& pnh, std::vector<std::string>* ignored)
{
  BoxDepthSettings s;
  core::BoxDepthConfig& c = s.depth;
  std::string method;
  pnh.param<std::string>("method", method, "robust");
  c.method = parseDepthMethod(method);
  pnh.param("downsample", c.downsample, c.downsample);
  pnh.param("center_rate", c.center_rate, c.center_rate);
  pnh.param("nearest_fraction", c.nearest_fraction, c.nearest_fraction);
  pnh.param("use_masks", c.use_masks, c.use_masks);
  pnh.param("bin_width", c.bin_width, c.bin_width);
  pnh.param("min_points", c.min_points, c.min_points);
  const std::string problem = c.validate();
  if (!problem.empty()) throw core::ConfigError("~", problem);

  core::ProximityConfig& p = s.proximity;
  pnh.param("alert_hysteresis", p.hysteresis, p.hysteresis);
  pnh.param("alert_max_missed_frames", p.max_missed_frames, p.max_missed_frames);
  std::vector<std::string> known = core::equipmentClasses();
  pnh.param("alert_known_classes", known, known);
  const std::set<std::string> known_set(known.begin(), known.end());
  XmlRpc::XmlRpcValue alerts;
  if (pnh.getParam("alerts", alerts))
  {
    if (alerts.getType() != XmlRpc::XmlRpcValue::TypeStruct)
      throw core::ConfigError("~alerts", "must be a map class -> {clearance: metres}");
    for (auto it = alerts.begin(); it != alerts.end(); ++it)
    {
      const std::string cls = it->first;
      double clearance = 0.0;
      if (!pnh.getParam("alerts/" + cls + "/clearance", clearance) && !pnh.getParam("alerts/" + cls, clearance))
        throw core::ConfigError("~alerts/" + cls, "must be {clearance: metres} or a number");
      if (known_set.count(cls) == 0)
      {
        if (ignored != nullptr) ignored->push_back(cls);
        continue;
      }
      p.clearance[cls] = clearance;
    }
  }
  return s;
}

std::string clearanceTable(const core::ProximityConfig& proximity)
{
  std::string table;
  for (const auto& c : proximity.clearance)
  {
    char entry[96];
    std::snprintf(entry, sizeof(entry), "%s%s %.2f m", table.empty() ? "" : ", ", c.first.c_str(), c.second);
    table += entry;
  }
  return table;
}

BoxDepthReconfigureConfig toReconfigureFields(const BoxDepthSettings& settings)
{
  // From the generated defaults: a default-constructed config leaves its groups' bool `state` unset, and copying it
  // read an indeterminate bool (UBSan, scripts/test --sanitize).
  BoxDepthReconfigureConfig fields = BoxDepthReconfigureConfig::__getDefault__();
  fields.method = depthMethodName(settings.depth.method);
  fields.downsample = settings.depth.downsample;
  fields.center_rate = settings.depth.center_rate;
  fields.nearest_fraction = settings.depth.nearest_fraction;
  fields.use_masks = settings.depth.use_masks;
  fields.alert_hysteresis = settings.proximity.hysteresis;
  return fields;
}

void applyReconfigure(const BoxDepthReconfigureConfig& fields, BoxDepthSettings* settings)
{
  settings->depth.method = parseDepthMethod(fields.method);
  settings->depth.downsample = fields.downsample;
  settings->depth.center_rate = fields.center_rate;
  settings->depth.nearest_fraction = fields.nearest_fraction;
  settings->depth.use_masks = fields.use_masks;
  settings->proximity.hysteresis = fields.alert_hysteresis;
}

}  // namespace substation_perception
