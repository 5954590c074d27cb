// CuboidPose: face identification, umeyama pose, canonical frame, partial faces, corner views,
// unknown classes, covariance, bad input. Rectangles are built from known box poses.
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/chain/cuboid_tracks.h"
#include "substation_perception/common/config_error.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include <algorithm>
#include <random>

namespace sp = substation_perception::core;
using sp::testing::angleDeg;

namespace
{
const Eigen::Vector3d kCabinet(0.8, 0.6, 2.0);

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, const Eigen::Vector3d& dims)
{
  double best = 180.0;
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(dims, 1e-9))
    best = std::min(best, Eigen::AngleAxisd(Eigen::Matrix3d(b.transpose() * a * s)).angle() * 180.0 / M_PI);
  return best;
}

/// The rectangle of face (axis k, sign s) of a box at T_cam_box = [R | t], as AxisSearch would report a
/// whole, noise-free face.
sp::FaceRectangle faceOf(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector3d& dims, int k, int s)
{
  sp::FaceRectangle r;
  r.normal = s * R.col(k);
  r.center = t + 0.5 * dims[k] * r.normal;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const bool i_longer = dims[i] >= dims[j];
  r.axis_u = R.col(i_longer ? i : j);
  r.axis_v = r.normal.cross(r.axis_u);
  r.extents = Eigen::Vector2d(std::max(dims[i], dims[j]), std::min(dims[i], dims[j]));
  const Eigen::Vector3d hu = 0.5 * r.extents.x() * r.axis_u, hv = 0.5 * r.extents.y() * r.axis_v;
  r.key_points = {{r.center + hu, r.center - hu, r.center + hv, r.center - hv, r.center}};
  r.corners = {{r.center + hu + hv, r.center - hu + hv, r.center - hu - hv, r.center + hu - hv}};
  r.side_support = {{100, 100, 100, 100}};
  r.edge_rms = 0.002;
  r.plane_rms = 0.003;
  r.n_inliers = 20000;
  r.pixel_size_m = 0.004;
  r.fill_ratio = 0.97;
  return r;
}

/// Cuts the rectangle along axis u: keeps `keep` of its length from the -u side; the +u side is cut.
sp::FaceRectangle cutU(sp::FaceRectangle r, double keep)
{
  const double lu = r.extents.x() * keep;
  const Eigen::Vector3d minus_end = r.center - 0.5 * r.extents.x() * r.axis_u;
  r.center = minus_end + 0.5 * lu * r.axis_u;
  r.extents.x() = lu;
  if (r.extents.x() < r.extents.y())
  {
    // keep axis_u along the longer side, as AxisSearch does
    std::swap(r.extents.x(), r.extents.y());
    const Eigen::Vector3d u = r.axis_u;
    r.axis_u = r.axis_v;
    r.axis_v = -u;
    r.side_cut = {{false, false, false, true}};  // the old +u side is now -v
    r.side_bound[3] = sp::Bound::kBorder;
  }
  else
  {
    r.side_cut = {{true, false, false, false}};
    r.side_bound[0] = sp::Bound::kBorder;
  }
  const Eigen::Vector3d hu = 0.5 * r.extents.x() * r.axis_u, hv = 0.5 * r.extents.y() * r.axis_v;
  r.key_points = {{r.center + hu, r.center - hu, r.center + hv, r.center - hv, r.center}};
  r.corners = {{r.center + hu + hv, r.center - hu + hv, r.center - hu - hv, r.center + hu - hv}};
  return r;
}

/// A box rotation whose face (k, s) looks at the camera (tilted and spun at random).
Eigen::Matrix3d facing(int k, int s, std::mt19937_64& rng)
{
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Map box axis k (signed) to camera -z, then spin about it and tilt by up to 30 deg.
  const Eigen::Vector3d axis = s * Eigen::Vector3d::Unit(k);
  const Eigen::Matrix3d to_camera =
      Eigen::Quaterniond::FromTwoVectors(axis, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return sp::testing::rot(Eigen::Vector3d(u(rng), u(rng), 0.0), 30.0 * std::abs(u(rng))) *
         sp::testing::rot(Eigen::Vector3d::UnitZ(), 180.0 * u(rng)) * to_camera;
}
}  // namespace

