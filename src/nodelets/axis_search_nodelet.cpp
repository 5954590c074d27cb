// AxisSearch: points + faces -> rectangles (the minimum-area rectangle of each face's inliers: axes,
// extents, the 5 key points, corners, cut sides). Thin glue around core::searchAxes; see doc/cuboid_fitting.md.
#include "substation_perception/chain/axis_search.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/index_check.h"
#include "substation_perception/ros/common/reconfigurable_config.h"
#include "substation_perception/ros/common/synced_stage.h"

#include <substation_perception/AxisSearchReconfigureConfig.h>
#include <substation_perception/FaceArray.h>
#include <substation_perception/RectangleArray.h>

#include <pluginlib/class_list_macros.hpp>

namespace substation_perception
{
class AxisSearchNodelet : public SyncedCloudStage<FaceArray>
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    core::AxisSearchConfig config;
    readParamsOrFail("AxisSearch", [&] { config = readAxisSearchConfig(*pnh_); });
    readSyncParams("faces");
    pub_ = advertise<RectangleArray>(*nh_, "rectangles", 1);
    config_.start(*pnh_, config, &applyReconfigure, getName());
    startHealth("AxisSearch");
    onInitPostProcess();
  }

  static void applyReconfigure(const AxisSearchReconfigureConfig& rc, core::AxisSearchConfig* c)
  {
    c->refine_edges = rc.refine_edges;
    c->edge_band_px = rc.edge_band_px;
    c->mask_erode_px = rc.erode_px;
  }

  void process(const CameraFrame& frame, const UpstreamConstPtr& faces) override
  {
    NODELET_DEBUG("AxisSearch: received %s %p stamp %.6f", frame.kind(), frame.address(), frame.header().stamp.toSec());
    RectangleArrayPtr out = boost::make_shared<RectangleArray>();
    out->header = frame.header();
    out->cloud_width = frame.width();
    out->cloud_height = frame.height();
    core::CloudView view;
    const std::string problem = checkFrame(frame, faces->cloud_width, faces->cloud_height, "faces", &view);
    if (!problem.empty()) return publishEmpty(pub_, out, problem);
    const core::AxisSearchConfig config = config_.get();
    for (const SegmentFaces& f : faces->objects)
    {
      ObjectRectangles obj;
      obj.id = f.id;
      obj.class_name = f.class_name;
      obj.score = f.score;
      obj.touches_border = f.touches_border;
      obj.n_points = f.n_points;
      obj.status = f.status;
      for (const FacePlane& plane : f.planes)
      {
        if (!obj.status.empty()) break;
        obj.status = checkIndices(plane.inlier_indices, frame.width(), frame.height());
        if (!obj.status.empty()) break;
        const core::FaceRectangle r = core::searchAxes(view, fromFacePlaneMsg(plane), config);
        obj.rectangles.push_back(toFaceRectangleMsg(r));
        // Only the dominant face is essential; a failed side face is just left out of the pose.
        if (!r.ok() && obj.rectangles.size() == 1) obj.status = obj.rectangles.back().status;
      }
      if (obj.status.empty() && obj.rectangles.empty()) obj.status = "no_plane: the segment has no face";
      if (!obj.status.empty() && f.status.empty() && throttle_.pass("faces: id " + std::to_string(f.id) + obj.status))
        NODELET_WARN("faces: id %u: %s: no rectangle", f.id, obj.status.c_str());
      out->objects.push_back(obj);
    }
    pub_.publish(out);
  }

  ReconfigurableConfig<core::AxisSearchConfig, AxisSearchReconfigureConfig> config_;
  ros::Publisher pub_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::AxisSearchNodelet, nodelet::Nodelet)
