// PlaneSegmentation: own RANSAC + robust refit, up to three orthogonal faces, bad input.
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/common/config_error.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace sp = substation_perception::core;
using sp::testing::angleDeg;
using sp::testing::SynthBox;
using sp::testing::SynthFrame;
using sp::testing::SynthPlane;

namespace
{
constexpr double kD435 = 0.0026;  // depth sigma at 1 m (grows with z^2)

std::vector<int> segment(const SynthFrame& f, std::uint16_t id)
{
  const sp::MaskCropResult r = sp::cropMask(f.cloud(), f.labelView(), id, sp::MaskCropConfig());
  EXPECT_TRUE(r.ok()) << r.message;
  return r.indices;
}

/// Angle (deg) of a normal from the nearest of a box's axes, either sign.
double offBoxAxes(const Eigen::Vector3d& normal, const SynthBox& b)
{
  double best = 180.0;
  for (int k = 0; k < 3; ++k) best = std::min(best, angleDeg(normal, b.R.col(k), true));
  return best;
}
}  // namespace

TEST(PlaneSegmentation, ThresholdGrowsWithRangeSquared)
{
  sp::PlaneSegmentationConfig c;
  EXPECT_DOUBLE_EQ(c.threshold(0.5), c.distance_threshold);
  EXPECT_DOUBLE_EQ(c.threshold(1.0), c.distance_threshold);
  EXPECT_NEAR(c.threshold(2.0), 4.0 * c.distance_threshold, 1e-12);
  c.threshold_grows_with_range = false;
  EXPECT_DOUBLE_EQ(c.threshold(3.0), c.distance_threshold);
}

/// The pixels of a box's -y face (from the noise-free render: a selection by the noisy points would cut the noise
/// where it reaches past the face's sides, and tilt the fit).
std::vector<int> frontFacePixels(const SynthBox& b)
{
  const SynthFrame clean = sp::testing::render({b});
  std::vector<int> out;
  for (int i = 0; i < clean.camera.width * clean.camera.height; ++i)
  {
    if (clean.labels[i] != b.id) continue;
    const Eigen::Vector3d p(clean.points[4 * i], clean.points[4 * i + 1], clean.points[4 * i + 2]);
    if (std::abs((b.R.transpose() * (p - b.t)).y() + 0.5 * b.dims.y()) < 1e-4) out.push_back(i);
  }
  return out;
}

TEST(PlaneSegmentation, FitsANoisyFaceWithTheNormalTowardsTheCamera)
{
  for (const std::uint64_t seed : {1u, 2u, 3u})
  {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    SynthBox b;
    b.R = sp::testing::uprightFacing(20.0, 10.0);
    b.t = Eigen::Vector3d(0.1, 0.0, 2.5);
    const SynthFrame f = sp::testing::render({b}, {}, kD435, seed);
    // Only the front face: a mask of the pixels whose points lie on it.
    const Eigen::Vector3d n_true = -b.R.col(1);  // the -y face looks at the camera
    const sp::PlaneSegmentationConfig config;
    sp::PlaneSegmentationConfig one = config;
    one.max_planes = 1;
    const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), frontFacePixels(b), one);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(r.faces.size(), 1u);
    const sp::PlaneFace& face = r.faces[0];
    EXPECT_LT(angleDeg(face.normal, n_true), 0.2);
    EXPECT_GT(face.offset, 0.0);  // camera on the positive side
    EXPECT_LT(face.normal.dot(face.centroid), 0.0);
    EXPECT_NEAR(face.distance(face.centroid), 0.0, 1e-6);
    const double sigma = kD435 * 2.4 * 2.4;
    EXPECT_LT(face.rms, 1.2 * sigma);
    EXPECT_GT(face.inlier_ratio, 0.5);
    EXPECT_TRUE(std::is_sorted(face.inliers.begin(), face.inliers.end()));
  }
}

