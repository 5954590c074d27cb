// InstanceSegmenter: image -> segmentation (InstanceSegmentation: MONO16 labels in the image's grid, one Detection
// per instance) by an ONNX network run with OpenCV DNN. Thin glue around core::NetworkSegmenter; see
// doc/instance_segmenter.md.
//
// Threading: image_transport calls imageCallback from the manager's threads, one call at a time for this
// subscription; segment_mutex_ guards the segmenter (its scratch buffers and network) all the same.
#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/common/newest_wins.h"
#include "substation_perception/ros/common/stage_nodelet.h"
#include "substation_perception/ros/segment/segmentation_messages.h"
#include "substation_perception/segment/network_segmenter.h"

#include <cv_bridge/cv_bridge.h>
#include <image_transport/image_transport.h>
#include <pluginlib/class_list_macros.hpp>

#include <boost/thread/mutex.hpp>

#include <memory>
#include <string>

namespace substation_perception
{
class InstanceSegmenterNodelet : public StageNodelet
{
private:
  void onInit() override
  {
    NodeletLazy::onInit();
    core::NetworkSegmenterConfig config;
    readParamsOrFail("InstanceSegmenter", [&] { config = readNetworkSegmenterConfig(*pnh_); });
    try
    {
      segmenter_.reset(new core::NetworkSegmenter(config));
    }
    catch (const core::ConfigError& e)
    {
      // Loaded, but idle: the manager and its other nodelets carry on; nothing is advertised or published.
      NODELET_ERROR("InstanceSegmenter: model not loaded, publishing nothing: %s", e.what());
      return;
    }
    NODELET_INFO("InstanceSegmenter: %s, layout %s, %d classes, input %dx%d, score >= %.2f, NMS IoU %.2f%s",
                 config.model_file.c_str(), core::outputLayoutName(segmenter_->layout()).c_str(),
                 segmenter_->numClasses(), config.input_width, config.input_height, config.score_threshold,
                 config.nms_threshold, config.class_agnostic_nms ? " (class-agnostic)" : "");
    pub_ = advertise<InstanceSegmentation>(*nh_, "segmentation", 1);
    image_pub_ = advertise<sensor_msgs::Image>(*nh_, "segmentation_image", 1);  // for rviz, made while watched
    startHealth("InstanceSegmenter");
    newest_.init([this](const sensor_msgs::ImageConstPtr& m) { process(m); },
                 [this] { health_->dropped(1, "superseded: a newer frame arrived before its turn (newest wins)"); },
                 postTo(nh_->getCallbackQueue(), this));
    onInitPostProcess();
  }

  void subscribe() override
  {
    image_transport::ImageTransport it(*nh_);
    sub_ = it.subscribe("image", 5, &InstanceSegmenterNodelet::imageCallback, this);
  }

  void unsubscribe() override { sub_.shutdown(); }

  // Newest wins (ros/common/newest_wins.h): the callback hands the image over; the network runs in its own turn.
  void imageCallback(const sensor_msgs::ImageConstPtr& msg)
  {
    if (health_) health_->input();
    newest_.admit(msg);
  }

  void process(const sensor_msgs::ImageConstPtr& msg)
  {
    const HealthFrame health(health_.get(), msg->header.stamp, false);
    core::ImageView view;
    if (!core::ImageView::parseEncoding(msg->encoding, view.encoding))
      return publishEmptyResult(*msg, "encoding '" + msg->encoding + "' is not rgb8, bgr8 or mono8");
    if (msg->data.size() < static_cast<std::size_t>(msg->step) * msg->height)
      return publishEmptyResult(*msg,
                                "data holds " + std::to_string(msg->data.size()) + " bytes, less than step x height");
    cv_bridge::CvImageConstPtr shared;
    try
    {
      shared = cv_bridge::toCvShare(msg);  // no copy: a view of msg's data
    }
    catch (const cv_bridge::Exception& e)
    {
      return publishEmptyResult(*msg, std::string("cv_bridge: ") + e.what());
    }
    const cv::Mat& image = shared->image;
    view.data = image.data;
    view.width = image.cols;
    view.height = image.rows;
    view.step = static_cast<int>(image.step[0]);
    const std::string problem = view.validate();
    if (!problem.empty()) return publishEmptyResult(*msg, problem);

    core::InstanceMasks masks;
    core::NetworkSegmenter::Timing timing;
    try
    {
      boost::mutex::scoped_lock lock(segment_mutex_);
      masks = segmenter_->segment(view);
      timing = segmenter_->lastTiming();
    }
    catch (const cv::Exception& e)  // OpenCV failing on a frame must not take the manager down
    {
      return publishEmptyResult(*msg, std::string("OpenCV: ") + e.what());
    }
    NODELET_DEBUG("InstanceSegmenter: %zu detections; pre %.1f ms, network %.1f ms, post %.1f ms",
                  masks.detections.size(), timing.preprocess_ms, timing.network_ms, timing.postprocess_ms);
    pub_.publish(toMessage(masks, msg->header));
    if (image_pub_.getNumSubscribers() > 0)
    {
      core::CloudColour bg;
      bg.data = view.data;
      bg.row_step = view.step;
      bg.pixel_step = view.channels();
      bg.grey = view.encoding == core::ImageView::Encoding::mono8;
      bg.bgr = view.encoding == core::ImageView::Encoding::bgr8;
      image_pub_.publish(overlayImage(masks, msg->header, bg));
    }
  }

  /// One throttled error per kind naming the topic, and an empty result with the image's header and size.
  void publishEmptyResult(const sensor_msgs::Image& msg, const std::string& problem)
  {
    const std::string text = sub_.getTopic() + ": " + problem;
    if (throttle_.pass(text)) NODELET_ERROR("%s: result empty", text.c_str());
    if (health_) health_->empty(text);
    pub_.publish(
        toMessage(core::InstanceMasks::empty(static_cast<int>(msg.width), static_cast<int>(msg.height)), msg.header));
  }

  std::unique_ptr<core::NetworkSegmenter> segmenter_;
  boost::mutex segment_mutex_;
  NewestWins<sensor_msgs::ImageConstPtr> newest_;
  image_transport::Subscriber sub_;
  ros::Publisher pub_, image_pub_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::InstanceSegmenterNodelet, nodelet::Nodelet)
