// Ray casting, rendering, ground truth and segmentation of the simulated camera (noise off unless stated).
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace core = substation_perception::core;

namespace
{
core::SceneObject box(const Eigen::Vector3d& dims, const Eigen::Vector3d& centre, double yaw_deg, std::uint16_t id)
{
  core::SceneObject o;
  o.class_name = id > 0 ? "cabinet" : "clutter";
  o.name = "box_" + std::to_string(id);
  o.dimensions = dims;
  o.T_map_object.translation() = centre;
  o.T_map_object.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  o.instance_id = id;
  return o;
}

core::SceneObject cylinder(double radius, double height, const Eigen::Vector3d& centre)
{
  core::SceneObject o;
  o.class_name = "clutter";
  o.shape = core::ShapeType::kCylinder;
  o.dimensions = Eigen::Vector3d(2 * radius, 2 * radius, height);
  o.T_map_object.translation() = centre;
  return o;
}

core::DepthNoiseModel noNoise()
{
  core::DepthNoiseModel noise;
  noise.enabled = false;
  noise.min_range_m = 0.0;
  noise.max_range_m = 1e5;  // the floor reaches far towards the horizon
  noise.max_incidence_deg = 90.0;
  return noise;
}

/// Camera at `position` looking along map +x (body yaw/pitch in degrees).
Eigen::Isometry3d cameraAt(const Eigen::Vector3d& position, double yaw_deg = 0.0, double pitch_deg = 0.0)
{
  core::CameraKeyframe k;
  k.position = position;
  k.yaw_deg = yaw_deg;
  k.pitch_deg = pitch_deg;
  return core::opticalPose(k);
}

struct Frame
{
  explicit Frame(const core::CameraIntrinsics& K)
    : points(4 * static_cast<std::size_t>(K.width) * K.height),
      rgb(3 * static_cast<std::size_t>(K.width) * K.height),
      labels(static_cast<std::size_t>(K.width) * K.height),
      width(K.width)
  {
  }
  core::FrameBuffers buffers() { return core::FrameBuffers{points.data(), rgb.data(), labels.data()}; }
  float z(int u, int v) const { return points[4 * (static_cast<std::size_t>(v) * width + u) + 2]; }
  Eigen::Vector3f point(int u, int v) const
  {
    const float* p = &points[4 * (static_cast<std::size_t>(v) * width + u)];
    return Eigen::Vector3f(p[0], p[1], p[2]);
  }
  std::uint16_t label(int u, int v) const { return labels[static_cast<std::size_t>(v) * width + u]; }
  std::vector<float> points;
  std::vector<std::uint8_t> rgb;
  std::vector<std::uint16_t> labels;
  int width;
};

core::Catalog testCatalog()
{
  core::Catalog catalog;
  catalog.add("cabinet", Eigen::Vector3d(0.8, 0.6, 2.0));
  catalog.add("white_box", Eigen::Vector3d(0.32, 0.26, 0.22));
  return catalog;
}
}  // namespace

TEST(SimRenderer, RayHitsTheNearFaceOfABox)
{
  core::Scene scene;
  scene.has_floor = false;
  scene.objects.push_back(box(Eigen::Vector3d(0.8, 0.6, 2.0), Eigen::Vector3d(3, 0, 0), 0.0, 1));
  const core::SceneRenderer renderer(scene, core::CameraIntrinsics(), noNoise());
  const core::RayHit hit = renderer.castRay(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX());
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range, 3.0 - 0.4, 1e-12);
  EXPECT_TRUE(hit.point.isApprox(Eigen::Vector3d(2.6, 0, 0)));
  EXPECT_TRUE(hit.normal.isApprox(-Eigen::Vector3d::UnitX()));
  EXPECT_EQ(hit.label, 1);
  EXPECT_EQ(hit.object_index, 0);
  // From the side (along -y from y = 5) the +y face at y = 0.3 is hit.
  const core::RayHit side = renderer.castRay(Eigen::Vector3d(3, 5, 0.5), -Eigen::Vector3d::UnitY());
  ASSERT_TRUE(side.hit);
  EXPECT_NEAR(side.range, 5.0 - 0.3, 1e-12);
  EXPECT_TRUE(side.normal.isApprox(Eigen::Vector3d::UnitY()));
  // Just past the edge: a miss.
  EXPECT_FALSE(renderer.castRay(Eigen::Vector3d(0, 0.31, 0), Eigen::Vector3d::UnitX()).hit);
  EXPECT_FALSE(renderer.castRay(Eigen::Vector3d::Zero(), -Eigen::Vector3d::UnitX()).hit);
}