TEST(PlaneSegmentation, FarFaceAtASlantKeepsItsNormalUnderDepthNoise)
{
  // At 5 m a D435's depth noise (6.5 cm) is a fifth of the face's spread: orthogonal regression, which takes the
  // noise to be equal in every direction, turns the normal by ~1.5 deg towards the view ray's side; the refit with
  // the noise along the ray does not (every point of the face, so that only the bias is left).
  double along_ray = 0.0, isotropic = 0.0;
  const int n = 5;
  for (int seed = 1; seed <= n; ++seed)
  {
    SynthBox b;
    b.R = sp::testing::uprightFacing(20.0, 10.0);
    b.t = Eigen::Vector3d(0.1, 0.0, 5.0);
    const SynthFrame f = sp::testing::render({b}, {}, kD435, static_cast<std::uint64_t>(seed));
    for (const bool ray : {true, false})
    {
      sp::PlaneSegmentationConfig c;
      c.max_planes = 1;
      c.refit_sample_size = 0;
      c.noise_along_ray = ray;
      c.final_inverse_depth_refit = false;  // the search's refit alone (the last refit is the next test's)
      const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), frontFacePixels(b), c);
      ASSERT_TRUE(r.ok()) << r.message;
      (ray ? along_ray : isotropic) += angleDeg(r.faces[0].normal, -b.R.col(1)) / n;
    }
  }
  std::printf("normal error at 5 m, 20 deg slant (mean of %d seeds): along the ray %.2f deg, isotropic %.2f deg\n", n,
              along_ray, isotropic);
  EXPECT_LT(along_ray, 0.3);
  EXPECT_GT(isotropic, 1.0) << "the bias the ray model removes";
}

TEST(PlaneSegmentation, CornerViewGivesThreeOrthogonalDisjointFaces)
{
  // A 0.4 x 0.3 x 0.5 box seen from above on its corner: front, side and top faces.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.4, 0.3, 0.5);
  b.R = sp::testing::uprightFacing(40.0, 30.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 1.6);
  const SynthFrame f = sp::testing::render({b}, {}, kD435, 7);
  const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), segment(f, 1), sp::PlaneSegmentationConfig());
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.faces.size(), 3u);
  std::set<int> all;
  std::size_t total = 0;
  for (std::size_t i = 0; i < r.faces.size(); ++i)
  {
    for (std::size_t j = i + 1; j < r.faces.size(); ++j)
      EXPECT_NEAR(angleDeg(r.faces[i].normal, r.faces[j].normal), 90.0, 2.0);
    // Each normal is one of the box's axes, signed towards the camera.
    const double best = offBoxAxes(r.faces[i].normal, b);
    EXPECT_LT(best, 1.0) << "face " << i;
    EXPECT_LT(r.faces[i].normal.dot(r.faces[i].centroid), 0.0);
    all.insert(r.faces[i].inliers.begin(), r.faces[i].inliers.end());
    total += r.faces[i].inliers.size();
  }
  EXPECT_EQ(all.size(), total) << "a point belongs to at most one face";
  EXPECT_GE(r.faces[0].inliers.size(), r.faces[1].inliers.size());
}

TEST(PlaneSegmentation, SmallBoxAtAnAngleIsNotTiltedByItsNeighbourFace)
{
  // The accuracy note of ARCHITECTURE.md: a wide band takes strips of the neighbouring face and tilts the
  // fit. With the tight z^2 band, the robust refit and the reassignment, the dominant face stays true.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.16, 0.07, 0.21);
  b.R = sp::testing::uprightFacing(35.0, 25.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 0.8);
  for (const std::uint64_t seed : {11u, 12u, 13u, 14u})
  {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const SynthFrame f = sp::testing::render({b}, {}, kD435, seed);
    const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), segment(f, 1), sp::PlaneSegmentationConfig());
    ASSERT_TRUE(r.ok());
    ASSERT_GE(r.faces.size(), 2u);
    const double best = offBoxAxes(r.faces[0].normal, b);
    EXPECT_LT(best, 1.0);
  }
}

TEST(PlaneSegmentation, FloorUnderTheBoxIsNotTakenAsAFace)
{
  // A cabinet standing on a floor, seen from above; its mask spills onto the floor in front of it.
  SynthBox b;
  b.R = sp::testing::uprightFacing(0.0, 20.0);
  b.t = Eigen::Vector3d(0.0, 0.3, 3.0);
  const Eigen::Vector3d up = b.R.col(2);
  const Eigen::Vector3d bottom = b.t - 0.5 * b.dims.z() * up;
  SynthPlane floor{up, -up.dot(bottom), 0};
  SynthFrame f = sp::testing::render({b}, {floor}, 0.0, 1);
  const std::vector<sp::LabelRegion> regions = sp::labelRegions(f.labelView(), 1);
  // Spill: 40 rows of floor below the cabinet's bottom edge get its label.
  for (int v = regions[1].y1; v < std::min(f.camera.height, regions[1].y1 + 40); ++v)
    for (int u = regions[1].x0; u <= regions[1].x1; ++u) f.setLabel(u, v, 1);
  sp::MaskCropConfig crop_config;
  crop_config.depth_gating = false;  // the floor is in depth contact with the box: no gap to gate on
  const sp::MaskCropResult crop = sp::cropMask(f.cloud(), f.labelView(), 1, crop_config);
  ASSERT_TRUE(crop.ok());
  const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), crop.indices, sp::PlaneSegmentationConfig());
  ASSERT_TRUE(r.ok());
  EXPECT_LT(angleDeg(r.faces[0].normal, -b.R.col(1)), 0.5);
  for (std::size_t i = 1; i < r.faces.size(); ++i)
    EXPECT_GT(angleDeg(r.faces[i].normal, up), 5.0) << "face " << i << " is the floor";
}