TEST(BoxSymmetries, CountTheProperRotationsThatKeepTheBox)
{
  EXPECT_EQ(sp::boxSymmetries(Eigen::Vector3d(0.8, 0.6, 2.0), 0.01).size(), 4u);
  EXPECT_EQ(sp::boxSymmetries(Eigen::Vector3d(0.6, 0.6, 2.0), 0.01).size(), 8u);
  EXPECT_EQ(sp::boxSymmetries(Eigen::Vector3d(0.5, 0.5, 0.5), 0.01).size(), 24u);
  // The wood block of the YCB catalog: 0.0893 vs 0.0898 is one dimension within 1 %.
  EXPECT_EQ(sp::boxSymmetries(Eigen::Vector3d(0.0893, 0.0898, 0.2061), 0.01).size(), 8u);
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(Eigen::Vector3d(0.6, 0.6, 2.0), 0.01))
  {
    EXPECT_NEAR(s.determinant(), 1.0, 1e-12);
    EXPECT_NEAR((s.cwiseAbs() * Eigen::Vector3d(0.6, 0.6, 2.0) - Eigen::Vector3d(0.6, 0.6, 2.0)).norm(), 0.0, 1e-12);
  }
}

TEST(CuboidPose, IdentifiesEveryFaceInBothOrientationsAndRecoversThePose)
{
  const std::uint64_t seed = 77;
  std::mt19937_64 rng(seed);
  const sp::CuboidPoseConfig config;
  for (int trial = 0; trial < 10; ++trial)
  {
    for (int k = 0; k < 3; ++k)
    {
      for (const int s : {-1, 1})
      {
        SCOPED_TRACE("seed " + std::to_string(seed) + " trial " + std::to_string(trial) + " face " +
                     std::to_string(s * (k + 1)));
        const Eigen::Matrix3d R = facing(k, s, rng);
        const Eigen::Vector3d t(0.2, -0.1, 3.5);
        const sp::CuboidEstimate e = sp::estimateCuboid({faceOf(R, t, kCabinet, k, s)}, &kCabinet, config);
        ASSERT_TRUE(e.ok()) << e.message;
        EXPECT_TRUE(e.known_class);
        EXPECT_LT(rotationErrorDeg(e.rotation, R, kCabinet), 1e-6);
        EXPECT_LT((e.position - t).norm(), 1e-9);
        EXPECT_NEAR(e.rotation.determinant(), 1.0, 1e-9);
        EXPECT_EQ(e.face.size(), 2u);
        EXPECT_EQ(e.face[1], "xyz"[k]);  // the axis letter; its sign depends on the canonical frame
        EXPECT_EQ(e.faces_used, 1);
        EXPECT_FALSE(e.partial);
        EXPECT_NEAR(e.dimension_mismatch, 0.0, 1e-9);
        EXPECT_EQ(e.dimensions, kCabinet);
      }
    }
  }
}

TEST(CuboidPose, CanonicalFrameIsTheSameForEverySymmetricEquivalent)
{
  // An upright cabinet (box z = camera up), turned 20 deg: the canonical frame has z up, x to the right.
  const Eigen::Matrix3d R = sp::testing::uprightFacing(20.0, 10.0);
  const Eigen::Vector3d t(0.0, 0.0, 3.0);
  const sp::CuboidPoseConfig config;
  const sp::CuboidEstimate ref = sp::estimateCuboid({faceOf(R, t, kCabinet, 1, -1)}, &kCabinet, config);
  ASSERT_TRUE(ref.ok());
  EXPECT_GT(ref.rotation.col(2).dot(config.up), 0.9);
  EXPECT_GT(ref.rotation.col(0).dot(config.right), 0.9);
  EXPECT_EQ(ref.face, "-y");
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(kCabinet, 0.01))
  {
    const Eigen::Matrix3d equivalent = R * s;
    // The same physical face, described through the equivalent frame.
    const sp::CuboidEstimate e = sp::estimateCuboid({faceOf(R, t, kCabinet, 1, -1)}, &kCabinet, config);
    EXPECT_LT((sp::canonicalRotation(equivalent, kCabinet, config) - ref.rotation).norm(), 1e-9);
    EXPECT_LT((e.rotation - ref.rotation).norm(), 1e-9);
  }
}

