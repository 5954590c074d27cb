#include "substation_perception/ros/depth/box_depth_messages.h"

#include "substation_perception/common/config_error.h"

#include <boost/make_shared.hpp>

#include <algorithm>
#include <cstdio>

namespace substation_perception
{
core::Detection2D fromDepthDetectionMsg(const Detection& msg)
{
  core::Detection2D d;
  d.id = msg.id;
  d.class_name = msg.class_name;
  d.score = msg.score;
  d.roi_x = static_cast<int>(std::min<uint32_t>(msg.roi.x_offset, 1u << 30));
  d.roi_y = static_cast<int>(std::min<uint32_t>(msg.roi.y_offset, 1u << 30));
  d.roi_width = static_cast<int>(std::min<uint32_t>(msg.roi.width, 1u << 30));
  d.roi_height = static_cast<int>(std::min<uint32_t>(msg.roi.height, 1u << 30));
  return d;
}

std::string depthMethodName(core::DepthMethod method)
{
  return method == core::DepthMethod::kPaper ? "paper" : "robust";
}

core::DepthMethod parseDepthMethod(const std::string& name)
{
  if (name == "robust") return core::DepthMethod::kRobust;
  if (name == "paper") return core::DepthMethod::kPaper;
  throw core::ConfigError("~method", "must be 'robust' or 'paper', got '" + name + "'");
}

ObjectDistance toObjectDistanceMsg(const core::Detection2D& detection, const core::DepthResult& result,
                                   core::DepthMethod method, float clearance)
{
  ObjectDistance o;
  o.id = detection.id;
  o.class_name = detection.class_name;
  o.score = detection.score;
  o.position.x = result.position.x();
  o.position.y = result.position.y();
  o.position.z = result.position.z();
  o.distance = result.valid ? result.distance : 0.0f;
  o.n_points = static_cast<uint32_t>(result.n_points);
  o.spread = result.spread;
  o.method = method == core::DepthMethod::kPaper ? "paper" : (result.used_mask ? "robust_mask" : "robust_box");
  o.status = core::toString(result.status);
  o.valid = result.valid;
  o.clearance = clearance;
  return o;
}

ProximityAlertPtr toProximityAlertMsg(const core::ProximityEvent& event, const std_msgs::Header& header)
{
  ProximityAlertPtr alert = boost::make_shared<ProximityAlert>();
  alert->header = header;
  alert->id = event.id;
  alert->class_name = event.class_name;
  alert->distance = event.distance;
  alert->clearance = event.clearance;
  alert->active = event.active;
  alert->lost = event.lost;
  return alert;
}

visualization_msgs::MarkerArrayPtr makeDistanceMarkers(const ObjectDistanceArray& distances,
                                                       const std::vector<bool>& alert_active)
{
  visualization_msgs::MarkerArrayPtr markers = boost::make_shared<visualization_msgs::MarkerArray>();
  visualization_msgs::Marker clear;
  clear.header = distances.header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  markers->markers.push_back(clear);
  for (std::size_t i = 0; i < distances.objects.size(); ++i)
  {
    const ObjectDistance& o = distances.objects[i];
    if (!o.valid) continue;
    visualization_msgs::Marker m;
    m.header = distances.header;
    m.ns = "box_depth";
    m.id = o.id;
    m.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.position = o.position;
    m.pose.orientation.w = 1.0;
    char text[128];
    std::snprintf(text, sizeof(text), "%s %.2f m", o.class_name.c_str(), o.distance);
    m.text = text;
    m.scale.z = 0.12;
    const bool alert = i < alert_active.size() && alert_active[i];
    m.color.r = 1.0f;
    m.color.g = alert ? 0.2f : 1.0f;
    m.color.b = alert ? 0.2f : 1.0f;
    m.color.a = 1.0f;
    markers->markers.push_back(m);
  }
  return markers;
}

}  // namespace substation_perception