TEST(PlaneSegmentation, IsDeterministicForASeed)
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(30.0, 15.0);
  const SynthFrame f = sp::testing::render({b}, {}, kD435, 5);
  const std::vector<int> idx = segment(f, 1);
  sp::PlaneSegmentationConfig config;
  const sp::PlaneSegmentationResult a = sp::segmentPlanes(f.cloud(), idx, config);
  const sp::PlaneSegmentationResult c = sp::segmentPlanes(f.cloud(), idx, config);
  ASSERT_EQ(a.faces.size(), c.faces.size());
  for (std::size_t i = 0; i < a.faces.size(); ++i)
  {
    EXPECT_EQ(a.faces[i].inliers, c.faces[i].inliers);
    EXPECT_EQ(a.faces[i].normal, c.faces[i].normal);
  }
  config.seed = 99;
  const sp::PlaneSegmentationResult d = sp::segmentPlanes(f.cloud(), idx, config);
  ASSERT_TRUE(d.ok());
  EXPECT_LT(angleDeg(a.faces[0].normal, d.faces[0].normal), 0.2);
}

TEST(PlaneSegmentation, RefitOnAllPointsAgreesWithTheSubsample)
{
  SynthBox b;
  b.R = sp::testing::uprightFacing(10.0, 5.0);
  b.t = Eigen::Vector3d(0.0, 0.0, 2.0);
  const SynthFrame f = sp::testing::render({b}, {}, kD435, 9);
  const std::vector<int> idx = segment(f, 1);
  sp::PlaneSegmentationConfig config;
  config.max_planes = 1;
  const sp::PlaneSegmentationResult sub = sp::segmentPlanes(f.cloud(), idx, config);
  config.refit_sample_size = 0;
  const sp::PlaneSegmentationResult all = sp::segmentPlanes(f.cloud(), idx, config);
  ASSERT_TRUE(sub.ok() && all.ok());
  EXPECT_LT(angleDeg(sub.faces[0].normal, all.faces[0].normal), 0.15);
  EXPECT_LT(angleDeg(sub.faces[0].normal, -b.R.col(1)), 0.15);
  EXPECT_LT(angleDeg(all.faces[0].normal, -b.R.col(1)), 0.15);
}

TEST(PlaneSegmentation, BadInputGivesAStatus)
{
  SynthBox b;
  const SynthFrame f = sp::testing::render({b});
  const sp::PlaneSegmentationConfig config;
  EXPECT_EQ(sp::segmentPlanes(f.cloud(), {}, config).status, sp::FitStatus::kTooFewPoints);
  // Indices of background pixels (NaN points) only.
  std::vector<int> nan_indices;
  for (int i = 0; i < 200; ++i) nan_indices.push_back(i);
  EXPECT_EQ(sp::segmentPlanes(f.cloud(), nan_indices, config).status, sp::FitStatus::kAllInvalid);
  // Out-of-range indices are ignored, not read.
  std::vector<int> idx = segment(f, 1);
  idx.push_back(-5);
  idx.push_back(f.camera.width * f.camera.height + 10);
  EXPECT_TRUE(sp::segmentPlanes(f.cloud(), idx, config).ok());
  sp::CloudView unorganized = f.cloud();
  unorganized.height = 1;
  EXPECT_EQ(sp::segmentPlanes(unorganized, idx, config).status, sp::FitStatus::kInvalidInput);
  // Collinear points: no plane.
  std::vector<int> line;
  for (int u = 0; u < f.camera.width; ++u)
    if (f.labels[f.index(u, 240)] == 1) line.push_back(f.index(u, 240));
  EXPECT_EQ(sp::segmentPlanes(f.cloud(), line, config).status, sp::FitStatus::kNoPlane);
}

