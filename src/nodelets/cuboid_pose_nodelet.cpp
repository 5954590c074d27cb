// CuboidPose: rectangles + catalog -> cuboids (which face of the known box is visible, 6-DoF pose with
// covariance, fit quality), rviz markers and one tf frame per cuboid. Needs no cloud: the rectangles
// carry all the geometry. Thin glue around core::estimateCuboid; see doc/cuboid_fitting.md.
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/chain/cuboid_tracks.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/common/detection.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/chain/cuboid_markers.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/newest_wins.h"
#include "substation_perception/ros/common/reconfigurable_config.h"
#include "substation_perception/ros/common/stage_nodelet.h"
#include "substation_perception/ros/common/up_from_tf.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/CuboidPoseReconfigureConfig.h>
#include <substation_perception/RectangleArray.h>

#include <tf2_ros/transform_broadcaster.h>
#include <pluginlib/class_list_macros.hpp>

#include <cmath>

namespace substation_perception
{
/// What ~reconfigure changes: the core config and whether tf frames are broadcast.
struct CuboidPoseSettings
{
  core::CuboidPoseConfig pose;
  bool publish_tf = true;
  std::string validate() const { return pose.validate(); }
};

class CuboidPoseNodelet : public StageNodelet
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    CuboidPoseSettings settings;
    readParamsOrFail("CuboidPose",
                     [&]
                     {
                       settings.pose = readCuboidPoseConfig(*pnh_);
                       catalog_ = readCatalog(*pnh_, true);
                       pnh_->param("queue_size", queue_size_, 10);
                       if (queue_size_ < 1) throw core::ConfigError("queue_size", "must be >= 1");
                       pnh_->param("track_timeout", track_timeout_, track_timeout_);
                       if (!(track_timeout_ >= 0.0 && std::isfinite(track_timeout_)))
                         throw core::ConfigError("track_timeout", "must be >= 0 s (0: no track)");
                     });
    pnh_->param("publish_tf", settings.publish_tf, true);
    pnh_->param<std::string>("tf_prefix", tf_prefix_, "cuboid_");
    tracks_ = core::CuboidTracks(track_timeout_);
    std::string up_frame;
    pnh_->param<std::string>("up_frame", up_frame, "");
    up_.start(up_frame, "CuboidPose");
    if (settings.pose.upright)
      NODELET_INFO("CuboidPose: enclosures upright, up from %s",
                   up_frame.empty() ? "the camera held level (-y; set ~up_frame)" : up_frame.c_str());
    cuboid_pub_ = advertise<CuboidArray>(*nh_, "cuboids", 1);
    marker_pub_ = advertise<visualization_msgs::MarkerArray>(*nh_, "cuboid_markers", 1);
    tf_.reset(new tf2_ros::TransformBroadcaster());
    settings_.start(*pnh_, settings, &applyReconfigure, getName());
    NODELET_INFO("CuboidPose: %zu catalog classes", catalog_.classes().size());
    startHealth("CuboidPose");
    newest_.init([this](const RectangleArrayConstPtr& r) { process(r); },
                 [this] { health_->dropped(1, "superseded: a newer frame arrived before its turn (newest wins)"); },
                 postTo(nh_->getCallbackQueue(), this));
    onInitPostProcess();
  }

  void subscribe() override
  {
    sub_ = nh_->subscribe("rectangles", queue_size_, &CuboidPoseNodelet::onRectangles, this);
  }
  void unsubscribe() override { sub_.shutdown(); }

  static void applyReconfigure(const CuboidPoseReconfigureConfig& rc, CuboidPoseSettings* s)
  {
    s->pose.partial_tolerance_rel = rc.partial_tolerance;
    s->publish_tf = rc.publish_tf;
  }

  /// Newest wins, as in the synced stages: a frame that waited for its turn and was replaced is dropped.
  void onRectangles(const RectangleArrayConstPtr& rects)
  {
    if (health_) health_->input();
    newest_.admit(rects);
  }

  void process(const RectangleArrayConstPtr& rects)
  {
    const HealthFrame health(health_.get(), rects->header.stamp, false);
    boost::mutex::scoped_lock lock(mutex_);  // the track map and the stamp; one frame at a time
    CuboidPoseSettings settings = settings_.get();
    CuboidArrayPtr out = boost::make_shared<CuboidArray>();
    out->header = rects->header;
    if (!last_stamp_.isZero() && rects->header.stamp < last_stamp_)
    {
      const double back = (last_stamp_ - rects->header.stamp).toSec();
      if (back <= 1.0)
      {
        if (throttle_.pass("rectangles: out of order"))
          NODELET_WARN("rectangles: stamp %.3f older than the last %.3f: out of order, result empty",
                       rects->header.stamp.toSec(), last_stamp_.toSec());
        return cuboid_pub_.publish(out);
      }
      // A clock reset (bag loop, restarted simulation), as the synced stages take it: start the tracks over.
      NODELET_WARN_THROTTLE(5.0, "rectangles: time jumped back by %.1f s: clock reset, following it", back);
      tracks_.clear();
    }
    last_stamp_ = rects->header.stamp;
    // With ~up_frame the tracks are kept in that (fixed) frame, so that they follow the camera's turns; else in
    // the camera frame (right while the camera turns little within ~track_timeout).
    Eigen::Matrix3d R_cam_fixed;
    const bool fixed = up_.applyTo(rects->header, &settings.pose, &R_cam_fixed);

    for (const ObjectRectangles& obj : rects->objects)
    {
      if (!obj.status.empty()) continue;  // upstream already said why (throttled there)
      std::vector<core::FaceRectangle> faces;
      for (const FaceRectangle& r : obj.rectangles)
        if (r.status.empty()) faces.push_back(fromFaceRectangleMsg(r));
      if (faces.empty()) continue;
      const Eigen::Vector3d* dims = catalog_.find(obj.class_name);
      if (dims == nullptr && obj.class_name != core::kUnknownClass &&
          throttle_.pass("rectangles: unknown class " + obj.class_name))
        NODELET_WARN("rectangles: class '%s' (id %u) is not in the catalog: face pose only", obj.class_name.c_str(),
                     obj.id);
      // The canonical frame among a box's symmetric equivalents follows the same id's last pose, and where this
      // frame's sides fit several faces, a decided last pose picks the face.
      const core::CuboidEstimate e = tracks_.estimate(obj.id, obj.class_name, rects->header.stamp.toSec(), faces, dims,
                                                      settings.pose, fixed ? &R_cam_fixed : nullptr);
      if (!e.ok())
      {
        if (throttle_.pass("rectangles: id " + std::to_string(obj.id) + core::toString(e.status)))
          NODELET_WARN("rectangles: id %u: %s: no pose", obj.id, statusText(e.status, e.message).c_str());
        continue;
      }
      out->cuboids.push_back(toCuboidMsg(e, obj.id, obj.class_name, obj.score, obj.n_points));
    }

    if (settings.publish_tf && !out->cuboids.empty()) publishTf(*out);
    if (marker_pub_.getNumSubscribers() > 0) marker_pub_.publish(makeCuboidMarkers(*out, rects.get(), "fit"));
    cuboid_pub_.publish(out);
  }

  void publishTf(const CuboidArray& cuboids)
  {
    std::vector<geometry_msgs::TransformStamped> transforms;
    for (const Cuboid& c : cuboids.cuboids)
    {
      geometry_msgs::TransformStamped t;
      t.header = cuboids.header;
      t.child_frame_id = tf_prefix_ + std::to_string(c.id);
      t.transform.translation.x = c.pose.pose.position.x;
      t.transform.translation.y = c.pose.pose.position.y;
      t.transform.translation.z = c.pose.pose.position.z;
      t.transform.rotation = c.pose.pose.orientation;
      transforms.push_back(t);
    }
    tf_->sendTransform(transforms);
  }

  ReconfigurableConfig<CuboidPoseSettings, CuboidPoseReconfigureConfig> settings_;
  UpFromTf up_;
  core::Catalog catalog_;  // read once in onInit, then only read
  std::string tf_prefix_;
  double track_timeout_ = 1.0;
  int queue_size_ = 10;
  NewestWins<RectangleArrayConstPtr> newest_;
  core::CuboidTracks tracks_;
  ros::Time last_stamp_;
  boost::mutex mutex_;
  ros::Subscriber sub_;
  ros::Publisher cuboid_pub_, marker_pub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::CuboidPoseNodelet, nodelet::Nodelet)
