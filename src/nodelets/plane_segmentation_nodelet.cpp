// PlaneSegmentation: points + segments -> faces (up to three near-orthogonal RANSAC planes per segment,
// with inlier indices). Thin glue around core::segmentPlanes; see doc/cuboid_fitting.md.
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/index_check.h"
#include "substation_perception/ros/common/reconfigurable_config.h"
#include "substation_perception/ros/common/synced_stage.h"
#include "substation_perception/ros/common/up_from_tf.h"

#include <substation_perception/FaceArray.h>
#include <substation_perception/PlaneSegmentationReconfigureConfig.h>
#include <substation_perception/SegmentArray.h>

#include <pluginlib/class_list_macros.hpp>

#include <algorithm>

namespace substation_perception
{
class PlaneSegmentationNodelet : public SyncedCloudStage<SegmentArray>
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    core::PlaneSegmentationConfig config;
    readParamsOrFail("PlaneSegmentation", [&] { config = readPlaneSegmentationConfig(*pnh_); });
    readSyncParams("segments");
    // Upright boxes: up lets a small far box seen on its corner be fitted as its visible surface
    // (doc/cuboid_fitting.md).
    pnh_->param("upright", upright_, false);
    std::string up_frame;
    pnh_->param<std::string>("up_frame", up_frame, "");
    if (upright_) up_.start(up_frame, "PlaneSegmentation");
    pub_ = advertise<FaceArray>(*nh_, "faces", 1);
    config_.start(*pnh_, config, &applyReconfigure, getName());
    startHealth("PlaneSegmentation");
    onInitPostProcess();
  }

  static void applyReconfigure(const PlaneSegmentationReconfigureConfig& rc, core::PlaneSegmentationConfig* c)
  {
    c->distance_threshold = rc.distance_threshold;
    c->threshold_grows_with_range = rc.threshold_grows_with_range;
    c->max_iterations = rc.max_iterations;
    c->min_iterations = std::min(c->min_iterations, c->max_iterations);
    c->max_planes = rc.max_planes;
    c->min_inliers = rc.min_inliers;
    c->orthogonality_tolerance_deg = rc.orthogonality_tolerance_deg;
  }

  void process(const CameraFrame& frame, const UpstreamConstPtr& segments) override
  {
    NODELET_DEBUG("PlaneSegmentation: received %s %p stamp %.6f", frame.kind(), frame.address(),
                  frame.header().stamp.toSec());
    FaceArrayPtr out = boost::make_shared<FaceArray>();
    out->header = frame.header();
    out->cloud_width = frame.width();
    out->cloud_height = frame.height();
    core::CloudView view;
    const std::string problem = checkFrame(frame, segments->cloud_width, segments->cloud_height, "segments", &view);
    if (!problem.empty()) return publishEmpty(pub_, out, problem);
    core::PlaneSegmentationConfig config = config_.get();
    if (upright_)
      config.up = up_.enabled() ? up_.at(frame.header(), "faces without the upright surface fit")
                                : Eigen::Vector3d(-Eigen::Vector3d::UnitY());  // the camera held level
    for (const Segment& s : segments->segments)
    {
      SegmentFaces faces;
      faces.id = s.id;
      faces.class_name = s.class_name;
      faces.score = s.score;
      faces.touches_border = s.touches_border;
      faces.n_points = static_cast<std::uint32_t>(s.indices.size());
      faces.status = s.status;
      if (faces.status.empty()) faces.status = checkIndices(s.indices, frame.width(), frame.height());
      if (faces.status.empty())
      {
        const core::PlaneSegmentationResult r = core::segmentPlanes(view, toIndices(s.indices), config);
        for (const core::PlaneFace& f : r.faces) faces.planes.push_back(toFacePlaneMsg(f));
        faces.status = statusText(r.status, r.message);
        if (!r.ok() && throttle_.pass("segments: id " + std::to_string(s.id) + " " + core::toString(r.status)))
          NODELET_WARN("segments: id %u: %s: no plane", s.id, faces.status.c_str());
      }
      out->objects.push_back(faces);
    }
    pub_.publish(out);
  }

  ReconfigurableConfig<core::PlaneSegmentationConfig, PlaneSegmentationReconfigureConfig> config_;
  ros::Publisher pub_;
  bool upright_ = false;
  UpFromTf up_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::PlaneSegmentationNodelet, nodelet::Nodelet)
