// BoxDepth: points + detections -> the distance of every detected object, text markers and proximity
// alerts. Thin glue around core::BoxDepthEstimator and core::ProximityMonitor; see doc/box_depth.md.
//
// Threading: the synchronizer may call process() from several threads of the manager; the estimator's
// scratch buffers and the alert state are guarded by state_mutex_, the config by its ReconfigurableConfig.
#include "substation_perception/depth/box_depth.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/reconfigurable_config.h"
#include "substation_perception/ros/common/synced_stage.h"
#include "substation_perception/ros/depth/box_depth_messages.h"
#include "substation_perception/ros/depth/box_depth_params.h"

#include <substation_perception/BoxDepthReconfigureConfig.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>
#include <substation_perception/ProximityAlert.h>

#include <visualization_msgs/MarkerArray.h>
#include <pluginlib/class_list_macros.hpp>

#include <string>
#include <vector>

namespace substation_perception
{
class BoxDepthNodelet : public SyncedCloudStage<InstanceSegmentation>
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    BoxDepthSettings settings;
    std::vector<std::string> ignored;
    // The setConfig calls validate too (the alerts' clearances, hysteresis, missed frames): inside, so a bad value
    // refuses the nodelet as the other parameters do. Outside it threw past the refusal's timer stop, and the
    // manager died (SIGSEGV; rostest box_depth BoxDepthBadParameters).
    readParamsOrFail("BoxDepth",
                     [&]
                     {
                       settings = readBoxDepthSettings(*pnh_, &ignored);
                       estimator_.setConfig(settings.depth);
                       monitor_.setConfig(settings.proximity);
                     });
    for (const std::string& cls : ignored)
      NODELET_WARN("~alerts/%s: unknown class (not in ~alert_known_classes): ignored", cls.c_str());
    const std::string table = clearanceTable(settings.proximity);
    NODELET_INFO("BoxDepth: method %s, ds %d, CR %.2f; alerts: %s (hysteresis %.2f m)",
                 depthMethodName(settings.depth.method).c_str(), settings.depth.downsample, settings.depth.center_rate,
                 table.empty() ? "none" : table.c_str(), settings.proximity.hysteresis);
    readSyncParams("detections");
    distances_pub_ = advertise<ObjectDistanceArray>(*nh_, "distances", 1);
    markers_pub_ = advertise<visualization_msgs::MarkerArray>(*nh_, "distance_markers", 1);
    alerts_pub_ = advertise<ProximityAlert>(*nh_, "proximity_alerts", 10);
    const BoxDepthReconfigureConfig fields = toReconfigureFields(settings);
    settings_.start(*pnh_, settings, &applyReconfigure, getName(), &fields);
    startHealth("BoxDepth");
    onInitPostProcess();
  }

  void process(const CameraFrame& frame, const UpstreamConstPtr& seg) override
  {
    ObjectDistanceArrayPtr out = boost::make_shared<ObjectDistanceArray>();
    out->header = frame.header();
    core::CloudView cloud_view;
    std::string problem;
    const std::string topic = frame.topic();
    if (!acceptStamp(frame.header().stamp, topic))
      problem = topic + ": stamp older than the last one: out of order";
    else if (!(problem = frame.view(&cloud_view)).empty())
      problem = topic + ": " + problem;
    if (!problem.empty()) return publishEmpty(distances_pub_, out, problem);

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
    for (const Detection& m : seg->detections) detections.push_back(fromDepthDetectionMsg(m));

    std::vector<core::DepthResult> results;
    std::vector<core::ProximityEvent> events;
    std::vector<float> clearances;
    std::vector<bool> alert_active;
    BoxDepthSettings settings;
    {
      boost::mutex::scoped_lock state_lock(state_mutex_);
      std::uint64_t version = 0;
      settings = settings_.get(&version);  // under state_mutex_: frames apply the versions in order
      if (version != applied_version_)
      {
        estimator_.setConfig(settings.depth);
        monitor_.setConfig(settings.proximity);
        applied_version_ = version;
      }
      results = estimator_.estimate(cloud_view, labels, detections);
      events = monitor_.update(detections, results);
      for (const core::Detection2D& d : detections)
      {
        clearances.push_back(static_cast<float>(monitor_.clearanceOf(d.class_name)));
        alert_active.push_back(monitor_.active(d.id, d.class_name));
      }
    }

    const bool alerts_configured = !settings.proximity.clearance.empty();
    for (std::size_t i = 0; i < detections.size(); ++i)
    {
      const core::DepthResult& r = results[i];
      out->objects.push_back(toObjectDistanceMsg(detections[i], r, settings.depth.method, clearances[i]));
      const ObjectDistance& o = out->objects.back();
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
      if (e.active)
        NODELET_WARN("PROXIMITY ALERT: %s %u at %.2f m, within its clearance of %.2f m", e.class_name.c_str(), e.id,
                     e.distance, e.clearance);
      else
        NODELET_INFO("proximity alert cleared: %s %u at %.2f m%s", e.class_name.c_str(), e.id, e.distance,
                     e.lost ? " (not seen any more)" : "");
      alerts_pub_.publish(toProximityAlertMsg(e, frame.header()));
    }
    if (markers_pub_.getNumSubscribers() > 0) markers_pub_.publish(makeDistanceMarkers(*out, alert_active));
    distances_pub_.publish(out);
  }

  ReconfigurableConfig<BoxDepthSettings, BoxDepthReconfigureConfig> settings_;
  boost::mutex state_mutex_;
  std::uint64_t applied_version_ = 0;  ///< the settings_ version the estimator and monitor have (state_mutex_)
  core::BoxDepthEstimator estimator_;
  core::ProximityMonitor monitor_;
  ros::Publisher distances_pub_, markers_pub_, alerts_pub_;
};
}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::BoxDepthNodelet, nodelet::Nodelet)