TEST(CuboidPose, ReferenceRotationPicksTheClosestEquivalent)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(20.0, 10.0);
  const sp::CuboidPoseConfig config;
  for (const Eigen::Matrix3d& s : sp::boxSymmetries(kCabinet, 0.01))
  {
    const Eigen::Matrix3d reference = R * s * sp::testing::rot(Eigen::Vector3d(1, 2, 3), 5.0);
    const sp::CuboidEstimate e =
        sp::estimateCuboid({faceOf(R, Eigen::Vector3d(0, 0, 3), kCabinet, 1, -1)}, &kCabinet, config, &reference);
    EXPECT_LT((e.rotation - R * s).norm(), 1e-9);
  }
}

TEST(CuboidPose, FaceCutByTheImageBorderIsAnchoredAtItsRealEdgeAndPartial)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(15.0, 5.0);
  const Eigen::Vector3d t(0.0, 0.0, 3.0);
  // The front face (0.8 x 2.0): only 1.1 of its 2.0 m height is seen, the top is cut.
  const sp::FaceRectangle cut = cutU(faceOf(R, t, kCabinet, 1, -1), 0.55);
  const sp::CuboidEstimate e = sp::estimateCuboid({cut}, &kCabinet, sp::CuboidPoseConfig());
  ASSERT_TRUE(e.ok());
  EXPECT_TRUE(e.partial);
  EXPECT_LT((e.position - t).norm(), 1e-6) << "anchored at the real edge, the centre is exact";
  EXPECT_LT(rotationErrorDeg(e.rotation, R, kCabinet), 1e-6);
  EXPECT_NEAR(e.dimension_mismatch, 0.0, 1e-9) << "a cut side is only a lower bound";
}

TEST(CuboidPose, BoxBoundsSayWhereTheBoxWasSeenToEnd)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(15.0, 5.0);
  const Eigen::Vector3d t(0.0, 0.0, 3.0);
  // The front face (box -y), its top (box +z) cut by the image border or hidden behind something nearer.
  for (const sp::Bound cut_bound : {sp::Bound::kBorder, sp::Bound::kOccluded})
  {
    sp::FaceRectangle face = cutU(faceOf(R, t, kCabinet, 1, -1), 0.55);
    face.side_bound[0] = cut_bound;
    const sp::CuboidEstimate e = sp::estimateCuboid({face}, &kCabinet, sp::CuboidPoseConfig());
    ASSERT_TRUE(e.ok());
    // The estimate's box frame is the canonical one of its symmetric equivalents: name its directions by the
    // truth's camera directions.
    for (int j = 0; j < 6; ++j)
    {
      const Eigen::Vector3d d = (j % 2 == 0 ? 1.0 : -1.0) * e.rotation.col(j / 2);
      sp::Bound expected = sp::Bound::kEdge;  // the bottom and the two vertical sides
      if (d.dot(R.col(2)) > 0.9) expected = cut_bound;
      if (d.dot(-R.col(1)) > 0.9) expected = sp::Bound::kFace;
      if (d.dot(R.col(1)) > 0.9) expected = sp::Bound::kUnseen;  // the back
      EXPECT_EQ(e.box_bounds[j], expected) << "direction " << j << ": " << sp::toString(e.box_bounds[j]);
    }
  }
}

