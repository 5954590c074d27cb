/// \file
/// \brief Base of the chain's stages that need the camera's points next to an upstream result:
/// lazy subscription (NodeletLazy), message_filters ExactTime or ApproximateTime sync,
/// and the one-output-per-accepted-input rule. The points are the organized cloud `points`, or with
/// `~depth_input` a driver's depth image `depth` (16UC1 mm / 32FC1 m) and its `camera_info`, read in place.
///
/// Threading: NodeletLazy runs callbacks on the multi-threaded queue by default; process() runs as a callback of its
/// own, one frame at a time per stage (NewestWins: a frame arriving before its turn waits, a newer one replaces it,
/// counted as dropped), so results are published in order. Subclasses still guard state the reconfigure callback
/// touches (the reconfigurable config in a ReconfigurableConfig).
#pragma once

#include "substation_perception/ros/common/camera_frame.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/index_check.h"
#include "substation_perception/ros/common/newest_wins.h"
#include "substation_perception/ros/common/stage_nodelet.h"

#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet_topic_tools/nodelet_lazy.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <boost/bind/bind.hpp>
#include <boost/thread/mutex.hpp>

#include <memory>
#include <string>

namespace substation_perception
{
template <class Upstream>
class SyncedCloudStage : public StageNodelet
{
protected:
  using CloudConstPtr = sensor_msgs::PointCloud2ConstPtr;
  using UpstreamConstPtr = boost::shared_ptr<const Upstream>;

  /// \brief Reads ~approximate_sync (false), ~queue_size (10) and ~depth_input (false); call from onInit after
  /// NodeletLazy::onInit().
  void readSyncParams(const std::string& upstream_topic)
  {
    upstream_topic_ = upstream_topic;
    pnh_->param("approximate_sync", approximate_sync_, false);
    pnh_->param("depth_input", depth_input_, false);
    pnh_->param("queue_size", queue_size_, 10);
    if (queue_size_ < 1)
    {
      NODELET_WARN("~queue_size %d < 1, using 1", queue_size_);
      queue_size_ = 1;
    }
    startNewestWins();
  }

  void subscribe() override
  {
    upstream_sub_.subscribe(*nh_, upstream_topic_, queue_size_);
    // The upstream results are the stage's inputs (a slower upstream is not a drop); one whose points never come
    // is dropped by the sync once more than its queue wait. subscribe() runs after onInit (StageNodelet), whose
    // startHealth made the health.
    if (health_)
      health_->setUnmatched(queue_size_, "no " + std::string(depth_input_ ? "depth image" : "cloud") +
                                             " with the stamp of the " + upstream_topic_ + " result (sync)");
    count_connection_ =
        upstream_sub_.registerCallback(boost::bind(&SyncedCloudStage::countUpstream, this, boost::placeholders::_1));
    if (depth_input_)
    {
      depth_sub_.subscribe(*nh_, "depth", queue_size_);
      info_sub_.subscribe(*nh_, "camera_info", queue_size_);
      if (approximate_sync_)
      {
        depth_approx_.reset(new DepthApproxSync(DepthApproxPolicy(queue_size_), depth_sub_, info_sub_, upstream_sub_));
        depth_approx_->registerCallback(boost::bind(&SyncedCloudStage::onDepth, this, boost::placeholders::_1,
                                                    boost::placeholders::_2, boost::placeholders::_3));
      }
      else
      {
        depth_exact_.reset(new DepthExactSync(DepthExactPolicy(queue_size_), depth_sub_, info_sub_, upstream_sub_));
        depth_exact_->registerCallback(boost::bind(&SyncedCloudStage::onDepth, this, boost::placeholders::_1,
                                                   boost::placeholders::_2, boost::placeholders::_3));
      }
      return;
    }
    cloud_sub_.subscribe(*nh_, "points", queue_size_);
    if (approximate_sync_)
    {
      approx_.reset(new ApproxSync(ApproxPolicy(queue_size_), cloud_sub_, upstream_sub_));
      approx_->registerCallback(
          boost::bind(&SyncedCloudStage::onPair, this, boost::placeholders::_1, boost::placeholders::_2));
    }
    else
    {
      exact_.reset(new ExactSync(ExactPolicy(queue_size_), cloud_sub_, upstream_sub_));
      exact_->registerCallback(
          boost::bind(&SyncedCloudStage::onPair, this, boost::placeholders::_1, boost::placeholders::_2));
    }
  }

  void unsubscribe() override
  {
    // The synchronizers hold connections to the subscribers: destroy them first.
    count_connection_.disconnect();
    exact_.reset();
    approx_.reset();
    depth_exact_.reset();
    depth_approx_.reset();
    cloud_sub_.unsubscribe();
    depth_sub_.unsubscribe();
    info_sub_.unsubscribe();
    upstream_sub_.unsubscribe();
  }

