// The letterbox of NetworkSegmenter (a private unit of segment/, included by path): sizes and pads as YOLOv5/v8's
// letterbox and YOLOX's preproc compute them, and the blob's planes, channel order and units.
#include "../../../src/segment/network/letterbox.h"

#include <gtest/gtest.h>

#include <vector>

using namespace substation_perception::core;

TEST(Letterbox, CentredPadsSplitInTwo)
{
  Letterbox lb = computeLetterbox(640, 480, 640, 640, true);
  EXPECT_EQ(lb.resized_width, 640);
  EXPECT_EQ(lb.resized_height, 480);
  EXPECT_EQ(lb.pad_left, 0);
  EXPECT_EQ(lb.pad_top, 80);
  EXPECT_DOUBLE_EQ(lb.toImageY(80.0), 0.0);

  lb = computeLetterbox(1280, 720, 640, 640, true);
  EXPECT_EQ(lb.resized_height, 360);
  EXPECT_EQ(lb.pad_top, 140);
  EXPECT_DOUBLE_EQ(lb.scale_x, 0.5);
  EXPECT_DOUBLE_EQ(lb.toImageX(320.0), 640.0);

  // 100x51 into 64x64: r = 0.64, 64x33 (32.64 rounded), 31 rows of padding: 15 above (round(15.5 - 0.1)), 16 below.
  lb = computeLetterbox(100, 51, 64, 64, true);
  EXPECT_EQ(lb.resized_width, 64);
  EXPECT_EQ(lb.resized_height, 33);
  EXPECT_EQ(lb.pad_top, 15);

  lb = computeLetterbox(480, 640, 640, 640, true);  // portrait: pads left and right
  EXPECT_EQ(lb.pad_left, 80);
  EXPECT_EQ(lb.pad_top, 0);
}

TEST(Letterbox, YoloxPadsBelowAndRightAndFloors)
{
  const Letterbox lb = computeLetterbox(100, 51, 64, 64, false);
  EXPECT_EQ(lb.resized_width, 64);
  EXPECT_EQ(lb.resized_height, 32);  // int(32.64)
  EXPECT_EQ(lb.pad_left, 0);
  EXPECT_EQ(lb.pad_top, 0);
}

namespace
{
ImageView view(const std::vector<std::uint8_t>& data, int w, int h, ImageView::Encoding e)
{
  ImageView v;
  v.data = data.data();
  v.width = w;
  v.height = h;
  v.encoding = e;
  v.step = w * v.channels();
  return v;
}
float at(const cv::Mat& blob, int p, int y, int x)
{
  return blob.ptr<float>()[(p * blob.size[2] + y) * blob.size[3] + x];
}
}  // namespace

TEST(Letterbox, BlobIsRgbUnitNchwWithGreyPadding)
{
  // 4x2 bgr8 into 4x4: rows 0 and 3 padding, pixel (x, y) = (B, G, R) = (10x + y, 100, 200 + y).
  std::vector<std::uint8_t> data;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (const int v : {10 * x + y, 100, 200 + y}) data.push_back(static_cast<std::uint8_t>(v));
  const Letterbox lb = computeLetterbox(4, 2, 4, 4, true);
  cv::Mat resized, blob;
  makeBlob(view(data, 4, 2, ImageView::Encoding::bgr8), lb, yoloBlobStyle(), resized, blob);
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_FLOAT_EQ(at(blob, 0, 0, 2), 114.0f / 255.0f);
  EXPECT_FLOAT_EQ(at(blob, 2, 3, 1), 114.0f / 255.0f);
  EXPECT_FLOAT_EQ(at(blob, 0, 2, 3), 201.0f / 255.0f);  // R of pixel (3, 1)
  EXPECT_FLOAT_EQ(at(blob, 1, 1, 0), 100.0f / 255.0f);
  EXPECT_FLOAT_EQ(at(blob, 2, 2, 3), 31.0f / 255.0f);  // B of pixel (3, 1)

  // The same pixels as rgb8 keep their order.
  makeBlob(view(data, 4, 2, ImageView::Encoding::rgb8), lb, yoloBlobStyle(), resized, blob);
  EXPECT_FLOAT_EQ(at(blob, 0, 2, 3), 31.0f / 255.0f);

  // YOLOX: BGR, 0..255, padding below.
  const Letterbox lbx = computeLetterbox(4, 2, 4, 4, false);
  makeBlob(view(data, 4, 2, ImageView::Encoding::bgr8), lbx, yoloxBlobStyle(), resized, blob);
  EXPECT_FLOAT_EQ(at(blob, 0, 1, 3), 31.0f);
  EXPECT_FLOAT_EQ(at(blob, 2, 1, 3), 201.0f);
  EXPECT_FLOAT_EQ(at(blob, 1, 2, 0), 114.0f);
  EXPECT_FLOAT_EQ(at(blob, 1, 3, 3), 114.0f);
}

TEST(Letterbox, MonoFillsThreeEqualPlanesAndScales)
{
  // 8x4 mono into 4x4: scaled by 0.5 to 4x2 (a uniform image stays uniform), one row of padding above and below.
  const std::vector<std::uint8_t> data(32, 51);
  const Letterbox lb = computeLetterbox(8, 4, 4, 4, true);
  EXPECT_EQ(lb.pad_top, 1);
  cv::Mat resized, blob;
  makeBlob(view(data, 8, 4, ImageView::Encoding::mono8), lb, yoloBlobStyle(), resized, blob);
  for (int p = 0; p < 3; ++p)
  {
    EXPECT_FLOAT_EQ(at(blob, p, 0, 0), 114.0f / 255.0f);
    EXPECT_FLOAT_EQ(at(blob, p, 1, 2), 0.2f);
    EXPECT_FLOAT_EQ(at(blob, p, 2, 3), 0.2f);
    EXPECT_FLOAT_EQ(at(blob, p, 3, 1), 114.0f / 255.0f);
  }
}