TEST(CuboidPose, FaceClearlySmallerThanTheCatalogIsPartialEvenWithoutACutSide)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(0.0);
  // 0.4 x 0.3 m seen of a 0.8 x 0.6 x 2.0 cabinet: smaller than every catalog face, and the occlusion
  // was not detected (no side cut).
  sp::FaceRectangle r = faceOf(R, Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(0.3, 0.6, 0.4), 1, -1);
  const sp::CuboidEstimate e = sp::estimateCuboid({r}, &kCabinet, sp::CuboidPoseConfig());
  ASSERT_TRUE(e.ok());
  EXPECT_TRUE(e.partial);
  EXPECT_GT(e.dimension_mismatch, 0.2);
}

TEST(CuboidPose, TwoAndThreeFacesConstrainThePoseTogether)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(35.0, 25.0);
  const Eigen::Vector3d t(0.1, 0.2, 3.0);
  std::vector<sp::FaceRectangle> faces;
  for (int k = 0; k < 3; ++k)
  {
    const int s = R.col(k).dot(t) < 0.0 ? 1 : -1;  // the visible side of axis k
    faces.push_back(faceOf(R, t, kCabinet, k, s));
  }
  for (const std::size_t n : {2u, 3u})
  {
    const std::vector<sp::FaceRectangle> used(faces.begin(), faces.begin() + n);
    const sp::CuboidEstimate e = sp::estimateCuboid(used, &kCabinet, sp::CuboidPoseConfig());
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e.faces_used, static_cast<int>(n));
    EXPECT_LT(rotationErrorDeg(e.rotation, R, kCabinet), 1e-6);
    EXPECT_LT((e.position - t).norm(), 1e-9);
    EXPECT_EQ(std::count(e.face.begin(), e.face.end(), ','), static_cast<long>(n) - 1) << e.face;
    EXPECT_EQ(std::count(e.box_bounds.begin(), e.box_bounds.end(), sp::Bound::kFace), static_cast<long>(n));
    // The far sides of the faces bound the box's other directions: nothing is unseen.
    EXPECT_EQ(std::count(e.box_bounds.begin(), e.box_bounds.end(), sp::Bound::kUnseen), 0);
  }
}

TEST(CuboidPose, ExtraFaceThatDoesNotFitTheBoxIsDropped)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(10.0);
  const Eigen::Vector3d t(0.0, 0.0, 3.0);
  const sp::FaceRectangle front = faceOf(R, t, kCabinet, 1, -1);
  // A "side" 3 m long: not a face of this box (a wall, a neighbour).
  const sp::FaceRectangle wrong = faceOf(R, t, Eigen::Vector3d(3.0, 0.6, 3.0), 0, 1);
  const sp::CuboidEstimate e = sp::estimateCuboid({front, wrong}, &kCabinet, sp::CuboidPoseConfig());
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e.faces_used, 1);
  EXPECT_LT((e.position - t).norm(), 1e-9);
}

TEST(CuboidPose, UnknownClassGetsTheFacePoseAndMeasuredSides)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(20.0);
  const sp::FaceRectangle r = faceOf(R, Eigen::Vector3d(0, 0, 3), kCabinet, 1, -1);
  const sp::CuboidEstimate e = sp::estimateCuboid({r}, nullptr, sp::CuboidPoseConfig());
  ASSERT_TRUE(e.ok());
  EXPECT_FALSE(e.known_class);
  EXPECT_EQ(e.face, "measured");
  EXPECT_EQ(e.dimensions, Eigen::Vector3d(2.0, 0.8, 0.0));
  EXPECT_LT((e.position - r.center).norm(), 1e-12);
  EXPECT_LT((e.rotation.col(2) - r.normal).norm(), 1e-12);
  EXPECT_LT(angleDeg(e.rotation.col(0), r.axis_u, true), 1e-6);
  EXPECT_NEAR(e.rotation.determinant(), 1.0, 1e-9);
  EXPECT_GT(e.rotation.col(0).dot(Eigen::Vector3d(1, -1, 0)), 0.0);  // into the half-plane of right + up
}