TEST(PlaneSegmentation, InvalidConfigThrowsConfigError)
{
  const SynthFrame f = sp::testing::render({SynthBox()});
  sp::PlaneSegmentationConfig config;
  EXPECT_TRUE(config.validate().empty());
  config.max_planes = 4;
  EXPECT_THROW(sp::segmentPlanes(f.cloud(), {1, 2, 3}, config), sp::ConfigError);
  config = sp::PlaneSegmentationConfig();
  config.distance_threshold = 0.0;
  EXPECT_FALSE(config.validate().empty());
  config = sp::PlaneSegmentationConfig();
  config.probability = 1.0;
  EXPECT_FALSE(config.validate().empty());
}

TEST(PlaneSegmentation, InvalidPointsAndOutOfRangeIndicesDoNotChangeTheResult)
{
  // The gather has a fast path (all indices in range, all points valid) and two slower ones (invalid
  // points compacted; out-of-range indices tested one by one): all three must fit the same points alike.
  SynthBox b;
  const SynthFrame f = sp::testing::render({b});
  const sp::PlaneSegmentationConfig config;
  const std::vector<int> clean = segment(f, 1);
  ASSERT_GT(clean.size(), 1000u);
  std::vector<int> with_nan;  // background pixels 0..99 (NaN points) first: still ascending
  for (int i = 0; i < 100; ++i)
  {
    ASSERT_FALSE(std::isfinite(f.points[4 * i + 2])) << "pixel " << i << " is not background";
    with_nan.push_back(i);
  }
  with_nan.insert(with_nan.end(), clean.begin(), clean.end());
  std::vector<int> out_of_range = clean;
  out_of_range.insert(out_of_range.begin() + static_cast<long>(clean.size() / 2), -5);
  out_of_range.push_back(f.camera.width * f.camera.height + 10);
  const sp::PlaneSegmentationResult a = sp::segmentPlanes(f.cloud(), clean, config);
  ASSERT_TRUE(a.ok()) << a.message;
  for (const std::vector<int>* idx : {&with_nan, &out_of_range})
  {
    const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), *idx, config);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.n_points, a.n_points);
    ASSERT_EQ(r.faces.size(), a.faces.size());
    for (std::size_t k = 0; k < a.faces.size(); ++k)
    {
      EXPECT_EQ(r.faces[k].inliers, a.faces[k].inliers);
      EXPECT_EQ(r.faces[k].normal, a.faces[k].normal);
      EXPECT_EQ(r.faces[k].offset, a.faces[k].offset);
    }
  }
  // Unsorted input: the same points in reverse order still give ascending inliers of the same face.
  std::vector<int> reversed(clean.rbegin(), clean.rend());
  const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), reversed, config);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(std::is_sorted(r.faces[0].inliers.begin(), r.faces[0].inliers.end()));
  EXPECT_LT(angleDeg(r.faces[0].normal, a.faces[0].normal), 0.5);
}

TEST(PlaneSegmentation, SmallFarFaceGetsItsNormalFromInverseDepth)
{
  // A white box's front (0.32 x 0.22 m) at 5 m, 30 deg to the camera: its depth noise (6.5 cm) is as large as the
  // face. Orthogonal regression, which the search uses for a face so small, turns it towards the camera by
  // degrees; the last refit, 1/z regressed on the pixel's ray over the points the face owns, is the
  // maximum-likelihood plane. (Every pixel of the front alone: this is the estimator; which pixels a face owns
  // is the search's.) Its ~900 pixels bound the normal's error at ~2 deg (one sigma, both axes).
  const int n = 10;
  double with = 0.0, without = 0.0;
  int with_within_2 = 0, without_within_2 = 0;
  for (int seed = 1; seed <= n; ++seed)
  {
    SynthBox b;
    b.dims = Eigen::Vector3d(0.32, 0.26, 0.22);
    b.R = sp::testing::uprightFacing(30.0, 5.0);
    b.t = Eigen::Vector3d(0.2, 0.1, 5.0);
    const SynthFrame f = sp::testing::render({b}, {}, kD435, static_cast<std::uint64_t>(100 + seed));
    for (const bool final_refit : {true, false})
    {
      sp::PlaneSegmentationConfig c;
      c.max_planes = 1;
      c.final_inverse_depth_refit = final_refit;
      const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), frontFacePixels(b), c);
      ASSERT_TRUE(r.ok()) << r.message;
      const double e = angleDeg(r.faces[0].normal, -b.R.col(1));
      (final_refit ? with : without) += e / n;
      (final_refit ? with_within_2 : without_within_2) += e <= 2.0 ? 1 : 0;
    }
  }
  std::printf(
      "small face at 5 m: normal error, mean of %d seeds: inverse-depth refit %.2f deg (%d within 2 deg), "
      "without %.2f deg (%d)\n",
      n, with, with_within_2, without, without_within_2);
  EXPECT_LT(with, 2.5);
  EXPECT_GE(with_within_2, 4);
  EXPECT_GT(without, 3.0 * with) << "the bias the last refit removes";
}

