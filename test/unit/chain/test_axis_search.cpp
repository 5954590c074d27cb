// AxisSearch: exact minimum-area rectangle (vs the paper's random axis search), face rectangles of
// synthetic faces, cut sides, bad input.
#include "substation_perception/chain/axis_search.h"
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/common/config_error.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>

#include <functional>
#include <random>

namespace sp = substation_perception::core;
using sp::testing::angleDeg;
using sp::testing::SynthBox;
using sp::testing::SynthFrame;

namespace
{
struct Fitted
{
  SynthFrame frame;
  sp::PlaneSegmentationResult planes;
  sp::FaceRectangle rect;
};

/// The dominant face's rectangle of a box (mask eroded by 2 px and decimated by `stride`, as in the chain;
/// AxisSearch reads the stride off the inliers).
/// A cabinet facing the camera 3.3 m ahead, and a post (unlabelled) 2 m ahead hiding its right-hand part.
SynthBox cabinetAhead()
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 3.3);
  return b;
}

SynthBox postInFront()
{
  SynthBox post;
  post.id = 0;
  post.dims = Eigen::Vector3d(0.5, 3.0, 0.1);
  post.t = Eigen::Vector3d(0.45, 0.0, 2.0);
  return post;
}

/// exact_stride: that stride whatever the mask's size (else it is the largest, as MaskCrop's adaptive stride).
/// edit: changes the rendered frame before the fit (a sensor's artefacts).
Fitted fit(const std::vector<SynthBox>& boxes, double noise = 0.0, std::uint64_t seed = 1, int stride = 2,
           bool exact_stride = false, const std::function<void(SynthFrame&)>& edit = nullptr)
{
  Fitted out;
  out.frame = sp::testing::render(boxes, {}, noise, seed);
  if (edit) edit(out.frame);
  sp::MaskCropConfig crop_config;
  crop_config.stride = stride;
  if (exact_stride) crop_config.stride_min_pixels = 0;
  const sp::MaskCropResult crop = sp::cropMask(out.frame.cloud(), out.frame.labelView(), 1, crop_config);
  EXPECT_TRUE(crop.ok()) << crop.message;
  out.planes = sp::segmentPlanes(out.frame.cloud(), crop.indices, sp::PlaneSegmentationConfig());
  EXPECT_TRUE(out.planes.ok()) << out.planes.message;
  if (out.planes.ok()) out.rect = sp::searchAxes(out.frame.cloud(), out.planes.faces[0], sp::AxisSearchConfig());
  return out;
}
}  // namespace

TEST(MinAreaRectangle, RecoversARotatedRectangle)
{
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(-0.6f, 0.6f), uy(-0.2f, 0.2f);
  const float angle = 0.4f;
  const Eigen::Rotation2Df r(angle);
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i < 2000; ++i) pts.push_back(r * Eigen::Vector2f(ux(rng), uy(rng)) + Eigen::Vector2f(1.0f, 2.0f));
  for (const float sx : {-0.6f, 0.6f})
    for (const float sy : {-0.2f, 0.2f}) pts.push_back(r * Eigen::Vector2f(sx, sy) + Eigen::Vector2f(1.0f, 2.0f));
  const sp::Rectangle2D rect = sp::minAreaRectangle(pts);
  EXPECT_NEAR(rect.extents.x(), 1.2, 1e-4);
  EXPECT_NEAR(rect.extents.y(), 0.4, 1e-4);
  EXPECT_NEAR(std::abs(rect.axis_u.dot(Eigen::Vector2d(std::cos(angle), std::sin(angle)))), 1.0, 1e-6);
  EXPECT_NEAR((rect.center - Eigen::Vector2d(1.0, 2.0)).norm(), 0.0, 1e-4);
}