TEST(CuboidPose, CovarianceIsSymmetricPositiveAndLargestWhereTheFitKnowsLeast)
{
  const Eigen::Matrix3d R = sp::testing::uprightFacing(0.0);
  const Eigen::Vector3d t(0, 0, 3);
  const sp::FaceRectangle whole = faceOf(R, t, kCabinet, 1, -1);
  const sp::CuboidEstimate e = sp::estimateCuboid({whole}, &kCabinet, sp::CuboidPoseConfig());
  ASSERT_TRUE(e.ok());
  Eigen::Matrix<double, 6, 6> c;
  for (int i = 0; i < 36; ++i) c(i / 6, i % 6) = e.covariance[i];
  EXPECT_LT((c - c.transpose()).norm(), 1e-15);
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(c);
  EXPECT_EQ(llt.info(), Eigen::Success) << "not positive definite";
  // The plane fixes the depth (camera z here) better than the edges fix the face's in-plane position.
  EXPECT_LT(c(2, 2), c(0, 0));
  EXPECT_LT(c(2, 2), c(1, 1));
  // A face cut on both ends of its height: the height position is unknown within the unseen length.
  sp::FaceRectangle both = cutU(whole, 0.5);
  both.side_cut = {{true, true, false, false}};
  const sp::CuboidEstimate p = sp::estimateCuboid({both}, &kCabinet, sp::CuboidPoseConfig());
  ASSERT_TRUE(p.ok());
  EXPECT_GT(p.covariance[1 * 6 + 1], 100.0 * e.covariance[1 * 6 + 1]);  // camera y = the box height
}

TEST(CuboidPose, UprightPriorMatchesHeightToUpAndLevelsThePose)
{
  // A near-cubic box's front (0.40 x 0.35) measured 1.5 cm long on its height reads as its top (0.40 x 0.37) by
  // the sides alone. Upright with up known, height is the side along up: the front, and the pose's z exactly up
  // though the face was measured 2 deg tilted.
  const Eigen::Vector3d dims(0.40, 0.37, 0.35);
  const Eigen::Vector3d up = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()) * -Eigen::Vector3d::UnitY();
  Eigen::Matrix3d R;  // box z along up, the front (-y) facing the camera
  R.col(2) = up;
  R.col(1) = Eigen::Vector3d::UnitZ();
  R.col(0) = R.col(1).cross(R.col(2));
  const Eigen::Vector3d t(0.1, 0.0, 3.0);
  sp::FaceRectangle front = faceOf(R, t, dims, 1, -1);
  // Measured: the height side 1.5 cm long, the plane tilted 2 deg about the horizontal side.
  const Eigen::Matrix3d tilt = sp::testing::rot(R.col(0), 2.0);
  const bool height_is_u = std::abs(front.axis_u.dot(up)) > 0.5;
  (height_is_u ? front.extents.x() : front.extents.y()) += 0.015;
  if (front.extents.x() < front.extents.y())
  {
    std::swap(front.extents.x(), front.extents.y());
    const Eigen::Vector3d u = front.axis_u;
    front.axis_u = front.axis_v;
    front.axis_v = -u;
  }
  front.normal = tilt * front.normal;
  front.axis_u = tilt * front.axis_u;
  front.axis_v = tilt * front.axis_v;
  const Eigen::Vector3d hu = 0.5 * front.extents.x() * front.axis_u, hv = 0.5 * front.extents.y() * front.axis_v;
  front.corners = {{front.center + hu + hv, front.center - hu + hv, front.center - hu - hv, front.center + hu - hv}};
  front.key_points = {{front.center + hu, front.center - hu, front.center + hv, front.center - hv, front.center}};

  sp::CuboidPoseConfig plain;
  plain.up = up;
  sp::CuboidPoseConfig upright = plain;
  upright.upright = true;
  const sp::CuboidEstimate a = sp::estimateCuboid({front}, &dims, plain);
  const sp::CuboidEstimate b = sp::estimateCuboid({front}, &dims, upright);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(a.face[1], 'y') << "the sides alone: " << a.face;
  EXPECT_EQ(b.face[1], 'y') << b.face;
  EXPECT_NEAR(std::abs(b.rotation.col(2).dot(up)), 1.0, 1e-12);  // level
  EXPECT_LT(rotationErrorDeg(b.rotation, R, dims), 0.01);        // the tilt gone, the yaw kept
  // Its covariance: the tilt is up's uncertainty (0.5 deg), not the face's.
  Eigen::Matrix3d cr;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cr(i, j) = b.covariance[(i + 3) * 6 + j + 3];
  const double sigma_tilt = std::sqrt(R.col(0).dot(cr * R.col(0))) * 180.0 / M_PI;
  EXPECT_NEAR(sigma_tilt, 0.5, 0.05);

  // No side or normal of the face within 35 deg of up (a plane fitted across two faces, a tilted box): no pose
  // rather than a wrong one, saying why.
  sp::CuboidPoseConfig tilted = upright;
  tilted.up = sp::testing::rot(R.col(0), 45.0) * up;
  const sp::CuboidEstimate c = sp::estimateCuboid({front}, &dims, tilted);
  EXPECT_EQ(c.status, sp::FitStatus::kNotUpright);
  EXPECT_NE(c.message.find("from up"), std::string::npos) << c.message;
  tilted.upright = false;
  EXPECT_TRUE(sp::estimateCuboid({front}, &dims, tilted).ok());
  sp::CuboidPoseConfig bad = upright;
  bad.upright_tolerance_deg = 60.0;
  EXPECT_THROW(sp::estimateCuboid({front}, &dims, bad), sp::ConfigError);
}

