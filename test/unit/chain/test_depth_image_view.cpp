// Depth images read in place (CloudView::depthImage): the points they make, their invalid pixels, and every stage
// that reads the cloud giving through a depth image what it gives through the cloud made of the same depths.
#include "depth_twins.h"
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/depth/box_depth.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/segment/depth_segmenter.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sp = substation_perception::core;
using Encoding = sp::CloudView::Encoding;

namespace
{
/// One simulated frame of substation_bay as a driver gives it: a 16UC1 depth image (mm), the same as 32FC1 (m),
/// and the 16-byte XYZ cloud back-projected from those millimetres (what depth_image_proc would publish).
struct DepthFrame
{
  sp::CameraIntrinsics camera;
  std::vector<float> rendered;  ///< the renderer's own cloud (4 floats a pixel)
  sp::DepthTwins twins;         ///< its 16UC1 image and the cloud of those millimetres
  std::vector<float> metres;    ///< 32FC1, the millimetres in metres (NaN where 0)
  std::vector<std::uint16_t> labels;
  std::vector<sp::GroundTruthBox, Eigen::aligned_allocator<sp::GroundTruthBox>> truth;
  sp::Catalog catalog;
  Eigen::Isometry3d T_map_cam = Eigen::Isometry3d::Identity();

  explicit DepthFrame(double t)
  {
    const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
    catalog = scene.catalog;
    const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 3);
    const int n = camera.width * camera.height;
    rendered.resize(4 * static_cast<std::size_t>(n));
    labels.resize(static_cast<std::size_t>(n));
    sp::FrameBuffers buffers;
    buffers.points = rendered.data();
    buffers.labels = labels.data();
    T_map_cam = scene.camera_path.poseAt(t);
    renderer.render(T_map_cam, 7, buffers);
    truth = renderer.groundTruth(T_map_cam, labels.data());
    twins = sp::makeDepthTwins(rendered.data(), camera);
    metres.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < metres.size(); ++i)
      metres[i] = twins.mm[i] ? twins.mm[i] * 0.001f : std::numeric_limits<float>::quiet_NaN();
  }
  sp::CloudView u16() const { return twins.u16(); }
  sp::CloudView f32() const
  {
    return sp::CloudView::depthImage(metres.data(), camera.width, camera.height, 4 * camera.width, Encoding::depth_f32,
                                     static_cast<float>(camera.fx), static_cast<float>(camera.fy),
                                     static_cast<float>(camera.cx), static_cast<float>(camera.cy));
  }
  sp::CloudView xyz() const { return twins.xyz(); }
  sp::LabelView labelView() const { return sp::LabelView::mono16(labels.data(), camera.width, camera.height); }
  /// The simulator's own detections of the frame (perfect masks, ROIs).
  std::vector<sp::Detection2D> detections()
  {
    return sp::makeSegmentation(labels.data(), camera.width, camera.height, truth, sp::SegmentationDegradation(),
                                catalog, 0, 0);
  }
};
}  // namespace

TEST(DepthImageView, MakesPointsFromPixelAndDepthAndReadsInvalidAsNaN)
{
  // 3 x 2 pixels, fx 500 fy 400 cx 1 cy 0.5: pixel (2, 1) at 2 m is ((2 - 1) 2 / 500, (1 - 0.5) 2 / 400, 2).
  const std::uint16_t mm[6] = {0, 1000, 1500, 2500, 0, 2000};
  const sp::CloudView v = sp::CloudView::depthImage(mm, 3, 2, 6, Encoding::depth_u16, 500.0f, 400.0f, 1.0f, 0.5f);
  ASSERT_EQ(v.validate(), "");
  EXPECT_TRUE(v.isDepthImage());
  const Eigen::Vector3f p = v.point(5);
  EXPECT_NEAR(p.x(), 0.004f, 1e-7f);
  EXPECT_NEAR(p.y(), 0.0025f, 1e-7f);
  EXPECT_FLOAT_EQ(p.z(), 2.0f);
  EXPECT_FLOAT_EQ(v.z(2), 1.5f);
  EXPECT_FALSE(v.isValid(0));  // 0 mm: no return
  EXPECT_FALSE(v.isValid(4));
  EXPECT_TRUE(v.isValid(3));
  const float m[4] = {1.25f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), -1.0f};
  const sp::CloudView f = sp::CloudView::depthImage(m, 2, 2, 8, Encoding::depth_f32, 500.0f, 500.0f, 0.5f, 0.5f);
  ASSERT_EQ(f.validate(), "");
  EXPECT_TRUE(f.isValid(0));
  for (int i = 1; i < 4; ++i) EXPECT_FALSE(f.isValid(i)) << i;  // NaN, inf and <= 0 are no depth
}

