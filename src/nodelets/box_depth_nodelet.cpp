// BoxDepth: points + detections -> the distance of every detected object, text markers and proximity
// alerts. Thin glue around core::BoxDepthEstimator and core::ProximityMonitor; see doc/box_depth.md.
//
// Threading: the synchronizer may call process() from several threads of the manager; the estimator's
// scratch buffers and the alert state are guarded by state_mutex_, the config by config_mutex_.
#include "substation_perception/depth/box_depth.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/conversions.h"
#include "substation_perception/ros/keyed_throttle.h"
#include "substation_perception/ros/synced_stage.h"

#include <substation_perception/BoxDepthReconfigureConfig.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>
#include <substation_perception/ProximityAlert.h>

#include <dynamic_reconfigure/server.h>
#include <visualization_msgs/MarkerArray.h>
#include <pluginlib/class_list_macros.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <set>

namespace substation_perception
{
class BoxDepthNodelet : public SyncedCloudStage<InstanceSegmentation>
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    try
    {
      readConfig();
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("BoxDepth not started: %s", e.what());
      throw;
    }
    readSyncParams("detections");
    distances_pub_ = advertise<ObjectDistanceArray>(*nh_, "distances", 1);
    markers_pub_ = advertise<visualization_msgs::MarkerArray>(*nh_, "distance_markers", 1);
    alerts_pub_ = advertise<ProximityAlert>(*nh_, "proximity_alerts", 10);
    reconfigure_.reset(new dynamic_reconfigure::Server<BoxDepthReconfigureConfig>(reconfigure_mutex_, *pnh_));
    BoxDepthReconfigureConfig initial;
    initial.method = config_.method == core::DepthMethod::kPaper ? "paper" : "robust";
    initial.downsample = config_.downsample;
    initial.center_rate = config_.center_rate;
    initial.nearest_fraction = config_.nearest_fraction;
    initial.use_masks = config_.use_masks;
    initial.alert_hysteresis = proximity_.hysteresis;
    reconfigure_->updateConfig(initial);
    reconfigure_->setCallback(
        boost::bind(&BoxDepthNodelet::onReconfigure, this, boost::placeholders::_1, boost::placeholders::_2));
    onInitPostProcess();
  }

  static core::DepthMethod parseMethod(const std::string& name)
  {
    if (name == "robust") return core::DepthMethod::kRobust;
    if (name == "paper") return core::DepthMethod::kPaper;
    throw core::ConfigError("~method", "must be 'robust' or 'paper', got '" + name + "'");
  }

  void readConfig()
  {
    std::string method;
    pnh_->param<std::string>("method", method, "robust");
    config_.method = parseMethod(method);
    pnh_->param("downsample", config_.downsample, config_.downsample);
    pnh_->param("center_rate", config_.center_rate, config_.center_rate);
    pnh_->param("nearest_fraction", config_.nearest_fraction, config_.nearest_fraction);
    pnh_->param("use_masks", config_.use_masks, config_.use_masks);
    pnh_->param("bin_width", config_.bin_width, config_.bin_width);
    pnh_->param("min_points", config_.min_points, config_.min_points);
    const std::string problem = config_.validate();
    if (!problem.empty()) throw core::ConfigError("~", problem);
    estimator_.setConfig(config_);

    pnh_->param("alert_hysteresis", proximity_.hysteresis, proximity_.hysteresis);
    pnh_->param("alert_max_missed_frames", proximity_.max_missed_frames, proximity_.max_missed_frames);
    std::vector<std::string> known = core::equipmentClasses();
    pnh_->param("alert_known_classes", known, known);
    const std::set<std::string> known_set(known.begin(), known.end());
    XmlRpc::XmlRpcValue alerts;
    if (pnh_->getParam("alerts", alerts))
    {
      if (alerts.getType() != XmlRpc::XmlRpcValue::TypeStruct)
        throw core::ConfigError("~alerts", "must be a map class -> {clearance: metres}");
      for (auto it = alerts.begin(); it != alerts.end(); ++it)
      {
        const std::string cls = it->first;
        double clearance = 0.0;
        if (!pnh_->getParam("alerts/" + cls + "/clearance", clearance) && !pnh_->getParam("alerts/" + cls, clearance))
          throw core::ConfigError("~alerts/" + cls, "must be {clearance: metres} or a number");
        if (known_set.count(cls) == 0)
        {
          // A typo in the table must not pass silently, nor stop the node.
          NODELET_WARN("~alerts/%s: unknown class (not in ~alert_known_classes): ignored", cls.c_str());
          continue;
        }
        proximity_.clearance[cls] = clearance;
      }
    }
    monitor_.setConfig(proximity_);
    std::string table;
    for (const auto& c : proximity_.clearance)
    {
      char entry[96];
      std::snprintf(entry, sizeof(entry), "%s%s %.2f m", table.empty() ? "" : ", ", c.first.c_str(), c.second);
      table += entry;
    }
    NODELET_INFO("BoxDepth: method %s, ds %d, CR %.2f; alerts: %s (hysteresis %.2f m)", method.c_str(),
                 config_.downsample, config_.center_rate, table.empty() ? "none" : table.c_str(),
                 proximity_.hysteresis);
  }

  void onReconfigure(const BoxDepthReconfigureConfig& rc, uint32_t)
  {
    core::BoxDepthConfig c;
    core::ProximityConfig p;
    {
      boost::mutex::scoped_lock lock(config_mutex_);
      c = config_;
      p = proximity_;
    }
    try
    {
      c.method = parseMethod(rc.method);
    }
    catch (const core::ConfigError& e)
    {
      NODELET_ERROR("reconfigure rejected: %s", e.what());
      return;
    }
    c.downsample = rc.downsample;
    c.center_rate = rc.center_rate;
    c.nearest_fraction = rc.nearest_fraction;
    c.use_masks = rc.use_masks;
    p.hysteresis = rc.alert_hysteresis;
    const std::string problem = !c.validate().empty() ? c.validate() : p.validate();
    if (!problem.empty())
    {
      NODELET_ERROR("reconfigure rejected: %s", problem.c_str());
      return;
    }
    boost::mutex::scoped_lock lock(config_mutex_);
    config_ = c;
    proximity_ = p;
    config_changed_ = true;
  }

  void process(const CloudConstPtr& cloud, const UpstreamConstPtr& seg) override
  {
    ObjectDistanceArrayPtr out = boost::make_shared<ObjectDistanceArray>();
    out->header = cloud->header;
    core::CloudView cloud_view;
    std::string problem;
    if (!acceptStamp(cloud->header.stamp, "points"))
      problem = "points: stamp older than the last one: out of order";
    else if (!(problem = makeCloudView(*cloud, &cloud_view)).empty())
      problem = "points: " + problem;
    if (!problem.empty())
    {
      if (throttle_.pass(problem)) NODELET_WARN("%s: result empty", problem.c_str());
      distances_pub_.publish(out);
      return;
    }

    core::LabelView label_view;
    const core::LabelView* labels = nullptr;
    if (!seg->labels.data.empty() || seg->labels.width > 0 || seg->labels.height > 0)  // boxes only: no image
    {
      const std::string label_problem = makeLabelView(seg->labels, &label_view);
      if (!label_problem.empty())
      {
        if (throttle_.pass("detections: " + label_problem))
          NODELET_WARN("detections: %s: masks ignored, boxes used", label_problem.c_str());
      }
      else
      {
        labels = &label_view;
        if (label_view.width != cloud_view.width || label_view.height != cloud_view.height)
        {
          const std::string text = "detections: label image " + std::to_string(label_view.width) + "x" +
                                   std::to_string(label_view.height) + " differs from the cloud's " +
                                   std::to_string(cloud_view.width) + "x" + std::to_string(cloud_view.height);
          if (throttle_.pass(text)) NODELET_WARN("%s: masks ignored, boxes used (mask_size_mismatch)", text.c_str());
        }
      }
    }

    std::vector<core::Detection2D> detections;
    detections.reserve(seg->detections.size());
    for (const Detection& m : seg->detections)
    {
      core::Detection2D d;
      d.id = m.id;
      d.class_name = m.class_name;
      d.score = m.score;
      d.roi_x = static_cast<int>(std::min<uint32_t>(m.roi.x_offset, 1u << 30));
      d.roi_y = static_cast<int>(std::min<uint32_t>(m.roi.y_offset, 1u << 30));
      d.roi_width = static_cast<int>(std::min<uint32_t>(m.roi.width, 1u << 30));
      d.roi_height = static_cast<int>(std::min<uint32_t>(m.roi.height, 1u << 30));
      detections.push_back(d);
    }

    std::vector<core::DepthResult> results;
    std::vector<core::ProximityEvent> events;
    core::DepthMethod method;
    bool alerts_configured = false;
    std::vector<float> clearances;
    std::vector<bool> alert_active;
    {
      boost::mutex::scoped_lock state_lock(state_mutex_);
      {
        boost::mutex::scoped_lock lock(config_mutex_);
        if (config_changed_)
        {
          estimator_.setConfig(config_);
          monitor_.setConfig(proximity_);
          config_changed_ = false;
        }
        method = config_.method;
        alerts_configured = !proximity_.clearance.empty();
      }
      results = estimator_.estimate(cloud_view, labels, detections);
      events = monitor_.update(detections, results);
      for (const core::Detection2D& d : detections)
      {
        clearances.push_back(static_cast<float>(monitor_.clearanceOf(d.class_name)));
        alert_active.push_back(monitor_.active(d.id, d.class_name));
      }
    }

    for (std::size_t i = 0; i < detections.size(); ++i)
    {
      const core::DepthResult& r = results[i];
      ObjectDistance o;
      o.id = detections[i].id;
      o.class_name = detections[i].class_name;
      o.score = detections[i].score;
      o.position.x = r.position.x();
      o.position.y = r.position.y();
      o.position.z = r.position.z();
      o.distance = r.valid ? r.distance : 0.0f;
      o.n_points = static_cast<uint32_t>(r.n_points);
      o.spread = r.spread;
      o.method = method == core::DepthMethod::kPaper ? "paper" : (r.used_mask ? "robust_mask" : "robust_box");
      o.status = core::toString(r.status);
      o.valid = r.valid;
      o.clearance = clearances[i];
      out->objects.push_back(o);
      if (r.status != core::DepthStatus::kOk &&
          throttle_.pass("detections: id " + std::to_string(o.id) + " " + o.status))
        NODELET_WARN("detections: id %u (%s): %s%s", o.id, o.class_name.c_str(), o.status.c_str(),
                     r.valid ? ": estimated from what remains" : ": no distance");
      if (o.clearance <= 0.0f && alerts_configured &&
          throttle_.pass("detections: class " + o.class_name + " not in the alert table"))
        NODELET_WARN("detections: class '%s' is not in the alert table (~alerts): no proximity alert for it",
                     o.class_name.c_str());
    }

    for (const core::ProximityEvent& e : events)
    {
      ProximityAlertPtr alert = boost::make_shared<ProximityAlert>();
      alert->header = cloud->header;
      alert->id = e.id;
      alert->class_name = e.class_name;
      alert->distance = e.distance;
      alert->clearance = e.clearance;
      alert->active = e.active;
      alert->lost = e.lost;
      if (e.active)
        NODELET_WARN("PROXIMITY ALERT: %s %u at %.2f m, within its clearance of %.2f m", e.class_name.c_str(), e.id,
                     e.distance, e.clearance);
      else
        NODELET_INFO("proximity alert cleared: %s %u at %.2f m%s", e.class_name.c_str(), e.id, e.distance,
                     e.lost ? " (not seen any more)" : "");
      alerts_pub_.publish(alert);
    }
    if (markers_pub_.getNumSubscribers() > 0) markers_pub_.publish(makeMarkers(*out, alert_active));
    distances_pub_.publish(out);
  }

  static visualization_msgs::MarkerArrayPtr makeMarkers(const ObjectDistanceArray& distances,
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
      const bool alert = alert_active[i];
      m.color.r = 1.0f;
      m.color.g = alert ? 0.2f : 1.0f;
      m.color.b = alert ? 0.2f : 1.0f;
      m.color.a = 1.0f;
      markers->markers.push_back(m);
    }
    return markers;
  }

  core::BoxDepthConfig config_;
  core::ProximityConfig proximity_;
  bool config_changed_ = false;
  boost::mutex state_mutex_;
  core::BoxDepthEstimator estimator_;
  core::ProximityMonitor monitor_;
  ros::Publisher distances_pub_, markers_pub_, alerts_pub_;
  KeyedThrottle throttle_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<BoxDepthReconfigureConfig>> reconfigure_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::BoxDepthNodelet, nodelet::Nodelet)