TEST(SimRenderer, RayHitsARotatedBoxCylinderAndFloor)
{
  core::Scene scene;
  scene.floor_height = -1.0;
  scene.objects.push_back(box(Eigen::Vector3d(0.8, 0.6, 2.0), Eigen::Vector3d(3, 0, 0), 90.0, 1));
  scene.objects.push_back(cylinder(0.5, 2.0, Eigen::Vector3d(0, 4, 0)));
  const core::SceneRenderer renderer(scene, core::CameraIntrinsics(), noNoise());
  // Yawed 90 degrees, the 0.6 m depth lies along map x.
  const core::RayHit rotated = renderer.castRay(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX());
  EXPECT_NEAR(rotated.range, 3.0 - 0.3, 1e-12);
  EXPECT_TRUE(rotated.normal.isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  // Cylinder side, off-centre: |(x, 4 - t)| = 0.5 with x = 0.3 -> t = 4 - 0.4.
  const core::RayHit side = renderer.castRay(Eigen::Vector3d(0.3, 0, 0), Eigen::Vector3d::UnitY());
  ASSERT_TRUE(side.hit);
  EXPECT_NEAR(side.range, 3.6, 1e-12);
  EXPECT_TRUE(side.normal.isApprox(Eigen::Vector3d(0.6, -0.8, 0), 1e-12));
  EXPECT_EQ(side.label, 0);
  // Cylinder top cap from above.
  const core::RayHit cap = renderer.castRay(Eigen::Vector3d(0.2, 4.1, 5), -Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(cap.range, 4.0, 1e-12);
  EXPECT_TRUE(cap.normal.isApprox(Eigen::Vector3d::UnitZ()));
  // Floor.
  const core::RayHit floor = renderer.castRay(Eigen::Vector3d(-5, -5, 1), Eigen::Vector3d(0, 0, -1));
  EXPECT_NEAR(floor.range, 2.0, 1e-12);
  EXPECT_EQ(floor.object_index, -1);
  EXPECT_TRUE(floor.normal.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(renderer.castRay(Eigen::Vector3d(-5, -5, 1), Eigen::Vector3d(0, 0, 1)).hit);
}

TEST(SimRenderer, FrontalBoxRendersAtTheFaceDepth)
{
  core::Scene scene;
  scene.has_floor = false;
  scene.objects.push_back(box(Eigen::Vector3d(0.8, 0.6, 2.0), Eigen::Vector3d(3, 0, 1), 0.0, 1));
  const core::CameraIntrinsics K;
  const core::SceneRenderer renderer(scene, K, noNoise());
  Frame frame(K);
  renderer.render(cameraAt(Eigen::Vector3d(0, 0, 1)), 0, frame.buffers());
  // The centre ray (u, v) = (cx, cy) falls between pixels; the four around it see the face at z = 2.6.
  for (int u = 319; u <= 320; ++u)
    for (int v = 239; v <= 240; ++v)
    {
      EXPECT_FLOAT_EQ(frame.z(u, v), 2.6f);
      EXPECT_EQ(frame.label(u, v), 1);
      EXPECT_NEAR(frame.point(u, v).x(), 2.6 * (u - K.cx) / K.fx, 1e-6);
    }
  // The face spans y in [-0.3, 0.3] (image x) and z in [0, 2] (image y, down): about +-71 and +-237 pixels.
  const int half_width = static_cast<int>(0.3 / 2.6 * K.fx);
  EXPECT_EQ(frame.label(static_cast<int>(K.cx) - half_width + 1, 240), 1);
  EXPECT_EQ(frame.label(static_cast<int>(K.cx) - half_width - 2, 240), 0);
  EXPECT_TRUE(std::isnan(frame.z(static_cast<int>(K.cx) - half_width - 2, 240)));
  EXPECT_EQ(frame.label(319, 5), 1);
  EXPECT_EQ(frame.label(319, 1), 0);
  // rgb8 and the packed float hold the same colour; the lit face is not black.
  const std::size_t i = 240 * 640 + 320;
  std::uint32_t packed;
  std::memcpy(&packed, &frame.points[4 * i + 3], 4);
  EXPECT_EQ(packed >> 16, frame.rgb[3 * i]);
  EXPECT_EQ((packed >> 8) & 0xFF, frame.rgb[3 * i + 1]);
  EXPECT_EQ(packed & 0xFF, frame.rgb[3 * i + 2]);
  EXPECT_GT(frame.rgb[3 * i], 100);
}

TEST(SimRenderer, RenderAgreesWithCastRayAcrossTheBay)
{
  // The renderer's fast path (per-row face spans, per-object rectangles) must see exactly what a plain ray
  // cast through the pixel sees, along the whole camera path of the cluttered scene.
  const core::Scene scene = core::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
  const core::CameraIntrinsics K;
  const core::SceneRenderer renderer(scene, K, noNoise());
  Frame frame(K);
  int compared = 0;
  int label_mismatch = 0;
  int depth_mismatch = 0;
  // The camera path, then random poses all over the bay (near walls, tilted, rolled): the near-plane
  // clipping of solids that straddle the camera plane is exercised too.
  std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> poses;
  for (double t = 0.0; t < scene.camera_path.duration(); t += 1.5) poses.push_back(scene.camera_path.poseAt(t));
  const std::uint32_t seed = 20240611u;
  std::mt19937 random(seed);  // the engine's output is fixed by the standard; std:: distributions are not
  const auto uniform = [&random](double lo, double hi) { return lo + (hi - lo) * (random() / 4294967296.0); };
  for (int k = 0; k < 12; ++k)
  {
    core::CameraKeyframe key;
    key.position = Eigen::Vector3d(uniform(-2.3, 9.8), uniform(-6.8, -0.4), uniform(0.2, 3.0));
    key.yaw_deg = uniform(0.0, 360.0);
    key.pitch_deg = uniform(-60.0, 60.0);
    key.roll_deg = uniform(-30.0, 30.0);
    poses.push_back(core::opticalPose(key));
  }
  for (const Eigen::Isometry3d& T : poses)
  {
    renderer.render(T, 0, frame.buffers());
    for (int v = 1; v < K.height; v += 7)
      for (int u = 2; u < K.width; u += 7)
      {
        const Eigen::Vector3d ray = K.ray(u, v);
        const core::RayHit hit = renderer.castRay(T.translation(), (T.linear() * ray).normalized());
        ++compared;
        if (hit.label != frame.label(u, v)) ++label_mismatch;
        const double expected_z = hit.hit ? hit.range / ray.norm() : std::nan("");
        const float z = frame.z(u, v);
        if (std::isnan(expected_z) != std::isnan(z) || (!std::isnan(z) && std::abs(z - expected_z) > 1e-4 * expected_z))
          ++depth_mismatch;
      }
  }
  // Pixels whose ray grazes an edge may go either way in float; allow a handful in ~60k.
  EXPECT_LE(label_mismatch, compared / 5000) << compared << " pixels compared, seed " << seed;
  EXPECT_LE(depth_mismatch, compared / 5000) << compared << " pixels compared, seed " << seed;
}

TEST(SimRenderer, LabelsCoverAnObjectWhoseDepthIsInvalid)
{
  core::Scene scene;
  scene.has_floor = false;
  scene.objects.push_back(box(Eigen::Vector3d(0.5, 4.0, 4.0), Eigen::Vector3d(8.25, 0, 0), 0.0, 7));
  const core::CameraIntrinsics K;
  core::DepthNoiseModel noise;  // defaults: max range 6 m
  const core::SceneRenderer renderer(scene, K, noise);
  Frame frame(K);
  renderer.render(cameraAt(Eigen::Vector3d::Zero()), 0, frame.buffers());
  EXPECT_EQ(frame.label(320, 240), 7);
  EXPECT_TRUE(std::isnan(frame.point(320, 240).x()));
  EXPECT_TRUE(std::isnan(frame.z(320, 240)));
}

TEST(SimRenderer, GroundTruthPosesVisibilityAndBorderCuts)
{
  core::Scene scene;
  scene.has_floor = false;
  scene.objects.push_back(box(Eigen::Vector3d(0.8, 0.6, 2.0), Eigen::Vector3d(4, 0.5, 1.2), 30.0, 1));  // in view
  scene.objects.push_back(
      box(Eigen::Vector3d(0.4, 0.4, 0.4), Eigen::Vector3d(3, 1.6, 1.0), 0.0, 2));  // at the left border
  scene.objects.push_back(box(Eigen::Vector3d(0.4, 0.4, 0.4), Eigen::Vector3d(-3, 0, 1.0), 0.0, 3));  // behind
  scene.objects.push_back(box(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(9, 0, 0), 0.0, 0));           // clutter
  const core::CameraIntrinsics K;
  const core::SceneRenderer renderer(scene, K, noNoise());
  const Eigen::Isometry3d T_map_cam = cameraAt(Eigen::Vector3d(0, 0, 1.0));
  Frame frame(K);
  renderer.render(T_map_cam, 0, frame.buffers());
  const auto truth = renderer.groundTruth(T_map_cam, frame.labels.data());
  ASSERT_EQ(truth.size(), 3u);  // catalog enclosures only

  // T_cam_box of box 1 by hand: map (4, 0.5, 1.2) is 4 ahead, 0.5 left, 0.2 up of the camera, i.e.
  // optical (x right, y down, z forward) = (-0.5, -0.2, 4); its x axis (yaw 30) points forward-left.
  const core::GroundTruthBox& b1 = truth[0];
  EXPECT_EQ(b1.instance_id, 1);
  EXPECT_EQ(b1.class_name, "cabinet");
  EXPECT_TRUE(b1.T_cam_box.translation().isApprox(Eigen::Vector3d(-0.5, -0.2, 4.0), 1e-12));
  const Eigen::Vector3d x_axis = b1.T_cam_box.linear().col(0);
  EXPECT_TRUE(x_axis.isApprox(Eigen::Vector3d(-std::sin(M_PI / 6), 0.0, std::cos(M_PI / 6)), 1e-12));
  EXPECT_TRUE(b1.T_cam_box.linear().col(2).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_TRUE((T_map_cam * b1.T_cam_box).isApprox(b1.T_map_box, 1e-12));
  EXPECT_FALSE(b1.cut_by_border);
  EXPECT_GT(b1.visible_pixels, 1000);
  // Its ROI is the projection of its corners (the silhouette of a box is its corners' convex hull).
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3d p =
        b1.T_cam_box * Eigen::Vector3d((c & 1) ? 0.4 : -0.4, (c & 2) ? 0.3 : -0.3, (c & 4) ? 1.0 : -1.0);
    const Eigen::Vector2d px = K.project(p);
    u_min = std::min(u_min, px.x());
    u_max = std::max(u_max, px.x());
    v_min = std::min(v_min, px.y());
    v_max = std::max(v_max, px.y());
  }
  EXPECT_NEAR(b1.roi_x, u_min, 1.0);
  EXPECT_NEAR(b1.roi_x + b1.roi_width - 1, u_max, 1.0);
  EXPECT_NEAR(b1.roi_y, v_min, 1.0);
  EXPECT_NEAR(b1.roi_y + b1.roi_height - 1, v_max, 1.0);
  int counted = 0;
  for (const std::uint16_t l : frame.labels) counted += l == 1;
  EXPECT_EQ(b1.visible_pixels, counted);

  const core::GroundTruthBox& b2 = truth[1];
  EXPECT_TRUE(b2.cut_by_border);
  EXPECT_GT(b2.visible_pixels, 0);
  EXPECT_EQ(b2.roi_x, 0);
  const core::GroundTruthBox& b3 = truth[2];
  EXPECT_TRUE(b3.cut_by_border);
  EXPECT_EQ(b3.visible_pixels, 0);
}

TEST(SimRenderer, ShippedScenesShowEveryEnclosure)
{
  const core::CameraIntrinsics K;
  for (const char* name : {"single_box", "cabinet_row", "substation_bay"})
  {
    const core::Scene scene = core::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/" + name + ".yaml");
    const core::SceneRenderer renderer(scene, K, core::DepthNoiseModel());
    Frame frame(K);
    std::map<int, int> most_pixels;
    int cut_and_visible = 0;
    int frames = 0;
    for (double t = 0.0; t < scene.camera_path.duration(); t += 0.25, ++frames)
    {
      const Eigen::Isometry3d T = scene.camera_path.poseAt(t);
      renderer.render(T, static_cast<std::uint64_t>(frames), frame.buffers());
      for (const core::GroundTruthBox& g : renderer.groundTruth(T, frame.labels.data()))
      {
        most_pixels[g.instance_id] = std::max(most_pixels[g.instance_id], g.visible_pixels);
        cut_and_visible += g.cut_by_border && g.visible_pixels > 0;
      }
    }
    for (const core::SceneObject* e : scene.enclosures())
      EXPECT_GT(most_pixels[e->instance_id], 500) << name << ": " << e->name << " is never seen";
    if (std::string(name) == "substation_bay")
    {
      EXPECT_GT(cut_and_visible, 0) << "no box is ever cut by the border";
    }
  }
}

TEST(SimRenderer, ClutterPartlyOccludesEnclosuresInTheBay)
{
  const core::Scene bay = core::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/substation_bay.yaml");
  core::Scene bare = bay;
  bare.objects.erase(std::remove_if(bare.objects.begin(), bare.objects.end(),
                                    [](const core::SceneObject& o) { return o.class_name == "clutter"; }),
                     bare.objects.end());
  ASSERT_LT(bare.objects.size(), bay.objects.size());
  const core::CameraIntrinsics K;
  const core::SceneRenderer with(bay, K, noNoise());
  const core::SceneRenderer without(bare, K, noNoise());
  Frame a(K), b(K);
  int partly_hidden = 0;
  for (double t = 0.0; t < bay.camera_path.duration(); t += 1.0)
  {
    const Eigen::Isometry3d T = bay.camera_path.poseAt(t);
    with.render(T, 0, a.buffers());
    without.render(T, 0, b.buffers());
    const auto seen = with.groundTruth(T, a.labels.data());
    const auto unoccluded = without.groundTruth(T, b.labels.data());
    ASSERT_EQ(seen.size(), unoccluded.size());
    for (std::size_t k = 0; k < seen.size(); ++k)
      partly_hidden += seen[k].visible_pixels > 0 && seen[k].visible_pixels < 0.95 * unoccluded[k].visible_pixels;
  }
  EXPECT_GT(partly_hidden, 3) << "the clutter should hide parts of some enclosures along the path";
}

TEST(SimRenderer, RejectsBadIntrinsicsAndNoise)
{
  core::Scene scene;
  core::CameraIntrinsics K;
  K.fx = 0.0;
  try
  {
    core::SceneRenderer renderer(scene, K, core::DepthNoiseModel());
    FAIL() << "fx = 0 accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), "camera_info");
    EXPECT_NE(std::string(e.what()).find("fx"), std::string::npos);
  }
  core::DepthNoiseModel noise;
  noise.baseline_m = 0.0;
  try
  {
    core::SceneRenderer renderer(scene, core::CameraIntrinsics(), noise);
    FAIL() << "baseline 0 accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), "noise.baseline_m");
  }
  noise = core::DepthNoiseModel();
  noise.max_range_m = noise.min_range_m;
  EXPECT_THROW(core::SceneRenderer(scene, core::CameraIntrinsics(), noise), core::ConfigError);
  noise = core::DepthNoiseModel();
  noise.dropout_probability = 1.5;
  EXPECT_THROW(core::SceneRenderer(scene, core::CameraIntrinsics(), noise), core::ConfigError);
}

// ---- Segmentation ----------------------------------------------------------------------------------------

namespace
{
/// A 100 x 80 label image with rectangles: id 1 at [20, 50) x [10, 40), id 2 at [60, 90) x [30, 70).
struct Labels
{
  static constexpr int kWidth = 100;
  static constexpr int kHeight = 80;
  Labels() : pixels(kWidth * kHeight, 0)
  {
    fill(1, 20, 50, 10, 40);
    fill(2, 60, 90, 30, 70);
    truth.resize(2);
    truth[0].instance_id = 1;
    truth[0].class_name = "cabinet";
    truth[1].instance_id = 2;
    truth[1].class_name = "white_box";
  }
  void fill(std::uint16_t id, int u0, int u1, int v0, int v1)
  {
    for (int v = v0; v < v1; ++v)
      for (int u = u0; u < u1; ++u) pixels[v * kWidth + u] = id;
  }
  int area(std::uint16_t id) const { return static_cast<int>(std::count(pixels.begin(), pixels.end(), id)); }
  Eigen::Vector2d centroid(std::uint16_t id) const
  {
    Eigen::Vector2d sum(0, 0);
    int n = 0;
    for (int i = 0; i < kWidth * kHeight; ++i)
      if (pixels[i] == id)
      {
        sum += Eigen::Vector2d(i % kWidth, i / kWidth);
        ++n;
      }
    return sum / n;
  }
  std::vector<core::Detection2D> segment(const core::SegmentationDegradation& d, std::uint64_t seed = 1,
                                         std::uint64_t frame = 0)
  {
    return core::makeSegmentation(pixels.data(), kWidth, kHeight, truth, d, testCatalog(), seed, frame);
  }
  std::vector<std::uint16_t> pixels;
  std::vector<core::GroundTruthBox, Eigen::aligned_allocator<core::GroundTruthBox>> truth;
};
}  // namespace

TEST(SimSegmentation, PerfectSegmentationReportsEveryMask)
{
  Labels labels;
  const std::vector<std::uint16_t> before = labels.pixels;
  const auto detections = labels.segment(core::SegmentationDegradation());
  EXPECT_EQ(labels.pixels, before);
  ASSERT_EQ(detections.size(), 2u);
  EXPECT_EQ(detections[0].id, 1);
  EXPECT_EQ(detections[0].class_name, "cabinet");
  EXPECT_FLOAT_EQ(detections[0].score, 1.0f);
  EXPECT_EQ(detections[0].roi_x, 20);
  EXPECT_EQ(detections[0].roi_y, 10);
  EXPECT_EQ(detections[0].roi_width, 30);
  EXPECT_EQ(detections[0].roi_height, 30);
  EXPECT_EQ(detections[1].class_name, "white_box");
  EXPECT_EQ(detections[1].roi_height, 40);
}

TEST(SimSegmentation, ErodeShrinksAndDilateGrowsEachMask)
{
  Labels eroded;
  core::SegmentationDegradation d;
  d.erode_px = 3;
  const auto detections = eroded.segment(d);
  EXPECT_EQ(eroded.area(1), (30 - 6) * (30 - 6));
  EXPECT_EQ(eroded.area(2), (30 - 6) * (40 - 6));
  ASSERT_EQ(detections.size(), 2u);
  EXPECT_EQ(detections[0].roi_x, 23);
  EXPECT_EQ(detections[0].roi_width, 24);

  Labels dilated;
  d = core::SegmentationDegradation();
  d.dilate_px = 4;
  const auto grown = dilated.segment(d);
  EXPECT_GT(dilated.area(1), 30 * 30);
  EXPECT_LT(dilated.area(1), 38 * 38);  // the disk kernel rounds the corners
  ASSERT_EQ(grown.size(), 2u);
  EXPECT_EQ(grown[0].roi_x, 16);
  EXPECT_EQ(grown[0].roi_width, 38);
}

TEST(SimSegmentation, ShiftMovesTheCentroidByTheShift)
{
  Labels labels;
  const Eigen::Vector2d c1 = labels.centroid(1);
  const Eigen::Vector2d c2 = labels.centroid(2);
  core::SegmentationDegradation d;
  d.shift_u_px = 5;
  d.shift_v_px = -3;
  labels.segment(d);
  EXPECT_TRUE(labels.centroid(1).isApprox(c1 + Eigen::Vector2d(5, -3)));
  // Mask 2 runs off the right border (u up to 94 < 100) -- still whole: 30 x 40.
  EXPECT_TRUE(labels.centroid(2).isApprox(c2 + Eigen::Vector2d(5, -3)));
  EXPECT_EQ(labels.area(2), 30 * 40);
}

TEST(SimSegmentation, DropRemovesDetectionsWithTheGivenProbability)
{
  Labels all;
  core::SegmentationDegradation d;
  d.drop_probability = 1.0;
  EXPECT_TRUE(all.segment(d).empty());
  EXPECT_EQ(all.area(1) + all.area(2), 0);

  d.drop_probability = 0.5;
  int kept = 0;
  const int frames = 400;
  for (int f = 0; f < frames; ++f)
  {
    Labels labels;
    kept += static_cast<int>(labels.segment(d, 7, static_cast<std::uint64_t>(f)).size());
  }
  EXPECT_NEAR(kept / (2.0 * frames), 0.5, 0.06) << "seed 7";
  Labels a, b;
  EXPECT_EQ(a.segment(d, 3, 11).size(), b.segment(d, 3, 11).size());
  EXPECT_EQ(a.pixels, b.pixels) << "same seed and frame -> same segmentation";
}

TEST(SimSegmentation, FalsePositivesGetNewIdsAndCatalogClasses)
{
  core::SegmentationDegradation d;
  d.false_positives = 3;
  const core::Catalog catalog = testCatalog();
  for (std::uint64_t seed = 1; seed <= 20; ++seed)
  {
    Labels labels;
    const auto detections = labels.segment(d, seed, 2);
    std::set<std::uint16_t> extra;
    for (const core::Detection2D& det : detections)
    {
      if (det.id <= 2)
      {
        EXPECT_FLOAT_EQ(det.score, 1.0f);
        continue;
      }
      extra.insert(det.id);
      EXPECT_TRUE(catalog.contains(det.class_name)) << det.class_name;
      EXPECT_GE(det.score, 0.5f);
      EXPECT_LE(det.score, 0.9f);
      EXPECT_GT(labels.area(det.id), 0);
      EXPECT_GT(det.roi_width, 0);
    }
    EXPECT_EQ(extra.size(), 3u) << "seed " << seed;
    EXPECT_EQ(labels.area(1), 30 * 30) << "false positives paint background only";
    EXPECT_EQ(labels.area(2), 30 * 40);
  }
}

TEST(SimSegmentation, RejectsBadOptions)
{
  Labels labels;
  core::SegmentationDegradation d;
  d.erode_px = -1;
  try
  {
    labels.segment(d);
    FAIL() << "negative erosion accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), "segmentation.erode_px");
  }
  d = core::SegmentationDegradation();
  d.drop_probability = 2.0;
  EXPECT_THROW(labels.segment(d), core::ConfigError);
}