TEST(DepthImageView, RefusesMissingIntrinsicsAndShortRows)
{
  const std::uint16_t mm[6] = {};
  EXPECT_NE(sp::CloudView::depthImage(mm, 3, 2, 6, Encoding::depth_u16, 0.0f, 400.0f, 1.0f, 0.5f).validate(), "");
  EXPECT_NE(sp::CloudView::depthImage(mm, 3, 2, 4, Encoding::depth_u16, 500.0f, 400.0f, 1.0f, 0.5f).validate(), "");
  EXPECT_NE(sp::CloudView::depthImage(nullptr, 3, 2, 6, Encoding::depth_u16, 500.0f, 400.0f, 1.0f, 0.5f).validate(),
            "");
  EXPECT_EQ(sp::CloudView::depthImage(mm, 3, 2, 8, Encoding::depth_u16, 500.0f, 400.0f, 1.0f, 0.5f).validate(), "");
}

TEST(DepthImageView, TheChainFitsTheSameCuboidsThroughTheDepthImage)
{
  DepthFrame f(2.0);
  const std::vector<sp::Detection2D> detections = f.detections();
  ASSERT_GE(detections.size(), 2u);
  const sp::CuboidPipelineConfig config;
  const sp::FrameFit from_cloud = sp::fitCuboids(f.xyz(), f.labelView(), detections, f.catalog, config);
  int fitted = 0;
  for (const sp::CloudView& depth : {f.u16(), f.f32()})
  {
    const sp::FrameFit from_depth = sp::fitCuboids(depth, f.labelView(), detections, f.catalog, config);
    ASSERT_EQ(from_depth.instances.size(), from_cloud.instances.size());
    for (std::size_t i = 0; i < from_cloud.instances.size(); ++i)
    {
      const sp::InstanceFit& a = from_cloud.instances[i];
      const sp::InstanceFit& b = from_depth.instances[i];
      EXPECT_EQ(a.status, b.status) << "instance " << a.id;
      if (!a.ok() || !b.ok()) continue;
      ++fitted;
      // The same floats in, the same cuboid out (to float rounding of the sums).
      EXPECT_EQ(a.segment.indices.size(), b.segment.indices.size()) << "instance " << a.id;
      EXPECT_EQ(a.cuboid.face, b.cuboid.face) << "instance " << a.id;
      EXPECT_LT((a.cuboid.position - b.cuboid.position).norm(), 1e-4) << "instance " << a.id;
      EXPECT_LT((a.cuboid.rotation - b.cuboid.rotation).norm(), 1e-4) << "instance " << a.id;
    }
  }
  EXPECT_GE(fitted, 4);
  // Against the renderer's own cloud the millimetres cost little: within a few mm at 2-4 m.
  const sp::FrameFit from_render =
      sp::fitCuboids(sp::CloudView::packedXyz(f.rendered.data(), f.camera.width, f.camera.height), f.labelView(),
                     detections, f.catalog, config);
  // A partial fit's centre along its cut side is unobservable (it moves with any change of the input; the map
  // leaves such fits out): there the face it saw is compared, its plane, within its single-frame precision (up to
  // half a degree at 6 m, where a different refit sample is another draw of the noise).
  int whole = 0, partial = 0;
  for (std::size_t i = 0; i < from_cloud.instances.size(); ++i)
  {
    const sp::InstanceFit& a = from_cloud.instances[i];
    const sp::InstanceFit& b = from_render.instances[i];
    if (!a.ok() || !b.ok() || a.cuboid.face != b.cuboid.face) continue;
    if (!a.cuboid.partial && !b.cuboid.partial)
    {
      ++whole;
      EXPECT_LT((a.cuboid.position - b.cuboid.position).norm(), 0.01) << "instance " << a.id;
      continue;
    }
    ++partial;
    const sp::FaceRectangle &fa = a.rectangles.front(), &fb = b.rectangles.front();
    EXPECT_LT(std::acos(std::min(1.0, fa.normal.dot(fb.normal))) * 180.0 / M_PI, 1.0) << "instance " << a.id;
    EXPECT_LT(std::abs(fa.normal.dot(fa.center - fb.center)), 0.005) << "instance " << a.id;
  }
  EXPECT_GE(whole, 1);
  EXPECT_GE(partial, 4);
}