namespace
{
/// The box axis (0-2) of the face a noise-free hit at camera point p lies on.
int trueFaceAxis(const SynthBox& b, const Eigen::Vector3d& p)
{
  const Eigen::Vector3d q = b.R.transpose() * (p - b.t);
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(std::abs(q[k]) - 0.5 * b.dims[k]) < std::abs(std::abs(q[best]) - 0.5 * b.dims[best])) best = k;
  return best;
}
}  // namespace

TEST(PlaneSegmentation, SmallFarBoxOnItsCornerSplitsItsFacesAtTheFold)
{
  // A white box (0.32 x 0.26 x 0.22 m) at 4 m seen on its vertical edge: its depth noise (4 cm, an 8 cm band) is
  // as deep as the box, so near the fold a point fits both faces within the noise. The face a ray sees is the
  // plane it meets last; split by the smaller residual instead, each face kept a strip of its neighbour.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.32, 0.26, 0.22);
  b.R = sp::testing::uprightFacing(40.0, 3.0);
  b.t = Eigen::Vector3d(0.1, 0.0, 4.0);
  const SynthFrame exact = sp::testing::render({b});
  int frames = 0;
  double worst_own = 1.0, mean_own = 0.0;
  for (const std::uint64_t seed : {21u, 22u, 23u, 24u, 25u, 26u, 27u, 28u})
  {
    const SynthFrame f = sp::testing::render({b}, {}, kD435, seed);
    const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), segment(f, 1), sp::PlaneSegmentationConfig());
    ASSERT_TRUE(r.ok()) << r.message;
    if (r.faces.size() < 2) continue;  // one plane for both: the share below does not apply
    ++frames;
    for (std::size_t j = 0; j < 2; ++j)
    {
      int axis = 0;
      for (int k = 1; k < 3; ++k)
        if (std::abs(r.faces[j].normal.dot(b.R.col(k))) > std::abs(r.faces[j].normal.dot(b.R.col(axis)))) axis = k;
      int own = 0;
      for (const int i : r.faces[j].inliers)
      {
        const float* p = &exact.points[4 * static_cast<std::size_t>(i)];
        own += trueFaceAxis(b, Eigen::Vector3d(p[0], p[1], p[2])) == axis ? 1 : 0;
      }
      const double share = static_cast<double>(own) / r.faces[j].inliers.size();
      worst_own = std::min(worst_own, share);
      mean_own += share;
    }
  }
  ASSERT_GE(frames, 6) << "the two faces are found in most frames";
  mean_own /= 2 * frames;
  std::printf("small box on its corner at 4 m: a face's inliers on that face, mean %.3f, worst %.3f (%d frames)\n",
              mean_own, worst_own, frames);
  EXPECT_GE(mean_own, 0.94);
  EXPECT_GE(worst_own, 0.85);
}

TEST(PlaneSegmentation, FarFaceNoiseMakesNoSecondFace)
{
  // A junction box's front (0.4 x 0.5 m) nearly head-on at 5.5 m, its sides edge-on: one face. Its band is 15 cm,
  // and the few per cent of its points outside it fit a plane crossing the face; the rays see such a plane on one
  // side of the crossing only, a true second face wherever it has points.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.4, 0.2, 0.5);
  b.R = sp::testing::uprightFacing(4.0, 2.0);
  b.t = Eigen::Vector3d(0.0, 0.2, 5.5);
  int spurious = 0;
  const int n = 16;
  for (int seed = 1; seed <= n; ++seed)
  {
    const SynthFrame f = sp::testing::render({b}, {}, kD435, static_cast<std::uint64_t>(300 + seed));
    const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), segment(f, 1), sp::PlaneSegmentationConfig());
    ASSERT_TRUE(r.ok()) << r.message;
    spurious += r.faces.size() > 1 ? 1 : 0;
  }
  std::printf("far head-on face: a second face in %d of %d frames\n", spurious, n);
  EXPECT_EQ(spurious, 0);
}