  /// \brief One synchronised (points, upstream) pair; must publish exactly one output.
  virtual void process(const CameraFrame& frame, const UpstreamConstPtr& upstream) = 0;

  /// \brief False when the stamp is older than the last one processed; the caller then warns and publishes
  /// an empty result. A jump back of more than a second is a clock reset (bag loop,
  /// restarted simulation): it is accepted and followed.
  bool acceptStamp(const ros::Time& stamp, const std::string& topic)
  {
    boost::mutex::scoped_lock lock(stamp_mutex_);
    if (!last_stamp_.isZero() && stamp < last_stamp_)
    {
      if ((last_stamp_ - stamp).toSec() <= 1.0) return false;
      NODELET_WARN_THROTTLE(5.0, "%s: time jumped back by %.1f s: clock reset, following it", topic.c_str(),
                            (last_stamp_ - stamp).toSec());
    }
    last_stamp_ = stamp;
    return true;
  }

  /// \brief The frame checks of a stage fed by an upstream stage: the cloud can be read in place, it has
  /// the size the upstream result was made for, and its stamp is in order. "" (and *view set) when usable,
  /// else the problem naming the topic.
  std::string checkFrame(const CameraFrame& frame, std::uint32_t made_for_width, std::uint32_t made_for_height,
                         const std::string& upstream_topic, core::CloudView* view)
  {
    const std::string topic = frame.topic();
    std::string problem = frame.view(view);
    if (!problem.empty()) return topic + ": " + problem;
    problem = checkCloudSize(made_for_width, made_for_height, frame.width(), frame.height());
    if (!problem.empty()) return upstream_topic + ": " + problem;
    if (!acceptStamp(frame.header().stamp, topic)) return topic + ": stamp older than the last one: out of order";
    return std::string();
  }

  bool approximate_sync_ = false;
  bool depth_input_ = false;
  int queue_size_ = 10;

private:
  void countUpstream(const UpstreamConstPtr&)
  {
    if (health_) health_->input();
  }

  void onPair(const CloudConstPtr& cloud, const UpstreamConstPtr& upstream)
  {
    Matched m;
    m.frame.cloud = cloud;
    m.upstream = upstream;
    admit(std::move(m));
  }
  void onDepth(const sensor_msgs::ImageConstPtr& depth, const sensor_msgs::CameraInfoConstPtr& info,
               const UpstreamConstPtr& upstream)
  {
    Matched m;
    m.frame.depth = depth;
    m.frame.info = info;
    m.upstream = upstream;
    admit(std::move(m));
  }

  /// One synchronised frame: newest wins (a frame that waited while the stage was busy and was replaced by a newer
  /// one is counted as dropped).
  struct Matched
  {
    CameraFrame frame;
    UpstreamConstPtr upstream;
  };
  void admit(Matched m) { newest_.admit(std::move(m)); }
  void startNewestWins()
  {
    newest_.init(
        [this](const Matched& f)
        {
          const HealthFrame health(health_.get(), f.frame.header().stamp, false);
          process(f.frame, f.upstream);
        },
        [this]
        {
          if (health_) health_->dropped(1, "superseded: a newer frame arrived before its turn (newest wins)");
        },
        postTo(nh_->getCallbackQueue(), this));
  }

  using ExactPolicy = message_filters::sync_policies::ExactTime<sensor_msgs::PointCloud2, Upstream>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<sensor_msgs::PointCloud2, Upstream>;
  using ExactSync = message_filters::Synchronizer<ExactPolicy>;
  using ApproxSync = message_filters::Synchronizer<ApproxPolicy>;
  using DepthExactPolicy =
      message_filters::sync_policies::ExactTime<sensor_msgs::Image, sensor_msgs::CameraInfo, Upstream>;
  using DepthApproxPolicy =
      message_filters::sync_policies::ApproximateTime<sensor_msgs::Image, sensor_msgs::CameraInfo, Upstream>;
  using DepthExactSync = message_filters::Synchronizer<DepthExactPolicy>;
  using DepthApproxSync = message_filters::Synchronizer<DepthApproxPolicy>;

  std::string upstream_topic_;
  message_filters::Subscriber<sensor_msgs::PointCloud2> cloud_sub_;
  message_filters::Subscriber<sensor_msgs::Image> depth_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  message_filters::Subscriber<Upstream> upstream_sub_;
  std::unique_ptr<ExactSync> exact_;
  std::unique_ptr<ApproxSync> approx_;
  std::unique_ptr<DepthExactSync> depth_exact_;
  std::unique_ptr<DepthApproxSync> depth_approx_;
  message_filters::Connection count_connection_;
  boost::mutex stamp_mutex_;
  ros::Time last_stamp_;
  NewestWins<Matched> newest_;
};

}  // namespace substation_perception