TEST(DepthImageView, BoxDepthMeasuresTheSameDistances)
{
  DepthFrame f(8.0);
  const std::vector<sp::Detection2D> detections = f.detections();
  ASSERT_FALSE(detections.empty());
  for (const bool robust : {false, true})
    for (const bool mask : {false, true})
    {
      sp::BoxDepthConfig config;
      config.method = robust ? sp::DepthMethod::kRobust : sp::DepthMethod::kPaper;
      sp::BoxDepthEstimator estimator(config);
      const sp::LabelView labels = f.labelView();
      const std::vector<sp::DepthResult> a = estimator.estimate(f.xyz(), mask ? &labels : nullptr, detections);
      for (const sp::CloudView& depth : {f.u16(), f.f32()})
      {
        const std::vector<sp::DepthResult> b = estimator.estimate(depth, mask ? &labels : nullptr, detections);
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i)
        {
          EXPECT_EQ(a[i].status, b[i].status) << i;
          EXPECT_EQ(a[i].n_points, b[i].n_points) << i;
          EXPECT_NEAR(a[i].distance, b[i].distance, 1e-4)
              << i << (robust ? " robust" : " paper") << (mask ? " mask" : "");
          EXPECT_LT((a[i].position - b[i].position).norm(), 1e-4) << i;
        }
      }
    }
}

TEST(DepthImageView, TheDepthSegmenterAndTheMapSeeTheSame)
{
  const DepthFrame f(4.0);
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), f.catalog);
  const Eigen::Vector3d up = f.T_map_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  const sp::InstanceMasks a = segmenter.segment(f.xyz(), nullptr, up);
  ASSERT_FALSE(a.detections.empty());
  for (const sp::CloudView& depth : {f.u16(), f.f32()})
  {
    const sp::InstanceMasks b = segmenter.segment(depth, nullptr, up);
    ASSERT_EQ(a.detections.size(), b.detections.size());
    for (std::size_t i = 0; i < a.detections.size(); ++i)
      EXPECT_EQ(a.detections[i].class_name, b.detections[i].class_name);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.labels.size(); ++i) differ += a.labels[i] != b.labels[i];
    EXPECT_LE(differ, a.labels.size() / 1000) << "label pixels that differ";
  }
  sp::OccupancyMap from_cloud, from_depth;
  const sp::InsertStats sa = from_cloud.insertCloud(f.xyz(), f.T_map_cam);
  const sp::InsertStats sb = from_depth.insertCloud(f.u16(), f.T_map_cam);
  EXPECT_GT(sa.valid_points, 20000);
  EXPECT_EQ(sa.valid_points, sb.valid_points);
  EXPECT_EQ(from_cloud.occupiedVoxels().size(), from_depth.occupiedVoxels().size());
}

TEST(DepthImageView, ZeroPointsOfRealsenseCloudsAreNoReturn)
{
  // realsense2_camera's ordered_pc marks "no return" as 0, 0, 0 (not NaN), with is_dense true: the map must not
  // make them hits at the camera, and the chain and BoxDepth must not count them.
  DepthFrame f(2.0);
  std::vector<float> zeros = f.twins.cloud;
  int marked = 0;
  for (std::size_t i = 0; i < zeros.size() / 4; ++i)
    if (!(zeros[4 * i + 2] > 0.0f) || i % 7 == 0)
    {
      zeros[4 * i] = zeros[4 * i + 1] = zeros[4 * i + 2] = 0.0f;
      f.twins.cloud[4 * i] = f.twins.cloud[4 * i + 1] = f.twins.cloud[4 * i + 2] =
          std::numeric_limits<float>::quiet_NaN();
      ++marked;
    }
  ASSERT_GT(marked, 10000);
  const sp::CloudView nan_view = f.xyz();
  const sp::CloudView zero_view = sp::CloudView::packedXyz(zeros.data(), f.camera.width, f.camera.height);
  sp::OccupancyMap with_nan, with_zero;
  EXPECT_EQ(with_nan.insertCloud(nan_view, f.T_map_cam).valid_points,
            with_zero.insertCloud(zero_view, f.T_map_cam).valid_points);
  EXPECT_LT(with_zero.occupancy(f.T_map_cam.translation()), 0.5);  // the camera's own voxel is no hit
  const std::vector<sp::Detection2D> detections = f.detections();
  sp::BoxDepthEstimator estimator{sp::BoxDepthConfig()};
  const std::vector<sp::DepthResult> a = estimator.estimate(nan_view, nullptr, detections);
  const std::vector<sp::DepthResult> b = estimator.estimate(zero_view, nullptr, detections);
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    EXPECT_EQ(a[i].n_points, b[i].n_points) << i;
    EXPECT_NEAR(a[i].distance, b[i].distance, 1e-5) << i;
  }
  const sp::CuboidPipelineConfig config;
  const sp::FrameFit fa = sp::fitCuboids(nan_view, f.labelView(), detections, f.catalog, config);
  const sp::FrameFit fb = sp::fitCuboids(zero_view, f.labelView(), detections, f.catalog, config);
  for (std::size_t i = 0; i < fa.instances.size(); ++i)
  {
    EXPECT_EQ(fa.instances[i].status, fb.instances[i].status) << i;
    EXPECT_EQ(fa.instances[i].segment.indices.size(), fb.instances[i].segment.indices.size())
        << i << " " << fa.instances[i].message << " / " << fb.instances[i].message;
  }
}
