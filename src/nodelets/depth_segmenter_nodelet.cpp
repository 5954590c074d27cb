// DepthSegmenter: points -> segmentation (InstanceSegmentation in the cloud's pixel grid) from depth alone, no
// network: the box-like objects in view, named by catalog class. Thin glue around core::DepthSegmenter; see
// doc/depth_segmenter.md.
//
// Threading: the cloud subscription is served one message at a time (queue 1, newest wins); the segmenter's
// scratch buffers belong to that callback.
#include "substation_perception/ros/chain_params.h"
#include "substation_perception/ros/conversions.h"
#include "substation_perception/ros/depth_segmenter_params.h"
#include "substation_perception/ros/segmentation_messages.h"
#include "substation_perception/ros/stage_nodelet.h"
#include "substation_perception/segment/depth_segmenter.h"

#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <substation_perception/InstanceSegmentation.h>

#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <pluginlib/class_list_macros.hpp>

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
    pnh_->param<std::string>("up_frame", up_frame_, "");
    if (!up_frame_.empty())
    {
      tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(10.0)));
      tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_));
    }
    NODELET_INFO("DepthSegmenter: %zu catalog classes, %d px cells, up from %s", catalog.classes().size(),
                 config.cell_px, up_frame_.empty() ? "nowhere (floor told by size only)" : up_frame_.c_str());
    pub_ = advertise<InstanceSegmentation>(*nh_, "segmentation", 1);
    // For rviz's Image display; made only while someone watches. Also subscribes the cloud (NodeletLazy).
    image_pub_ = advertise<sensor_msgs::Image>(*nh_, "segmentation_image", 1);
    onInitPostProcess();
  }

  void subscribe() override { sub_ = nh_->subscribe("points", 1, &DepthSegmenterNodelet::cloudCallback, this); }
  void unsubscribe() override { sub_.shutdown(); }

  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg)
  {
    core::CloudView view;
    const std::string problem = makeCloudView(*msg, &view);
    if (!problem.empty())  // a cloud that cannot be read gives an empty label image (0 x 0) with its header
      return publishEmpty(pub_, toMessage(core::InstanceMasks::empty(0, 0), msg->header),
                          sub_.getTopic() + ": " + problem);
    core::DepthSegmenterStats stats;
    const core::CloudColour colour = cloudColour(*msg);  // flush panels' seams show in colour, not in depth
    const core::InstanceMasks masks = segmenter_->segment(view, &stats, up(msg->header), colour);
    if (stats.valid_cells == 0)
      return publishEmpty(pub_, toMessage(masks, msg->header), sub_.getTopic() + ": no valid point in the cloud");
    NODELET_DEBUG("DepthSegmenter: %d instances (%d unknown) from %d faces in %.1f ms", stats.instances, stats.unknown,
                  stats.faces, stats.ms);
    pub_.publish(toMessage(masks, msg->header));
    if (image_pub_.getNumSubscribers() > 0) image_pub_.publish(overlayImage(masks, msg->header, colour));
  }

  /// Up in the cloud's frame, or zero when there is no ~up_frame or tf does not have it (said once a period).
  /// Never waits for tf in the callback: the cloud's stamp when tf has it, else the newest transform (the
  /// direction of up changes little between the two; only the floor test uses it).
  Eigen::Vector3d up(const std_msgs::Header& header)
  {
    if (!tf_buffer_) return Eigen::Vector3d::Zero();
    const ros::Time when =
        tf_buffer_->canTransform(header.frame_id, up_frame_, header.stamp) ? header.stamp : ros::Time();
    try
    {
      return tf2::transformToEigen(tf_buffer_->lookupTransform(header.frame_id, up_frame_, when)).linear().col(2);
    }
    catch (const tf2::TransformException& e)
    {
      if (throttle_.pass("tf"))
        NODELET_WARN("DepthSegmenter: no transform %s -> %s (%s): floor told by size only this frame",
                     up_frame_.c_str(), header.frame_id.c_str(), e.what());
      return Eigen::Vector3d::Zero();
    }
  }

  std::unique_ptr<core::DepthSegmenter> segmenter_;
  std::string up_frame_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber sub_;
  ros::Publisher pub_, image_pub_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::DepthSegmenterNodelet, nodelet::Nodelet)
