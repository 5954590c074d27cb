// InstanceMasks -> InstanceSegmentation: header on the message and its label image, MONO16 little endian in the
// masks' grid, detections in order with their ROIs; an empty result keeps the image's size.
#include "substation_perception/ros/segment/segmentation_messages.h"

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

TEST(SegmentationMessages, OverlayShowsEachInstanceInItsColourOverTheBackground)
{
  sp::core::InstanceMasks m = sp::core::InstanceMasks::empty(4, 2);
  m.labels[1] = 1;
  m.labels[2] = 2;
  m.labels[5] = 1;
  std_msgs::Header h;
  h.frame_id = "cam";
  // A bgr8 background: pixel u has b = 10 u, g = 100, r = 200.
  std::vector<std::uint8_t> bgr(3 * 4 * 2);
  for (int i = 0; i < 8; ++i)
  {
    bgr[3 * i] = static_cast<std::uint8_t>(10 * (i % 4));
    bgr[3 * i + 1] = 100;
    bgr[3 * i + 2] = 200;
  }
  sp::core::CloudColour bg;
  bg.data = bgr.data();
  bg.row_step = 12;
  bg.pixel_step = 3;
  bg.bgr = true;
  const sensor_msgs::ImagePtr img = sp::overlayImage(m, h, bg);
  ASSERT_EQ(img->encoding, "rgb8");
  EXPECT_EQ(img->header.frame_id, "cam");
  EXPECT_EQ(img->width, 4u);
  EXPECT_EQ(img->height, 2u);
  ASSERT_EQ(img->data.size(), 24u);
  const auto px = [&](int i) { return std::vector<int>{img->data[3 * i], img->data[3 * i + 1], img->data[3 * i + 2]}; };
  EXPECT_EQ(px(0), (std::vector<int>{200, 100, 0}));  // background, byte order made rgb
  EXPECT_EQ(px(3), (std::vector<int>{200, 100, 30}));
  EXPECT_NE(px(1), (std::vector<int>{200, 100, 10}));  // an instance changes its pixels
  EXPECT_NE(px(1), px(2));                             // two ids, two colours
  // The same id over the same background looks the same wherever it is.
  EXPECT_EQ(px(5), px(1));
  // No background: grey.
  const sensor_msgs::ImagePtr plain = sp::overlayImage(m, h);
  EXPECT_EQ(plain->data[0], 96);
  EXPECT_EQ(plain->data[1], 96);
}
