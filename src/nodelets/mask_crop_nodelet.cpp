// MaskCrop: points + segmentation -> segments (per instance: organized indices of its valid points after
// mask erosion and depth gating). Thin glue around core::cropFrame; see doc/cuboid_fitting.md.
#include "substation_perception/chain/frame_crop.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/reconfigurable_config.h"
#include "substation_perception/ros/common/synced_stage.h"

#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/MaskCropReconfigureConfig.h>
#include <substation_perception/SegmentArray.h>

#include <pluginlib/class_list_macros.hpp>

namespace substation_perception
{
class MaskCropNodelet : public SyncedCloudStage<InstanceSegmentation>
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    core::MaskCropConfig config;
    readParamsOrFail("MaskCrop",
                     [&]
                     {
                       config = readMaskCropConfig(*pnh_);
                       options_ = readFrameCropOptions(*pnh_);
                       catalog_ = readCatalog(*pnh_, false);
                     });
    readSyncParams("segmentation");
    pub_ = advertise<SegmentArray>(*nh_, "segments", 1);
    config_.start(*pnh_, config, &applyReconfigure, getName());
    startHealth("MaskCrop");
    onInitPostProcess();
  }

  static void applyReconfigure(const MaskCropReconfigureConfig& rc, core::MaskCropConfig* c)
  {
    c->erode_px = rc.erode_px;
    c->min_points = rc.min_points;
    c->depth_gating = rc.depth_gating;
    c->depth_gap_m = rc.depth_gap;
    c->depth_gap_rel = rc.depth_gap_rel;
  }

  void process(const CameraFrame& frame, const UpstreamConstPtr& seg) override
  {
    NODELET_DEBUG("MaskCrop: received %s %p stamp %.6f", frame.kind(), frame.address(), frame.header().stamp.toSec());
    SegmentArrayPtr out = boost::make_shared<SegmentArray>();
    out->header = frame.header();
    out->cloud_width = frame.width();
    out->cloud_height = frame.height();
    const std::string frame_problem = check(frame, *seg);
    if (!frame_problem.empty()) return publishEmpty(pub_, out, frame_problem);
    core::CloudView cloud_view;
    core::LabelView label_view;
    frame.view(&cloud_view);
    makeLabelView(seg->labels, &label_view);
    std::vector<core::Detection2D> detections;
    detections.reserve(seg->detections.size());
    for (const Detection& d : seg->detections) detections.push_back(fromDetectionMsg(d));

    const core::MaskCropConfig config = config_.get();
    const core::FrameCrop crop = core::cropFrame(cloud_view, label_view, detections, catalog_, config, options_);
    for (std::size_t i = 0; i < crop.segments.size(); ++i)
    {
      out->segments.push_back(toSegmentMsg(seg->detections[i], crop.segments[i]));
      const std::string& status = out->segments.back().status;
      if (!status.empty() && throttle_.pass("segmentation: id " + std::to_string(seg->detections[i].id) + " " +
                                            core::toString(crop.segments[i].status)))
        NODELET_WARN("segmentation: id %u: %s: empty segment", seg->detections[i].id, status.c_str());
    }
    pub_.publish(out);
  }

  /// Frame-level checks, each naming the topic; "" when the pair is usable.
  std::string check(const CameraFrame& frame, const InstanceSegmentation& seg)
  {
    const std::string topic = frame.topic();
    if (!acceptStamp(frame.header().stamp, topic)) return topic + ": stamp older than the last one: out of order";
    core::CloudView cv;
    std::string problem = frame.view(&cv);
    if (!problem.empty()) return topic + ": " + problem;
    core::LabelView lv;
    problem = makeLabelView(seg.labels, &lv);
    if (!problem.empty()) return "segmentation: " + problem;
    if (seg.labels.width != frame.width() || seg.labels.height != frame.height())
      return "segmentation: label image " + std::to_string(seg.labels.width) + "x" + std::to_string(seg.labels.height) +
             " differs from the cloud's " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
             " (" + topic + "; the labels must be in its grid: register the depth to the colour image)";
    return std::string();
  }

  ReconfigurableConfig<core::MaskCropConfig, MaskCropReconfigureConfig> config_;
  core::FrameCropOptions options_;  // read once in onInit, then only read
  core::Catalog catalog_;
  ros::Publisher pub_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::MaskCropNodelet, nodelet::Nodelet)
