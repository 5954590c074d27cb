// InstanceMasks -> InstanceSegmentation: header on the message and its label image, MONO16 little endian in the
// masks' grid, detections in order with their ROIs; an empty result keeps the image's size.
#include "substation_perception/ros/segmentation_messages.h"

#include <sensor_msgs/image_encodings.h>

#include <gtest/gtest.h>

namespace sp = substation_perception;
namespace core = substation_perception::core;

TEST(SegmentationMessages, LabelsAndDetections)
{
  core::InstanceMasks m = core::InstanceMasks::empty(3, 2);
  m.labels = {0, 1, 2, 258, 0, 65535};
  core::Detection2D d;
  d.id = 1;
  d.class_name = "breaker";
  d.score = 0.75f;
  d.roi_x = 1;
  d.roi_y = 0;
  d.roi_width = 1;
  d.roi_height = 1;
  m.detections.push_back(d);
  d.id = 2;
  d.class_name = "transformer";
  d.roi_x = 2;
  m.detections.push_back(d);
  std_msgs::Header h;
  h.frame_id = "camera_color_optical_frame";
  h.stamp = ros::Time(12.5);
  h.seq = 7;

  const sp::InstanceSegmentationPtr msg = sp::toMessage(m, h);
  EXPECT_EQ(msg->header.frame_id, h.frame_id);
  EXPECT_EQ(msg->header.stamp, h.stamp);
  EXPECT_EQ(msg->labels.header.stamp, h.stamp);
  EXPECT_EQ(msg->labels.header.frame_id, h.frame_id);
  EXPECT_EQ(msg->labels.encoding, sensor_msgs::image_encodings::MONO16);
  EXPECT_EQ(msg->labels.width, 3u);
  EXPECT_EQ(msg->labels.height, 2u);
  EXPECT_EQ(msg->labels.step, 6u);
  EXPECT_FALSE(msg->labels.is_bigendian);
  const std::vector<std::uint8_t> want = {0, 0, 1, 0, 2, 0, 2, 1, 0, 0, 255, 255};
  EXPECT_EQ(msg->labels.data, want);
  ASSERT_EQ(msg->detections.size(), 2u);
  EXPECT_EQ(msg->detections[0].id, 1);
  EXPECT_EQ(msg->detections[0].class_name, "breaker");
  EXPECT_FLOAT_EQ(msg->detections[0].score, 0.75f);
  EXPECT_EQ(msg->detections[1].class_name, "transformer");
  EXPECT_EQ(msg->detections[1].roi.x_offset, 2u);
  EXPECT_EQ(msg->detections[1].roi.width, 1u);
}

TEST(SegmentationMessages, EmptyResultKeepsTheImageSize)
{
  std_msgs::Header h;
  h.stamp = ros::Time(1.0);
  const sp::InstanceSegmentationPtr msg = sp::toMessage(core::InstanceMasks::empty(640, 480), h);
  EXPECT_EQ(msg->labels.width, 640u);
  EXPECT_EQ(msg->labels.height, 480u);
  EXPECT_EQ(msg->labels.data.size(), 640u * 480u * 2u);
  EXPECT_TRUE(msg->detections.empty());
  for (const std::uint8_t b : msg->labels.data) ASSERT_EQ(b, 0);
}
