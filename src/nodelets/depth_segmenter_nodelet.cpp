// DepthSegmenter: points -> segmentation (InstanceSegmentation in the cloud's pixel grid) from depth alone, no
// network: the box-like objects in view, named by catalog class. Thin glue around core::DepthSegmenter; see
// doc/depth_segmenter.md.
//
// Threading: the cloud subscription is served one message at a time (queue 1, newest wins); the segmenter's
// scratch buffers belong to that callback. With ~depth_input the depth image and camera_info pairs come from one
// ExactTime synchroniser, one at a time as well.
#include "substation_perception/ros/chain/chain_params.h"
#include "substation_perception/ros/common/camera_frame.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/newest_wins.h"
#include "substation_perception/ros/common/stage_nodelet.h"
#include "substation_perception/ros/common/up_from_tf.h"
#include "substation_perception/ros/segment/depth_segmenter_params.h"
#include "substation_perception/ros/segment/segmentation_messages.h"
#include "substation_perception/segment/depth_segmenter.h"

#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <substation_perception/InstanceSegmentation.h>

#include <pluginlib/class_list_macros.hpp>

#include <boost/bind/bind.hpp>

#include <memory>
#include <string>

namespace substation_perception
{
class DepthSegmenterNodelet : public StageNodelet
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    core::DepthSegmenterConfig config;
    core::Catalog catalog;
    readParamsOrFail("DepthSegmenter",
                     [&]
                     {
                       config = readDepthSegmenterConfig(*pnh_);
                       catalog = readCatalog(*pnh_, true);
                       segmenter_.reset(new core::DepthSegmenter(config, catalog));
                     });
    // ~up_frame: a frame whose +z is up (map, odom, base_footprint). With it, floor planes are told from box tops.
    std::string up_frame;
    pnh_->param<std::string>("up_frame", up_frame, "");
    up_.start(up_frame, "DepthSegmenter");
    // ~depth_input: a driver's depth image and camera_info instead of the cloud (no colour then: depth alone).
    pnh_->param("depth_input", depth_input_, false);
    NODELET_INFO("DepthSegmenter: %zu catalog classes, %d px cells, up from %s", catalog.classes().size(),
                 config.cell_px, up_frame.empty() ? "nowhere (floor told by size only)" : up_frame.c_str());
    pub_ = advertise<InstanceSegmentation>(*nh_, "segmentation", 1);
    // For rviz's Image display; made only while someone watches. Also subscribes the cloud (NodeletLazy).
    image_pub_ = advertise<sensor_msgs::Image>(*nh_, "segmentation_image", 1);
    startHealth("DepthSegmenter");
    newest_.init([this](const CameraFrame& f) { process(f); },
                 [this] { health_->dropped(1, "superseded: a newer frame arrived before its turn (newest wins)"); },
                 postTo(nh_->getCallbackQueue(), this));
    onInitPostProcess();
  }

  void subscribe() override
  {
    if (!depth_input_)
    {
      sub_ = nh_->subscribe("points", 5, &DepthSegmenterNodelet::cloudCallback, this);
      return;
    }
    depth_sub_.subscribe(*nh_, "depth", 2);
    info_sub_.subscribe(*nh_, "camera_info", 2);
    sync_.reset(new Sync(Policy(5), depth_sub_, info_sub_));
    sync_->registerCallback(
        boost::bind(&DepthSegmenterNodelet::depthCallback, this, boost::placeholders::_1, boost::placeholders::_2));
  }
  void unsubscribe() override
  {
    sync_.reset();
    depth_sub_.unsubscribe();
    info_sub_.unsubscribe();
    sub_.shutdown();
  }

  // Newest wins (ros/common/newest_wins.h): the callbacks hand the frame over; segmenting runs in its own turn.
  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg)
  {
    CameraFrame frame;
    frame.cloud = msg;
    admit(frame);
  }
  void depthCallback(const sensor_msgs::ImageConstPtr& depth, const sensor_msgs::CameraInfoConstPtr& info)
  {
    CameraFrame frame;
    frame.depth = depth;
    frame.info = info;
    admit(frame);
  }
  void admit(const CameraFrame& frame)
  {
    if (health_) health_->input();
    newest_.admit(frame);
  }
  void process(const CameraFrame& frame)
  {
    const HealthFrame health(health_.get(), frame.header().stamp, false);
    // flush panels' seams show in colour, not in depth
    segmentFrame(frame, frame.cloud ? cloudColour(*frame.cloud) : core::CloudColour());
  }

  void segmentFrame(const CameraFrame& frame, const core::CloudColour& colour)
  {
    const std::string topic = frame.cloud ? sub_.getTopic() : depth_sub_.getTopic();
    core::CloudView view;
    const std::string problem = frame.view(&view);
    if (!problem.empty())  // points that cannot be read give an empty label image (0 x 0) with their header
      return publishEmpty(pub_, toMessage(core::InstanceMasks::empty(0, 0), frame.header()), topic + ": " + problem);
    core::DepthSegmenterStats stats;
    const core::InstanceMasks masks =
        segmenter_->segment(view, &stats, up_.at(frame.header(), "floor told by size only"), colour);
    if (stats.valid_cells == 0)
      return publishEmpty(pub_, toMessage(masks, frame.header()), topic + ": no valid point in the cloud");
    NODELET_DEBUG("DepthSegmenter: %d instances (%d unknown) from %d faces in %.1f ms", stats.instances, stats.unknown,
                  stats.faces, stats.ms);
    pub_.publish(toMessage(masks, frame.header()));
    if (image_pub_.getNumSubscribers() > 0) image_pub_.publish(overlayImage(masks, frame.header(), colour));
  }

  std::unique_ptr<core::DepthSegmenter> segmenter_;
  NewestWins<CameraFrame> newest_;
  UpFromTf up_;
  bool depth_input_ = false;
  ros::Subscriber sub_;
  using Policy = message_filters::sync_policies::ExactTime<sensor_msgs::Image, sensor_msgs::CameraInfo>;
  using Sync = message_filters::Synchronizer<Policy>;
  message_filters::Subscriber<sensor_msgs::Image> depth_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  std::unique_ptr<Sync> sync_;
  ros::Publisher pub_, image_pub_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::DepthSegmenterNodelet, nodelet::Nodelet)