TEST(MinAreaRectangle, ExactOptimumIsNeverLargerThanThePapersRandomSearch)
{
  // Many random point sets (blobs, thin strips, rotated rectangles, few points): the rotating-calipers
  // optimum must never lose to random axis sampling, however long that samples.
  const std::uint64_t base_seed = 20240611;
  int strictly_better = 0;
  for (int set = 0; set < 300; ++set)
  {
    const std::uint64_t seed = base_seed + set;
    SCOPED_TRACE("point set seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_int_distribution<int> count(3, 400);
    const int n = count(rng);
    const double sx = 0.05 + std::abs(u(rng)), sy = 0.01 + std::abs(u(rng)) * (set % 3 == 0 ? 0.05 : 1.0);
    const Eigen::Rotation2Dd r(3.14159 * u(rng));
    std::vector<Eigen::Vector2f> pts;
    for (int i = 0; i < n; ++i)
    {
      const Eigen::Vector2d p = set % 2 == 0 ? Eigen::Vector2d(sx * u(rng), sy * u(rng))
                                             : Eigen::Vector2d(sx * u(rng) * u(rng), sy * u(rng) * std::abs(u(rng)));
      pts.push_back((r * p).cast<float>());
    }
    const double exact = sp::minAreaRectangle(pts).area();
    const double random = sp::randomAxisSearch(pts, 200, seed).area();
    EXPECT_LE(exact, random * (1.0 + 1e-5) + 1e-12) << n << " points";
    strictly_better += exact < random * (1.0 - 1e-4) ? 1 : 0;
  }
  // With 200 random axis pairs the paper's search is usually close, but it rarely hits the optimum.
  EXPECT_GT(strictly_better, 200);
}

TEST(MinAreaRectangle, RandomSearchApproachesTheOptimumWithMoreIterations)
{
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector2f> pts;
  const Eigen::Rotation2Df r(0.3f);
  for (int i = 0; i < 500; ++i) pts.push_back(r * Eigen::Vector2f(0.8f * u(rng), 0.3f * u(rng)));
  const double exact = sp::minAreaRectangle(pts).area();
  const double few = sp::randomAxisSearch(pts, 5, 1).area(), many = sp::randomAxisSearch(pts, 5000, 1).area();
  EXPECT_LE(many, few);
  EXPECT_LE(exact, many * (1.0 + 1e-6));
  EXPECT_LT(many / exact - 1.0, 0.01);
}

TEST(AxisSearch, FrontalFaceGivesTheCatalogSidesAndConsistentKeyPoints)
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0);
  b.t = Eigen::Vector3d(0.05, -0.1, 3.3);
  const Fitted f = fit({b}, 0.0, 1, 1);
  const sp::FaceRectangle& r = f.rect;
  ASSERT_TRUE(r.ok()) << r.message;
  // Sides back to full size: the 2 px erosion and the half-pixel bias are added back (1 px = 4.9 mm here).
  EXPECT_NEAR(r.extents.x(), 2.0, 0.006);
  EXPECT_NEAR(r.extents.y(), 0.8, 0.006);
  EXPECT_LT(angleDeg(r.axis_u, b.R.col(2), true), 0.2);  // the long side is the 2 m height
  EXPECT_LT(angleDeg(r.normal, -b.R.col(1)), 0.1);
  EXPECT_NEAR(r.axis_u.dot(r.axis_v), 0.0, 1e-9);
  EXPECT_NEAR((r.axis_u.cross(r.axis_v) - r.normal).norm(), 0.0, 1e-9);
  const Eigen::Vector3d face_centre = b.t - 0.5 * b.dims.y() * b.R.col(1);
  EXPECT_LT((r.center - face_centre).norm(), 0.003);
  EXPECT_LT((r.key_points[4] - r.center).norm(), 1e-12);
  EXPECT_NEAR((r.key_points[0] - r.key_points[1]).norm(), r.extents.x(), 1e-9);
  EXPECT_NEAR((r.key_points[2] - r.key_points[3]).norm(), r.extents.y(), 1e-9);
  EXPECT_NEAR((r.corners[0] - r.corners[2]).norm(), r.extents.norm(), 1e-9);
  // Counter-clockwise seen from the camera side of the normal.
  EXPECT_GT((r.corners[1] - r.corners[0]).cross(r.corners[2] - r.corners[1]).dot(r.normal), 0.0);
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(r.side_cut[k]) << "side " << k;
  for (int k = 0; k < 4; ++k) EXPECT_GT(r.side_support[k], 50) << "side " << k;
  // Fill: the inliers of the eroded mask over the full-size rectangle (a 2 px margin is missing).
  EXPECT_GT(r.fill_ratio, 0.94);
  EXPECT_LT(r.fill_ratio, 1.01);
  EXPECT_NEAR(r.fx, 615.0, 1e-3);
  EXPECT_NEAR(r.fy, 615.0, 1e-3);
  EXPECT_GE(r.hull.size(), 4u);
  EXPECT_EQ(r.n_inliers, static_cast<int>(f.planes.faces[0].inliers.size()));
}

