// rostest of the InstanceSegmenter nodelet in an in-process nodelet::Loader, with the yolov8_seg fixture model
// (constant outputs designed in scripts/make_onnx_fixtures.py; test/unit/segment/test_network_segmenter.cpp has the
// scene): a synthetic 640x480 bgr8 image gives the designed detections and masks with the image's header; a bad
// encoding gives an empty result with the header and size and one error naming the topic and encoding; a model
// that cannot be loaded gives an error naming the file, nothing advertised, and the manager carries on.
#include <substation_perception/InstanceSegmentation.h>

#include "recorder.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <boost/make_shared.hpp>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace sp = substation_perception;

namespace
{
LogCatcher g_log;

sensor_msgs::ImagePtr makeImage(const std::string& encoding, int width, int height, int bytes_per_pixel, double stamp)
{
  sensor_msgs::ImagePtr image = boost::make_shared<sensor_msgs::Image>();
  image->header.stamp = ros::Time(stamp);
  image->header.frame_id = "camera_color_optical_frame";
  image->width = width;
  image->height = height;
  image->encoding = encoding;
  image->step = width * bytes_per_pixel;
  image->data.assign(static_cast<std::size_t>(image->step) * height, 90);
  return image;
}

std::uint16_t labelAt(const sp::InstanceSegmentation& s, int u, int v)
{
  const std::size_t k = static_cast<std::size_t>(v) * s.labels.step + 2 * u;
  return static_cast<std::uint16_t>(s.labels.data[k] | (s.labels.data[k + 1] << 8));
}

/// Publishes `image` every 0.2 s until a result of its stamp arrives (at most 10 s).
boost::shared_ptr<const sp::InstanceSegmentation> resultFor(ros::Publisher& pub,
                                                            Recorder<sp::InstanceSegmentation>& out,
                                                            const sensor_msgs::ImagePtr& image)
{
  for (int i = 0; i < 50; ++i)
  {
    pub.publish(image);
    ros::WallDuration(0.2).sleep();
    const auto by_stamp = out.byStamp();
    const auto it = by_stamp.find(image->header.stamp.toSec());
    if (it != by_stamp.end()) return it->second;
  }
  return nullptr;
}

TEST(InstanceSegmenter, SegmentsTheImageAndFlagsBadEncodings)
{
  nodelet::Loader loader(false);
  ros::NodeHandle nh("/seg");
  Recorder<sp::InstanceSegmentation> out;
  out.subscribe(nh, "segmentation");
  Recorder<diagnostic_msgs::DiagnosticArray> diagnostics;
  diagnostics.subscribe(nh, "/diagnostics");
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>("image", 5);
  ASSERT_TRUE(loader.load("/seg/instance_segmenter", "substation_perception/InstanceSegmenter", ros::M_string(), {}));
  for (int i = 0; i < 50 && pub.getNumSubscribers() == 0; ++i) ros::WallDuration(0.1).sleep();
  ASSERT_GT(pub.getNumSubscribers(), 0u);

  const auto seg = resultFor(pub, out, makeImage("bgr8", 640, 480, 3, 5.0));
  ASSERT_TRUE(seg != nullptr) << "no segmentation for the image";
  EXPECT_EQ(seg->header.frame_id, "camera_color_optical_frame");
  EXPECT_EQ(seg->labels.header.stamp, ros::Time(5.0));
  EXPECT_EQ(seg->labels.encoding, sensor_msgs::image_encodings::MONO16);
  ASSERT_EQ(seg->labels.width, 640u);
  ASSERT_EQ(seg->labels.height, 480u);
  ASSERT_EQ(seg->labels.data.size(), 640u * 480u * 2u);
  ASSERT_EQ(seg->detections.size(), 4u);
  const std::vector<std::string> classes = {"circuit_breaker", "transformer", "transformer", "circuit_breaker"};
  const std::vector<float> scores = {0.9f, 0.7f, 0.6f, 0.5f};
  for (std::size_t i = 0; i < 4; ++i)
  {
    EXPECT_EQ(seg->detections[i].id, i + 1);
    EXPECT_EQ(seg->detections[i].class_name, classes[i]);
    EXPECT_NEAR(seg->detections[i].score, scores[i], 1e-5);
  }
  EXPECT_EQ(seg->detections[0].roi.x_offset, 100u);
  EXPECT_EQ(seg->detections[0].roi.y_offset, 100u);
  EXPECT_EQ(seg->detections[0].roi.width, 156u);
  EXPECT_EQ(seg->detections[0].roi.height, 172u);
  EXPECT_EQ(seg->detections[3].roi.x_offset, 500u);
  EXPECT_EQ(seg->detections[3].roi.y_offset, 0u);
  EXPECT_EQ(labelAt(*seg, 150, 150), 1);
  EXPECT_EQ(labelAt(*seg, 300, 200), 2);
  EXPECT_EQ(labelAt(*seg, 500, 100), 3);
  EXPECT_EQ(labelAt(*seg, 600, 40), 4);
  EXPECT_EQ(labelAt(*seg, 0, 0), 0);
  EXPECT_EQ(labelAt(*seg, 300, 400), 0);

  // A bad encoding: an empty result of the image's size with its header, and one error naming topic and encoding.
  const auto bad = resultFor(pub, out, makeImage("16UC1", 40, 30, 2, 6.0));
  ASSERT_TRUE(bad != nullptr) << "no result for the 16UC1 image";
  EXPECT_EQ(bad->header.frame_id, "camera_color_optical_frame");
  EXPECT_EQ(bad->labels.width, 40u);
  EXPECT_EQ(bad->labels.height, 30u);
  EXPECT_EQ(bad->labels.data.size(), 40u * 30u * 2u);
  EXPECT_TRUE(bad->detections.empty());
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "/seg/image: encoding '16UC1'", "result empty"));

  // Good frames after the bad one are segmented again.
  const auto again = resultFor(pub, out, makeImage("mono8", 640, 480, 1, 7.0));
  ASSERT_TRUE(again != nullptr);
  EXPECT_EQ(again->detections.size(), 4u);

  // Its health on /diagnostics (a report a second) counts the empty result and names the bad encoding.
  std::map<std::string, std::string> health;
  for (int i = 0; i < 60 && health["last problem"].find("16UC1") == std::string::npos; ++i)
  {
    ros::WallDuration(0.05).sleep();
    health = lastStatusValues(diagnostics, "/seg/instance_segmenter");
  }
  EXPECT_NE(health["last problem"].find("/seg/image: encoding '16UC1'"), std::string::npos) << health["last problem"];
  EXPECT_GE(std::atoi(health["empty results total"].c_str()), 1) << health["empty results total"];
  loader.clear();
}

TEST(InstanceSegmenter, UnloadableModelIsAnErrorNotACrash)
{
  nodelet::Loader loader(false);
  // Loaded, but idle: an error naming the file, no segmentation topic.
  ASSERT_TRUE(
      loader.load("/missing/instance_segmenter", "substation_perception/InstanceSegmenter", ros::M_string(), {}));
  EXPECT_TRUE(g_log.saw(rosgraph_msgs::Log::ERROR, "/nonexistent/model.onnx", "cannot be read"));
  ros::master::V_TopicInfo topics;
  ASSERT_TRUE(ros::master::getTopics(topics));
  for (const ros::master::TopicInfo& t : topics) EXPECT_NE(t.name, "/missing/segmentation");
  // The manager carries on: another nodelet loads next to it (its model set in the .test file).
  EXPECT_TRUE(loader.load("/again/instance_segmenter", "substation_perception/InstanceSegmenter", ros::M_string(), {}));
  EXPECT_EQ(loader.listLoadedNodelets().size(), 2u);
  loader.clear();
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "instance_segmenter_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  g_log.start();
  ros::WallDuration(0.3).sleep();  // let the /rosout subscription connect
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}
