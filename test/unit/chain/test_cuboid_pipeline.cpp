// cuboid_pipeline: the whole chain for a frame, and every bad input of the issue.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/common/config_error.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>

#include <limits>

namespace sp = substation_perception::core;
using sp::testing::SynthBox;
using sp::testing::SynthFrame;

namespace
{
sp::Catalog catalog()
{
  return sp::Catalog::parse("classes: {cabinet: {dimensions: [0.8, 0.6, 2.0]}, box: {dimensions: [0.32, 0.26, 0.22]}}");
}

struct Scene
{
  SynthFrame frame;
  std::vector<SynthBox> boxes;
  std::vector<sp::Detection2D> detections;
};

/// A cabinet (id 1) and a small box on the floor next to it (id 2), with D435-like noise.
Scene twoBoxes()
{
  Scene s;
  SynthBox cabinet;
  cabinet.R = sp::testing::uprightFacing(15.0, 8.0);
  cabinet.t = Eigen::Vector3d(-0.5, 0.0, 3.6);
  SynthBox box;
  box.id = 2;
  box.dims = Eigen::Vector3d(0.32, 0.26, 0.22);
  box.R = sp::testing::uprightFacing(-30.0, 8.0);
  box.t = Eigen::Vector3d(0.7, 0.4, 2.2);
  s.boxes = {cabinet, box};
  s.frame = sp::testing::render(s.boxes, {}, 0.0026, 4);
  sp::Detection2D a, b;
  a.id = 1;
  a.class_name = "cabinet";
  b.id = 2;
  b.class_name = "box";
  b.score = 0.8f;
  s.detections = {a, b};
  return s;
}

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, const Eigen::Vector3d& dims)
{
  double best = 180.0;
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(dims, 1e-9))
    best = std::min(best, Eigen::AngleAxisd(Eigen::Matrix3d(b.transpose() * a * s)).angle() * 180.0 / M_PI);
  return best;
}
}  // namespace

TEST(CuboidPipeline, FitsEveryBoxOfAFrame)
{
  const Scene s = twoBoxes();
  const sp::FrameFit fit =
      sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), sp::CuboidPipelineConfig());
  ASSERT_TRUE(fit.status == sp::FitStatus::kOk) << fit.message;
  ASSERT_EQ(fit.instances.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
  {
    const sp::InstanceFit& f = fit.instances[i];
    SCOPED_TRACE("instance " + std::to_string(f.id));
    ASSERT_TRUE(f.ok()) << f.message;
    EXPECT_EQ(f.id, s.detections[i].id);
    EXPECT_EQ(f.class_name, s.detections[i].class_name);
    EXPECT_EQ(f.score, s.detections[i].score);
    EXPECT_TRUE(f.cuboid.known_class);
    const SynthBox& b = s.boxes[i];
    const double range = b.t.norm();
    EXPECT_LT((f.cuboid.position - b.t).norm(), 0.01 * range);
    EXPECT_LT(rotationErrorDeg(f.cuboid.rotation, b.R, b.dims), 1.0);
    EXPECT_FALSE(f.cuboid.partial);
    EXPECT_EQ(f.rectangles.size(), f.planes.faces.size());
    EXPECT_GE(f.times.plane_segmentation_ms, 0.0);
    EXPECT_GT(f.times.total(), 0.0);
  }
  EXPECT_GE(fit.total_ms, fit.times.plane_segmentation_ms);
  EXPECT_GT(fit.regions_ms, 0.0);  // no ROIs in the detections: one label scan
}

TEST(CuboidPipeline, DetectionRoisGiveTheSameFit)
{
  const Scene s = twoBoxes();
  std::vector<sp::Detection2D> with_roi = s.detections;
  const std::vector<sp::LabelRegion> regions = sp::labelRegions(s.frame.labelView(), 2);
  for (sp::Detection2D& d : with_roi)
  {
    const sp::LabelRegion& r = regions[d.id];
    d.roi_x = r.x0;
    d.roi_y = r.y0;
    d.roi_width = r.x1 - r.x0 + 1;
    d.roi_height = r.y1 - r.y0 + 1;
  }
  const sp::CuboidPipelineConfig config;
  const sp::FrameFit a = sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), config);
  const sp::FrameFit b = sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), with_roi, catalog(), config);
  EXPECT_EQ(b.regions_ms, 0.0);
  for (std::size_t i = 0; i < 2; ++i)
  {
    EXPECT_EQ(a.instances[i].segment.indices, b.instances[i].segment.indices);
    EXPECT_LT((a.instances[i].cuboid.position - b.instances[i].cuboid.position).norm(), 1e-12);
  }
}

TEST(CuboidPipeline, RoisAtTheEndOfTheIntRangeAreClippedNotOverflowed)
{
  // A fit_cuboids request's ROI is uint32: x_offset 2147483637 with width 100 passed INT_MAX in origin + size
  // (signed overflow: UB, fatal under scripts/test --sanitize). Now the window lies past the image: the id is
  // not found in it, and the other instance is fitted.
  Scene s = twoBoxes();
  s.detections[0].roi_x = std::numeric_limits<int>::max() - 10;
  s.detections[0].roi_y = 0;
  s.detections[0].roi_width = 100;
  s.detections[0].roi_height = std::numeric_limits<int>::max();
  const sp::FrameFit fit =
      sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), sp::CuboidPipelineConfig());
  ASSERT_EQ(fit.instances.size(), 2u);
  EXPECT_EQ(fit.instances[0].status, sp::FitStatus::kIdMissing) << fit.instances[0].message;
  EXPECT_TRUE(fit.instances[1].ok()) << fit.instances[1].message;
}