TEST(CuboidPose, FacesTheSidesCannotTellApartAreFlaggedAmbiguous)
{
  // A cabinet's front is far from every other face: not ambiguous. A near-cubic box's front measured 36 cm high
  // (its height is 35, its depth 37): the front and the top explain it equally well, within the sides' noise
  // (1.5 px a side, 4 mm pixels): ambiguous, with the small margin.
  std::mt19937_64 rng(5);
  const Eigen::Matrix3d R = facing(1, -1, rng);
  const sp::CuboidPoseConfig config;
  const sp::CuboidEstimate clear =
      sp::estimateCuboid({faceOf(R, Eigen::Vector3d(0, 0, 3), kCabinet, 1, -1)}, &kCabinet, config);
  ASSERT_TRUE(clear.ok());
  EXPECT_FALSE(clear.ambiguous) << "margin " << clear.face_margin;
  EXPECT_GT(clear.face_margin, 0.2);

  const Eigen::Vector3d cubic(0.40, 0.37, 0.35);
  sp::FaceRectangle front = faceOf(R, Eigen::Vector3d(0, 0, 3), cubic, 1, -1);
  front.extents.y() = 0.36;  // the 0.35 side read 1 cm long
  const Eigen::Vector3d hu = 0.5 * front.extents.x() * front.axis_u, hv = 0.5 * front.extents.y() * front.axis_v;
  front.corners = {{front.center + hu + hv, front.center - hu + hv, front.center - hu - hv, front.center + hu - hv}};
  const sp::CuboidEstimate close = sp::estimateCuboid({front}, &cubic, config);
  ASSERT_TRUE(close.ok());
  EXPECT_TRUE(close.ambiguous) << "margin " << close.face_margin;
  EXPECT_LT(close.face_margin, 0.01);
  EXPECT_FALSE(close.partial);
}

