// MaskCrop: label image + id -> valid point indices (erosion, depth gating, bad input).
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/common/config_error.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace sp = substation_perception::core;
using sp::testing::SynthBox;
using sp::testing::SynthFrame;
using sp::testing::SynthPlane;

namespace
{
/// A frontal 0.8 x 2.0 m face at 3 m (about 164 x 410 px) in front of a wall at 5 m.
SynthFrame frontalBox(bool wall = true)
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 3.3);
  std::vector<SynthPlane> planes;
  if (wall) planes.push_back(SynthPlane{Eigen::Vector3d(0, 0, -1), 5.0, 0});
  return sp::testing::render({b}, planes);
}

int count(const SynthFrame& f, std::uint16_t id)
{
  return static_cast<int>(std::count(f.labels.begin(), f.labels.end(), id));
}
}  // namespace

TEST(MaskCrop, KeepsTheValidPointsOfTheInstanceErodedByErodePx)
{
  const SynthFrame f = frontalBox();
  sp::MaskCropConfig config;
  config.erode_px = 2;
  config.stride = 1;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.mask_pixels, count(f, 1));
  // A rectangle of W x H pixels eroded by 2 keeps (W - 4) x (H - 4).
  EXPECT_EQ(r.eroded_pixels, (r.roi_width - 4) * (r.roi_height - 4));
  EXPECT_EQ(static_cast<int>(r.indices.size()), r.eroded_pixels);
  EXPECT_TRUE(std::is_sorted(r.indices.begin(), r.indices.end()));
  for (const int i : r.indices) EXPECT_EQ(f.labels[i], 1);
  EXPECT_FALSE(r.touchesBorder());
  EXPECT_NEAR(r.dominant_depth, 3.0, 0.02);  // the front face
  EXPECT_EQ(r.gated_points, 0);
}

TEST(MaskCrop, StrideKeepsEveryOtherRowAndColumn)
{
  const SynthFrame f = frontalBox();
  sp::MaskCropConfig config;
  config.stride = 1;
  const sp::MaskCropResult all = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  config.stride = 2;
  const sp::MaskCropResult half = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(all.ok() && half.ok());
  for (const int i : half.indices)
  {
    EXPECT_EQ(i % f.camera.width % 2, 0);
    EXPECT_EQ(i / f.camera.width % 2, 0);
    EXPECT_TRUE(std::binary_search(all.indices.begin(), all.indices.end(), i));
  }
  EXPECT_NEAR(static_cast<double>(half.indices.size()) / all.indices.size(), 0.25, 0.01);
  EXPECT_EQ(half.mask_pixels, all.mask_pixels);  // the mask itself is counted in full
  EXPECT_EQ(sp::MaskCropConfig().stride, 4);     // the chain's default: up to 4
}

TEST(MaskCrop, RegionHintGivesTheSameResultAsAFullScan)
{
  const SynthFrame f = frontalBox();
  const sp::MaskCropConfig config;
  const std::vector<sp::LabelRegion> regions = sp::labelRegions(f.labelView(), 1);
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions[1].pixels, count(f, 1));
  const sp::MaskCropResult full = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  const sp::MaskCropResult hinted = sp::cropMask(f.cloud(), f.labelView(), 1, config, &regions[1]);
  ASSERT_TRUE(hinted.ok());
  EXPECT_EQ(full.indices, hinted.indices);
  EXPECT_EQ(full.roi_x, hinted.roi_x);
  EXPECT_EQ(full.roi_height, hinted.roi_height);
}

TEST(MaskCrop, DepthGateDropsBackgroundSeenThroughTheMask)
{
  SynthFrame f = frontalBox();
  // A mask that bleeds 6 px onto the wall 2 m behind on every side (a sloppy segmentation).
  const std::vector<sp::LabelRegion> regions = sp::labelRegions(f.labelView(), 1);
  const sp::LabelRegion r = regions[1];
  for (int v = r.y0 - 6; v <= r.y1 + 6; ++v)
    for (int u = r.x0 - 6; u <= r.x1 + 6; ++u) f.setLabel(u, v, 1);
  sp::MaskCropConfig config;
  config.erode_px = 0;
  config.stride = 1;
  const sp::MaskCropResult crop = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(crop.ok()) << crop.message;
  EXPECT_GT(crop.gated_points, 2000);
  for (const int i : crop.indices) EXPECT_LT(f.points[4 * i + 2], 4.0f) << "a wall point at 5 m was kept";
  EXPECT_LT(crop.depth_max, 4.0f);

  config.depth_gating = false;
  const sp::MaskCropResult ungated = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  EXPECT_EQ(ungated.gated_points, 0);
  EXPECT_EQ(ungated.indices.size(), crop.indices.size() + crop.gated_points);
}

