// FitCuboidsServer: the whole chain as one service call (the request/response design of the
// cuboid-fitting paper). Same parameters as the stage nodelets; see doc/cuboid_fitting.md.
//
// Threading: service calls may arrive on several threads; the configs and catalog are read-only.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/keyed_throttle.h"
#include "substation_perception/ros/common/stage_health.h"
#include "substation_perception/ros/common/up_from_tf.h"

#include <substation_perception/FitCuboids.h>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>

namespace substation_perception
{
class FitCuboidsServerNodelet : public nodelet::Nodelet
{
private:
  void onInit() override
  {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      config_.mask_crop = readMaskCropConfig(pnh);
      const core::FrameCropOptions options = readFrameCropOptions(pnh);
      config_.use_detection_roi = options.use_detection_roi;
      config_.gate_by_catalog = options.gate_by_catalog;
      config_.plane_segmentation = readPlaneSegmentationConfig(pnh);
      config_.axis_search = readAxisSearchConfig(pnh);
      config_.cuboid_pose = readCuboidPoseConfig(pnh);
      catalog_ = readCatalog(pnh, true);
      const std::string problem = config_.validate();
      if (!problem.empty()) throw core::ConfigError(pnh.getNamespace(), problem);
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("FitCuboidsServer not started: %s", e.what());
      throw;
    }
    std::string up_frame;
    pnh.param<std::string>("up_frame", up_frame, "");
    up_.start(up_frame, "FitCuboidsServer");
    HealthThresholds thresholds;
    thresholds.stale_s = 1e9;  // a service is called when needed: no calls for a while is no problem
    // Before the service: a call may come while onInit goes on.
    health_.reset(new StageHealth(getName(), "FitCuboidsServer", readHealthThresholds(pnh, thresholds)));
    health_reporter_.start(getNodeHandle(), pnh, health_.get());
    server_ = getNodeHandle().advertiseService("fit_cuboids", &FitCuboidsServerNodelet::serve, this);
    NODELET_INFO("FitCuboidsServer: service %s ready (%zu catalog classes)", server_.getService().c_str(),
                 catalog_.classes().size());
  }

  bool serve(FitCuboids::Request& req, FitCuboids::Response& res)
  {
    const HealthFrame health(health_.get(), ros::Time());  // a request's cloud may be of any age
    res.cuboids.header = req.cloud.header;
    core::CloudView cloud;
    core::LabelView labels;
    std::string problem = makeCloudView(req.cloud, &cloud);
    if (!problem.empty()) problem = "cloud: " + problem;
    if (problem.empty() && !(problem = makeLabelView(req.segmentation.labels, &labels)).empty())
      problem = "segmentation: " + problem;
    if (!problem.empty())
    {
      // A bad request is answered (all instances failed, saying why), not refused: the client learns why.
      if (throttle_.pass(problem)) NODELET_WARN("fit_cuboids: %s", problem.c_str());
      health_->empty("fit_cuboids: " + problem);
      res.status.assign(req.segmentation.detections.size(), problem);
      return true;
    }
    std::vector<core::Detection2D> detections;
    for (const Detection& d : req.segmentation.detections) detections.push_back(fromDetectionMsg(d));
    core::CuboidPipelineConfig config = config_;
    up_.applyTo(req.cloud.header, &config.cuboid_pose);
    const core::FrameFit fit = core::fitCuboids(cloud, labels, detections, catalog_, config);
    for (const core::InstanceFit& i : fit.instances)
    {
      res.status.push_back(statusText(i.status, i.message));
      if (i.ok())
        res.cuboids.cuboids.push_back(
            toCuboidMsg(i.cuboid, i.id, i.class_name, i.score, static_cast<std::uint32_t>(i.segment.indices.size())));
    }
    res.time_ms = static_cast<float>(fit.total_ms);
    NODELET_DEBUG("fit_cuboids: %zu of %zu instances fitted in %.2f ms", res.cuboids.cuboids.size(), detections.size(),
                  fit.total_ms);
    return true;
  }

  core::CuboidPipelineConfig config_;
  core::Catalog catalog_;
  UpFromTf up_;
  ros::ServiceServer server_;
  KeyedThrottle throttle_;
  std::unique_ptr<StageHealth> health_;
  HealthReporter health_reporter_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::FitCuboidsServerNodelet, nodelet::Nodelet)