TEST(CuboidPose, ADecidedTrackPicksTheFaceWhereTheCutSidesFitSeveral)
{
  // The cabinet's side (box -x, 0.6 x 2.0 m), half of its width cut by the image border: 0.3 m seen, which the side
  // and the 0.8 m front fit alike. Alone the frame cannot tell them apart (and takes the larger front); the
  // instance's decided pose of an earlier frame (8 deg off: the box turned in the image since) picks the side.
  const Eigen::Matrix3d R = sp::testing::uprightFacing(80.0);
  const Eigen::Vector3d t(0.1, 0.0, 3.0);
  // The seen half: the face of a 0.8 x 0.3 x 2.0 box whose -y half it is; its +v side (box +y) is the cut one.
  sp::FaceRectangle half = faceOf(R, t - 0.15 * R.col(1), Eigen::Vector3d(0.8, 0.3, 2.0), 0, -1);
  ASSERT_GT(half.axis_v.dot(R.col(1)), 0.99);
  half.side_cut[sp::kSideVPlus] = true;
  half.side_bound[sp::kSideVPlus] = sp::Bound::kBorder;
  const sp::CuboidPoseConfig config;

  const sp::CuboidEstimate alone = sp::estimateCuboid({half}, &kCabinet, config);
  ASSERT_TRUE(alone.ok());
  EXPECT_TRUE(alone.partial);
  EXPECT_FALSE(alone.decided) << "margin " << alone.face_margin;
  EXPECT_GT(rotationErrorDeg(alone.rotation, R, kCabinet), 45.0) << "the frame alone takes the front";

  const Eigen::Matrix3d earlier = sp::testing::rot(Eigen::Vector3d::UnitY(), 8.0) * R;
  const sp::CuboidEstimate tracked = sp::estimateCuboid({half}, &kCabinet, config, &earlier, true);
  ASSERT_TRUE(tracked.ok());
  EXPECT_TRUE(tracked.face_from_track);
  EXPECT_TRUE(tracked.decided);
  EXPECT_LT(rotationErrorDeg(tracked.rotation, R, kCabinet), 1e-6);
  EXPECT_LT((tracked.position - t).norm(), 1e-6) << "anchored at the side's real edge, the catalog width beyond it";

  // An undecided earlier pose (itself a guess) only picks the symmetric equivalent: the frame's own face.
  const sp::CuboidEstimate guessed = sp::estimateCuboid({half}, &kCabinet, config, &earlier, false);
  EXPECT_FALSE(guessed.face_from_track);
  EXPECT_GT(rotationErrorDeg(guessed.rotation, R, kCabinet), 45.0);
  // A decided pose tipped 60 deg forward, far from every face the sides allow, is not this box's: ignored.
  const Eigen::Matrix3d other = sp::testing::rot(Eigen::Vector3d::UnitX(), 60.0) * R;
  const sp::CuboidEstimate unrelated = sp::estimateCuboid({half}, &kCabinet, config, &other, true);
  EXPECT_FALSE(unrelated.face_from_track);
  EXPECT_FALSE(unrelated.decided);
  // A frame whose sides decide keeps its face whatever the track says.
  const sp::FaceRectangle whole = faceOf(R, t, kCabinet, 0, -1);
  const Eigen::Matrix3d front = sp::testing::uprightFacing(-10.0);
  const sp::CuboidEstimate own = sp::estimateCuboid({whole}, &kCabinet, config, &front, true);
  EXPECT_TRUE(own.decided);
  EXPECT_FALSE(own.face_from_track);
  EXPECT_LT(rotationErrorDeg(own.rotation, R, kCabinet), 1e-6);
}