TEST(MaskCrop, DepthGateKeepsAFaceThatSpansAWideDepthRange)
{
  // A 2 m wide face turned 70 deg: its depth runs continuously over ~1.9 m; nothing of it may be gated.
  SynthBox b;
  b.dims = Eigen::Vector3d(2.0, 0.1, 1.0);
  b.R = sp::testing::uprightFacing(70.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 3.0);
  const SynthFrame f = sp::testing::render({b}, {}, 0.0026, 3);
  sp::MaskCropConfig config;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.gated_points, 0);
  EXPECT_GT(r.depth_max - r.depth_min, 1.5f);
}

TEST(MaskCrop, MaxDepthSpreadLimitsTheGate)
{
  SynthBox b;
  b.dims = Eigen::Vector3d(2.0, 0.1, 1.0);
  b.R = sp::testing::uprightFacing(70.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 3.0);
  const SynthFrame f = sp::testing::render({b});
  sp::MaskCropConfig config;
  config.max_depth_spread_m = 0.3;
  config.stride = 1;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.gated_points, 0);
  EXPECT_LE(r.depth_max - r.dominant_depth, 0.31f);
  EXPECT_LE(r.dominant_depth - r.depth_min, 0.31f);
}

TEST(MaskCrop, ImageBorderDoesNotErodeAndIsReported)
{
  // The box sticks out of the left image border.
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0);
  b.t = Eigen::Vector3d(-1.5, 0.0, 3.3);
  const SynthFrame f = sp::testing::render({b});
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, sp::MaskCropConfig());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.touches_left);
  EXPECT_FALSE(r.touches_right);
  EXPECT_EQ(r.roi_x, 0);
  const bool column_zero_kept =
      std::any_of(r.indices.begin(), r.indices.end(), [&](int i) { return i % f.camera.width == 0; });
  EXPECT_TRUE(column_zero_kept) << "the image border must not erode the mask";
}

TEST(MaskCrop, EightBitLabelImagesWork)
{
  const SynthFrame f = frontalBox();
  std::vector<std::uint8_t> labels8(f.labels.begin(), f.labels.end());
  sp::LabelView v = f.labelView();
  v.data = labels8.data();
  v.bytes_per_pixel = 1;
  v.step = f.camera.width;
  const sp::MaskCropResult r8 = sp::cropMask(f.cloud(), v, 1, sp::MaskCropConfig());
  const sp::MaskCropResult r16 = sp::cropMask(f.cloud(), f.labelView(), 1, sp::MaskCropConfig());
  ASSERT_TRUE(r8.ok());
  EXPECT_EQ(r8.indices, r16.indices);
  // An id above 255 is in no 8-bit image, even where its low byte (257 -> 1) is.
  EXPECT_EQ(sp::cropMask(f.cloud(), v, 257, sp::MaskCropConfig()).status, sp::FitStatus::kIdMissing);
}

TEST(MaskCrop, MissingIdGivesIdMissing)
{
  const SynthFrame f = frontalBox();
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 7, sp::MaskCropConfig());
  EXPECT_EQ(r.status, sp::FitStatus::kIdMissing);
  EXPECT_TRUE(r.indices.empty());
  EXPECT_NE(r.message.find("7"), std::string::npos);
}

TEST(MaskCrop, BackgroundIdIsRejected)
{
  const SynthFrame f = frontalBox();
  EXPECT_EQ(sp::cropMask(f.cloud(), f.labelView(), 0, sp::MaskCropConfig()).status, sp::FitStatus::kInvalidInput);
}