TEST(AxisSearch, DecimatedSegmentKeepsTheSidesWithinAPixel)
{
  // Stride 2 (the chain's default): the outermost kept pixel lies 0-2 px inside an edge; its mean is added
  // back, so each side is off by at most about a pixel for a given edge-to-grid phase.
  for (const double shift : {0.0, 0.0021, 0.0043})
  {
    SynthBox b;
    b.R = sp::testing::uprightFacing(0.0);
    b.t = Eigen::Vector3d(0.05 + shift, -0.1 + shift, 3.3);
    const Fitted f = fit({b}, 0.0, 1, 2);
    ASSERT_TRUE(f.rect.ok());
    EXPECT_NEAR(f.rect.extents.x(), 2.0, 0.011) << "shift " << shift;
    EXPECT_NEAR(f.rect.extents.y(), 0.8, 0.011) << "shift " << shift;
    EXPECT_GT(f.rect.fill_ratio, 0.9);  // each kept inlier stands for 4 pixels
    EXPECT_LT(f.rect.fill_ratio, 1.05);
  }
}

TEST(AxisSearch, NoisySlantedFaceKeepsItsOrientation)
{
  for (const std::uint64_t seed : {21u, 22u, 23u})
  {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    SynthBox b;
    b.R = sp::testing::uprightFacing(25.0, 8.0) * sp::testing::rot(Eigen::Vector3d::UnitY(), 4.0);
    b.t = Eigen::Vector3d(0.0, 0.0, 3.0);
    const Fitted f = fit({b}, 0.0026, seed);
    ASSERT_TRUE(f.rect.ok());
    EXPECT_LT(angleDeg(f.rect.axis_u, b.R.col(2), true), 0.5);
    EXPECT_NEAR(f.rect.extents.x(), 2.0, 0.02);
    EXPECT_NEAR(f.rect.extents.y(), 0.8, 0.02);
  }
}

TEST(AxisSearch, SideOnTheImageBorderIsCut)
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0);
  b.t = Eigen::Vector3d(-1.5, 0.0, 3.3);  // the left 0.34 m are outside the image
  const Fitted f = fit({b});
  ASSERT_TRUE(f.rect.ok());
  // axis_u is vertical; the cut side is the one whose outward direction points to camera -x.
  const Eigen::Vector3d out[4] = {f.rect.axis_u, -f.rect.axis_u, f.rect.axis_v, -f.rect.axis_v};
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_EQ(f.rect.side_cut[k], out[k].x() < -0.9) << "side " << k;
    // 1.5 m left of the axis the camera sees the box's right-hand face at a slant: a fold on that side.
    const sp::Bound expected =
        out[k].x() < -0.9 ? sp::Bound::kBorder : (out[k].x() > 0.9 ? sp::Bound::kFold : sp::Bound::kEdge);
    EXPECT_EQ(f.rect.side_bound[k], expected) << "side " << k << ": " << sp::toString(f.rect.side_bound[k]);
  }
  EXPECT_LT(f.rect.extents.y(), 0.7);
}

TEST(AxisSearch, OccludedSideIsCut)
{
  // A post in front of the right part of the face hides it: the visible rectangle ends at the post.
  const SynthBox b = cabinetAhead();
  SynthBox post = postInFront();
  // Every stride MaskCrop picks (1-8), the post's edge at every phase to the stride grid (steps of ~1.3 px): the
  // outermost kept pixel lies up to stride - 1 pixels short of the mask's edge, and the probe must still reach past
  // it onto the post (at stride 4 it did not).
  for (const int stride : {1, 2, 4, 8})
  {
    for (int phase = 0; phase < 6; ++phase)
    {
      post.t.x() = 0.45 + 0.005 * phase;
      const Fitted f = fit({b, post}, 0.0, 1, stride, true);
      ASSERT_TRUE(f.rect.ok());
      const Eigen::Vector3d out[4] = {f.rect.axis_u, -f.rect.axis_u, f.rect.axis_v, -f.rect.axis_v};
      for (int k = 0; k < 4; ++k)
      {
        EXPECT_EQ(f.rect.side_cut[k], out[k].x() > 0.9) << "stride " << stride << ", phase " << phase << ", side " << k;
        EXPECT_EQ(f.rect.side_bound[k], out[k].x() > 0.9 ? sp::Bound::kOccluded : sp::Bound::kEdge)
            << "stride " << stride << ", phase " << phase << ", side " << k << ": "
            << sp::toString(f.rect.side_bound[k]);
      }
    }
  }
}