TEST(CuboidTracks, KeepADecidedFaceForLaterFramesWithinTheTimeoutAndFollowTheFixedFrame)
{
  // The cabinet's side seen whole (decided), then half of it cut (the front fits as well): the track keeps the side.
  const Eigen::Matrix3d R = sp::testing::uprightFacing(80.0);
  const Eigen::Vector3d t(0.1, 0.0, 3.0);
  sp::FaceRectangle half = faceOf(R, t - 0.15 * R.col(1), Eigen::Vector3d(0.8, 0.3, 2.0), 0, -1);
  half.side_cut[sp::kSideVPlus] = true;
  half.side_bound[sp::kSideVPlus] = sp::Bound::kBorder;
  const std::vector<sp::FaceRectangle> whole = {faceOf(R, t, kCabinet, 0, -1)}, cut = {half};
  const sp::CuboidPoseConfig config;
  {
    sp::CuboidTracks tracks(1.0);
    EXPECT_TRUE(tracks.estimate(7, "cabinet_large", 0.0, whole, &kCabinet, config, nullptr).decided);
    const sp::CuboidEstimate e = tracks.estimate(7, "cabinet_large", 0.5, cut, &kCabinet, config, nullptr);
    EXPECT_TRUE(e.face_from_track);
    EXPECT_LT(rotationErrorDeg(e.rotation, R, kCabinet), 1e-6);
    // Past the timeout (from the last fit, 0.5 s), or as another class: the frame's own guess.
    EXPECT_FALSE(tracks.estimate(7, "cabinet_large", 1.6, cut, &kCabinet, config, nullptr).face_from_track);
    tracks.estimate(8, "cabinet_large", 2.0, whole, &kCabinet, config, nullptr);
    EXPECT_FALSE(tracks.estimate(8, "switchgear", 2.1, cut, &kCabinet, config, nullptr).face_from_track);
  }
  {
    // Kept in a fixed frame: between the frames the camera turns 50 deg about the vertical (camera -y), the box
    // stays; in the camera frame the earlier pose is nearer the wrong face.
    const Eigen::Matrix3d R_cam0_fixed = Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d turn = sp::testing::rot(Eigen::Vector3d::UnitY(), 50.0);  // camera 0 -> camera 1
    const Eigen::Matrix3d R_cam1_fixed = turn * R_cam0_fixed;
    std::vector<sp::FaceRectangle> cut1 = cut;
    sp::FaceRectangle& h = cut1[0];
    const auto turned = [&turn](const Eigen::Vector3d& v) { return Eigen::Vector3d(turn * v); };
    h.center = turned(h.center);
    h.axis_u = turned(h.axis_u);
    h.axis_v = turned(h.axis_v);
    h.normal = turned(h.normal);
    for (Eigen::Vector3d& p : h.key_points) p = turned(p);
    for (Eigen::Vector3d& p : h.corners) p = turned(p);
    sp::CuboidTracks tracks(1.0);
    tracks.estimate(7, "cabinet_large", 0.0, whole, &kCabinet, config, &R_cam0_fixed);
    const sp::CuboidEstimate e = tracks.estimate(7, "cabinet_large", 0.1, cut1, &kCabinet, config, &R_cam1_fixed);
    EXPECT_TRUE(e.face_from_track);
    EXPECT_LT(rotationErrorDeg(e.rotation, turn * R, kCabinet), 1e-6);
    // The same frames with the tracks in the camera frame take the wrong face.
    sp::CuboidTracks in_camera(1.0);
    in_camera.estimate(7, "cabinet_large", 0.0, whole, &kCabinet, config, nullptr);
    EXPECT_GT(rotationErrorDeg(in_camera.estimate(7, "cabinet_large", 0.1, cut1, &kCabinet, config, nullptr).rotation,
                               turn * R, kCabinet),
              45.0);
  }
}

TEST(CuboidPose, BadInputGivesAStatus)
{
  const sp::CuboidPoseConfig config;
  EXPECT_EQ(sp::estimateCuboid({}, &kCabinet, config).status, sp::FitStatus::kDegenerate);
  sp::FaceRectangle bad = faceOf(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 3), kCabinet, 2, -1);
  bad.status = sp::FitStatus::kDegenerate;
  EXPECT_EQ(sp::estimateCuboid({bad}, &kCabinet, config).status, sp::FitStatus::kDegenerate);
  const sp::FaceRectangle good = faceOf(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 3), kCabinet, 2, -1);
  const Eigen::Vector3d zero(0.0, 0.6, 2.0);
  EXPECT_EQ(sp::estimateCuboid({good}, &zero, config).status, sp::FitStatus::kInvalidInput);
  sp::CuboidPoseConfig broken;
  broken.right = broken.up;
  EXPECT_FALSE(broken.validate().empty());
  EXPECT_THROW(sp::estimateCuboid({good}, &kCabinet, broken), sp::ConfigError);
}