TEST(MaskCrop, WholeImageMaskIsRejected)
{
  SynthFrame f = frontalBox();
  std::fill(f.labels.begin(), f.labels.end(), 1);
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, sp::MaskCropConfig());
  EXPECT_EQ(r.status, sp::FitStatus::kFullMask);
  EXPECT_TRUE(r.indices.empty());
}

TEST(MaskCrop, MaskErodedAwayIsEmpty)
{
  SynthFrame f = frontalBox();
  std::fill(f.labels.begin(), f.labels.end(), 0);
  for (int v = 100; v < 103; ++v)
    for (int u = 100; u < 103; ++u) f.setLabel(u, v, 4);  // 3 x 3 px: erode_px 2 leaves nothing
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 4, sp::MaskCropConfig());
  EXPECT_EQ(r.status, sp::FitStatus::kEmptyMask);
  EXPECT_EQ(r.mask_pixels, 9);
}

TEST(MaskCrop, AllNanSegmentIsReported)
{
  SynthFrame f = frontalBox(false);
  for (int v = 10; v < 40; ++v)
    for (int u = 10; u < 40; ++u) f.setLabel(u, v, 5);  // background: every point is NaN
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 5, sp::MaskCropConfig());
  EXPECT_EQ(r.status, sp::FitStatus::kAllInvalid);
  EXPECT_EQ(r.valid_points, 0);
  EXPECT_GT(r.eroded_pixels, 0);
}

TEST(MaskCrop, NanAndInfPointsAreSkipped)
{
  SynthFrame f = frontalBox();
  const std::vector<sp::LabelRegion> regions = sp::labelRegions(f.labelView(), 1);
  const int u = (regions[1].x0 + regions[1].x1) / 2, v = (regions[1].y0 + regions[1].y1) / 2;
  f.setInvalid(u, v);
  f.points[4 * f.index(u + 1, v) + 2] = std::numeric_limits<float>::infinity();
  f.points[4 * f.index(u + 2, v) + 0] = -std::numeric_limits<float>::infinity();
  f.points[4 * f.index(u + 3, v) + 2] = 3e7f;  // a flying pixel blended with "no return"
  sp::MaskCropConfig config;
  config.stride = 1;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  ASSERT_TRUE(r.ok());
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(std::binary_search(r.indices.begin(), r.indices.end(), f.index(u + k, v)));
  EXPECT_EQ(r.valid_points, r.eroded_pixels - 4);
}

TEST(MaskCrop, TooFewPointsIsReported)
{
  const SynthFrame f = frontalBox();
  sp::MaskCropConfig config;
  config.min_points = 1000000;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), 1, config);
  EXPECT_EQ(r.status, sp::FitStatus::kTooFewPoints);
  EXPECT_TRUE(r.indices.empty());
}

TEST(MaskCrop, LabelImageOfAnotherSizeIsRejected)
{
  const SynthFrame f = frontalBox();
  sp::LabelView v = f.labelView();
  v.width = 320;
  v.height = 240;
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), v, 1, sp::MaskCropConfig());
  EXPECT_EQ(r.status, sp::FitStatus::kSizeMismatch);
  EXPECT_NE(r.message.find("320x240"), std::string::npos);
}

TEST(MaskCrop, UnorganizedOrEmptyCloudIsRejected)
{
  const SynthFrame f = frontalBox();
  sp::CloudView c = f.cloud();
  c.width = c.width * c.height;
  c.height = 1;
  EXPECT_EQ(sp::cropMask(c, f.labelView(), 1, sp::MaskCropConfig()).status, sp::FitStatus::kInvalidInput);
  EXPECT_EQ(sp::cropMask(sp::CloudView(), f.labelView(), 1, sp::MaskCropConfig()).status, sp::FitStatus::kInvalidInput);
  EXPECT_EQ(sp::cropMask(f.cloud(), sp::LabelView(), 1, sp::MaskCropConfig()).status, sp::FitStatus::kInvalidInput);
}