TEST(AxisSearch, OccludedSideIsFoundAcrossABandWithoutDepth)
{
  // A depth camera leaves the pixels along an occluder's edge without depth (the stereo shadow, mixed pixels): here
  // the last 3 pixels of the face before the post. The probe steps over them to the post.
  const SynthBox b = cabinetAhead();
  const SynthBox post = postInFront();
  const auto shadow = [](SynthFrame& f)
  {
    for (int v = 0; v < f.camera.height; ++v)
      for (int u = 3; u + 1 < f.camera.width; ++u)
        if (f.labels[f.index(u, v)] == 1 && f.labels[f.index(u + 1, v)] == 0 &&
            f.points[4 * f.index(u + 1, v) + 2] < f.points[4 * f.index(u, v) + 2] - 0.3f)
          for (int k = 0; k < 3; ++k)
          {
            f.setInvalid(u - k, v);
            f.setLabel(u - k, v, 0);
          }
  };
  for (const int stride : {1, 4})
  {
    const Fitted f = fit({b, post}, 0.0, 1, stride, true, shadow);
    ASSERT_TRUE(f.rect.ok());
    const Eigen::Vector3d out[4] = {f.rect.axis_u, -f.rect.axis_u, f.rect.axis_v, -f.rect.axis_v};
    for (int k = 0; k < 4; ++k)
      EXPECT_EQ(f.rect.side_bound[k], out[k].x() > 0.9 ? sp::Bound::kOccluded : sp::Bound::kEdge)
          << "stride " << stride << ", side " << k << ": " << sp::toString(f.rect.side_bound[k]);
  }
}

TEST(AxisSearch, SideOntoTheBoxsOtherFaceIsAFold)
{
  // Seen on its corner: the dominant face's side towards the second face is a fold, the others true edges.
  SynthBox b;
  b.R = sp::testing::uprightFacing(35.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 3.3);
  const Fitted f = fit({b});
  ASSERT_TRUE(f.rect.ok());
  ASSERT_GE(f.planes.faces.size(), 2u);
  const Eigen::Vector3d towards = (f.planes.faces[1].centroid - f.rect.center).normalized();
  const Eigen::Vector3d out[4] = {f.rect.axis_u, -f.rect.axis_u, f.rect.axis_v, -f.rect.axis_v};
  int k_fold = 0;
  for (int k = 1; k < 4; ++k)
    if (out[k].dot(towards) > out[k_fold].dot(towards)) k_fold = k;
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(f.rect.side_bound[k], k == k_fold ? sp::Bound::kFold : sp::Bound::kEdge)
        << "side " << k << ": " << sp::toString(f.rect.side_bound[k]);
}

TEST(AxisSearch, DegenerateFacesGiveAStatus)
{
  const SynthFrame frame = sp::testing::render({SynthBox()});
  sp::PlaneFace face;
  face.normal = Eigen::Vector3d(0, 0, -1);
  EXPECT_EQ(sp::searchAxes(frame.cloud(), face, sp::AxisSearchConfig()).status, sp::FitStatus::kDegenerate);
  face.inliers = {frame.index(320, 240), frame.index(321, 240), frame.index(322, 240), frame.index(323, 240)};
  EXPECT_EQ(sp::searchAxes(frame.cloud(), face, sp::AxisSearchConfig()).status, sp::FitStatus::kDegenerate);
  sp::CloudView bad = frame.cloud();
  bad.data = nullptr;
  EXPECT_EQ(sp::searchAxes(bad, face, sp::AxisSearchConfig()).status, sp::FitStatus::kInvalidInput);
}

TEST(AxisSearch, InvalidConfigThrowsConfigError)
{
  const SynthFrame frame = sp::testing::render({SynthBox()});
  sp::AxisSearchConfig config;
  EXPECT_TRUE(config.validate().empty());
  config.cut_fraction = 0.0;
  EXPECT_THROW(sp::searchAxes(frame.cloud(), sp::PlaneFace(), config), sp::ConfigError);
}