TEST(PlaneSegmentation, SmallFarBoxOnItsCornerAndTopIsFittedAsItsSurfaceGivenUp)
{
  // A white box at 4.5 m seen on its corner from 20 deg above: three faces inside one 10 cm band, which the greedy
  // search takes as one plane across them. With up (upright boxes) the visible surface is fitted as one model: two
  // vertical faces at right angles and the top, each ray's depth the farthest of their planes.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.32, 0.26, 0.22);
  b.R = sp::testing::uprightFacing(40.0, 20.0);
  b.t = Eigen::Vector3d(0.0, 0.3, 4.5);
  const int n = 8;
  int with_ok = 0, without_ok = 0;
  for (int seed = 1; seed <= n; ++seed)
  {
    const SynthFrame f = sp::testing::render({b}, {}, kD435, static_cast<std::uint64_t>(500 + seed));
    for (const bool with_up : {true, false})
    {
      sp::PlaneSegmentationConfig c;
      if (with_up) c.up = b.R.col(2);
      const sp::PlaneSegmentationResult r = sp::segmentPlanes(f.cloud(), segment(f, 1), c);
      ASSERT_TRUE(r.ok()) << r.message;
      // Right: the dominant face's normal within 3 deg of one of the box's axes.
      const double best = offBoxAxes(r.faces[0].normal, b);
      (with_up ? with_ok : without_ok) += best <= 3.0 ? 1 : 0;
    }
  }
  std::printf(
      "small box on its corner and top at 4.5 m: dominant face within 3 deg of a box axis in %d of %d frames "
      "given up, %d without\n",
      with_ok, n, without_ok);
  EXPECT_GE(with_ok, n - 1);
  EXPECT_LE(without_ok, n / 2) << "the case the surface fit is for";
}

TEST(PlaneSegmentation, UpMustBeADirection)
{
  sp::PlaneSegmentationConfig c;
  c.up = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_NE(c.validate().find("up"), std::string::npos);
  c.up = Eigen::Vector3d(0.0, -1.0, 0.0);
  EXPECT_EQ(c.validate(), "");
}

TEST(PlaneSegmentation, BoxOnItsEdgeInsideOneBandIsFittedAsItsSurfaceGivenUp)
{
  // The bay's wall-mounted junction box (0.4 x 0.2 x 0.5 m) on its vertical edge at 4.3 m, nearly level: in some
  // frames its two faces fit one plane inside the 9 cm band, large enough to be resolved. The points bend across that
  // plane (foldAcross), which sends it to the surface fit too. Where the search alone finds two faces, the same.
  SynthBox b;
  b.dims = Eigen::Vector3d(0.4, 0.2, 0.5);
  b.R = sp::testing::uprightFacing(45.0, 3.0);
  b.t = Eigen::Vector3d(0.2, 0.0, 4.3);
  int one_plane = 0, fixed = 0;
  for (int seed = 1; seed <= 12; ++seed)
  {
    const SynthFrame f = sp::testing::render({b}, {}, kD435, static_cast<std::uint64_t>(700 + seed));
    sp::PlaneSegmentationConfig c;
    const sp::PlaneSegmentationResult without = sp::segmentPlanes(f.cloud(), segment(f, 1), c);
    c.up = b.R.col(2);
    const sp::PlaneSegmentationResult with = sp::segmentPlanes(f.cloud(), segment(f, 1), c);
    ASSERT_TRUE(without.ok() && with.ok());
    if (without.faces.size() != 1) continue;
    ++one_plane;
    const double best = offBoxAxes(with.faces[0].normal, b);
    fixed += with.faces.size() >= 2 && best <= 1.5 ? 1 : 0;
  }
  std::printf(
      "box on its edge at 4.3 m: one plane across both faces in %d of 12 frames; given up, both faces and the "
      "dominant within 1.5 deg in %d of them\n",
      one_plane, fixed);
  ASSERT_GE(one_plane, 2) << "the case this is about";
  EXPECT_EQ(fixed, one_plane);
}