TEST(MaskCrop, InvalidConfigThrowsConfigError)
{
  const SynthFrame f = frontalBox();
  sp::MaskCropConfig config;
  config.erode_px = -1;
  EXPECT_FALSE(config.validate().empty());
  EXPECT_THROW(sp::cropMask(f.cloud(), f.labelView(), 1, config), sp::ConfigError);
  config = sp::MaskCropConfig();
  config.min_points = 0;
  EXPECT_FALSE(config.validate().empty());
  config = sp::MaskCropConfig();
  config.stride = 0;
  EXPECT_FALSE(config.validate().empty());
  EXPECT_TRUE(sp::MaskCropConfig().validate().empty());
}

// The run-based erosion of cropMask against cv::erode (the implementation it replaced) on random label images:
// blobs, holes, noise, masks touching the image border, 8- and 16-bit labels, erode_px 0-3, whole image or an
// ROI window that cuts the mask. Every eroded pixel (all points valid, no depth gate, stride 1) must match.
TEST(MaskCrop, RunErosionMatchesOpenCvErode)
{
  const int w = 150, h = 72;  // rows of two whole 64-label blocks and a partial one
  std::vector<float> points(4 * w * h, 0.0f);
  for (int i = 0; i < w * h; ++i)
  {
    points[4 * i + 0] = 0.001f * (i % w);
    points[4 * i + 1] = 0.001f * (i / w);
    points[4 * i + 2] = 1.0f;
  }
  sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), w, h);
  std::uint64_t state = 12345;
  const auto next = [&state](int n)
  {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<int>((state >> 33) % static_cast<std::uint64_t>(n));
  };
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial)
  {
    cv::Mat ids(h, w, CV_16UC1, cv::Scalar(0));
    for (int b = 0; b < 6; ++b)  // overlapping rectangles of ids 1-3, some reaching the border
    {
      const int x0 = next(w) - 10, y0 = next(h) - 10;
      cv::rectangle(ids, cv::Rect(x0, y0, 8 + next(50), 8 + next(40)), cv::Scalar(1 + next(3)), cv::FILLED);
    }
    for (int k = 0; k < 200; ++k) ids.at<std::uint16_t>(next(h), next(w)) = static_cast<std::uint16_t>(next(4));
    const bool eight_bit = trial % 2 == 1;
    cv::Mat ids8;
    ids.convertTo(ids8, CV_8UC1);
    sp::LabelView labels;
    labels.data = eight_bit ? ids8.data : ids.data;
    labels.width = w;
    labels.height = h;
    labels.step = static_cast<int>(eight_bit ? ids8.step : ids.step);
    labels.bytes_per_pixel = eight_bit ? 1 : 2;
    sp::LabelRegion window;
    const bool use_window = trial % 3 == 2;
    window.pixels = 1;
    window.x0 = next(w / 2);
    window.y0 = next(h / 2);
    window.x1 = window.x0 + 20 + next(w / 2);
    window.y1 = window.y0 + 15 + next(h / 2);
    for (std::uint16_t id = 1; id <= 3; ++id)
    {
      sp::MaskCropConfig config;
      config.stride = 1;
      config.depth_gating = false;
      config.min_points = 3;
      config.erode_px = trial % 4;
      cv::Mat mask = ids == id;  // 255 where the id is
      if (use_window)
      {
        cv::Mat inside(h, w, CV_8UC1, cv::Scalar(0));
        const cv::Rect roi(window.x0, window.y0, std::min(w - 1, window.x1) - window.x0 + 1,
                           std::min(h - 1, window.y1) - window.y0 + 1);
        mask(roi).copyTo(inside(roi));
        mask = inside;
      }
      if (cv::countNonZero(mask) == 0) continue;
      cv::Mat eroded;
      const int e = config.erode_px;
      cv::erode(mask, eroded, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * e + 1, 2 * e + 1)));
      std::vector<int> expected;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
          if (eroded.at<std::uint8_t>(v, u)) expected.push_back(v * w + u);
      const sp::MaskCropResult r = sp::cropMask(cloud, labels, id, config, use_window ? &window : nullptr);
      ASSERT_EQ(r.mask_pixels, cv::countNonZero(mask)) << "trial " << trial << " id " << id;
      EXPECT_EQ(r.eroded_pixels, static_cast<int>(expected.size())) << "trial " << trial << " id " << id;
      if (expected.size() >= 3)
      {
        EXPECT_EQ(r.indices, expected) << "trial " << trial << " id " << id;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 150);
}