TEST(CuboidPipeline, UnknownClassGetsItsFaceRectangle)
{
  Scene s = twoBoxes();
  s.detections[1].class_name = "not_in_catalog";
  const sp::FrameFit fit =
      sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), sp::CuboidPipelineConfig());
  const sp::InstanceFit& f = fit.instances[1];
  ASSERT_TRUE(f.ok()) << f.message;
  EXPECT_FALSE(f.cuboid.known_class);
  EXPECT_EQ(f.cuboid.face, "measured");
  EXPECT_GT(f.cuboid.dimensions.x(), 0.2);
  EXPECT_EQ(f.cuboid.dimensions.z(), 0.0);
  EXPECT_TRUE(fit.instances[0].cuboid.known_class);
}

TEST(CuboidPipeline, DuplicatedAndMissingIdsFailAloneAndTheRestIsFitted)
{
  Scene s = twoBoxes();
  sp::Detection2D dup = s.detections[0];
  sp::Detection2D missing;
  missing.id = 9;
  missing.class_name = "cabinet";
  s.detections.push_back(dup);
  s.detections.push_back(missing);
  const sp::FrameFit fit =
      sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), sp::CuboidPipelineConfig());
  ASSERT_EQ(fit.instances.size(), 4u);
  EXPECT_TRUE(fit.instances[0].ok());
  EXPECT_TRUE(fit.instances[1].ok());
  EXPECT_EQ(fit.instances[2].status, sp::FitStatus::kDuplicateId);
  EXPECT_NE(fit.instances[2].message.find("twice"), std::string::npos);
  EXPECT_EQ(fit.instances[3].status, sp::FitStatus::kIdMissing);
  EXPECT_EQ(fit.instances[3].message.rfind("mask_crop: ", 0), 0u) << "the message names the stage";
}

TEST(CuboidPipeline, AllNanSegmentAndWholeImageMaskFail)
{
  Scene s = twoBoxes();
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 30; ++u)
    {
      s.frame.setLabel(u, v, 5);
      s.frame.setInvalid(u, v);
    }
  sp::Detection2D nan_det;
  nan_det.id = 5;
  nan_det.class_name = "box";
  s.detections.push_back(nan_det);
  const sp::FrameFit fit =
      sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), sp::CuboidPipelineConfig());
  EXPECT_EQ(fit.instances[2].status, sp::FitStatus::kAllInvalid);
  EXPECT_TRUE(fit.instances[0].ok());

  SynthFrame all = s.frame;
  std::fill(all.labels.begin(), all.labels.end(), 1);
  const sp::FrameFit full =
      sp::fitCuboids(all.cloud(), all.labelView(), {s.detections[0]}, catalog(), sp::CuboidPipelineConfig());
  EXPECT_EQ(full.instances[0].status, sp::FitStatus::kFullMask);
}

TEST(CuboidPipeline, UnusableFramesFailEveryInstanceWithTheReason)
{
  const Scene s = twoBoxes();
  const sp::CuboidPipelineConfig config;
  sp::CloudView unorganized = s.frame.cloud();
  unorganized.width *= unorganized.height;
  unorganized.height = 1;
  const sp::FrameFit a = sp::fitCuboids(unorganized, s.frame.labelView(), s.detections, catalog(), config);
  EXPECT_EQ(a.status, sp::FitStatus::kInvalidInput);
  ASSERT_EQ(a.instances.size(), 2u);
  for (const sp::InstanceFit& f : a.instances) EXPECT_EQ(f.status, sp::FitStatus::kInvalidInput);
  EXPECT_NE(a.message.find("organized"), std::string::npos);

  sp::LabelView small = s.frame.labelView();
  small.width = 320;
  const sp::FrameFit b = sp::fitCuboids(s.frame.cloud(), small, s.detections, catalog(), config);
  EXPECT_EQ(b.status, sp::FitStatus::kSizeMismatch);
  for (const sp::InstanceFit& f : b.instances) EXPECT_EQ(f.status, sp::FitStatus::kSizeMismatch);

  const sp::FrameFit empty = sp::fitCuboids(sp::CloudView(), s.frame.labelView(), {}, catalog(), config);
  EXPECT_TRUE(empty.instances.empty());
  const sp::FrameFit none = sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), {}, catalog(), config);
  EXPECT_EQ(none.status, sp::FitStatus::kOk);
  EXPECT_TRUE(none.instances.empty());
}

TEST(CuboidPipeline, InvalidConfigThrowsConfigErrorNamingTheStage)
{
  const Scene s = twoBoxes();
  sp::CuboidPipelineConfig config;
  config.plane_segmentation.max_planes = 0;
  EXPECT_EQ(config.validate().rfind("plane_segmentation: ", 0), 0u);
  EXPECT_THROW(sp::fitCuboids(s.frame.cloud(), s.frame.labelView(), s.detections, catalog(), config), sp::ConfigError);
}
