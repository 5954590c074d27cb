// Core of the EnclosureMap: registry association / fusion / confirmation, the inspection path, the octree
// wrapper, and atomic persistence (interrupted save, corrupt files, other resolution, bad names).
#include "substation_perception/common/config_error.h"
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/inspection_path.h"
#include "substation_perception/map/map_store.h"
#include "substation_perception/map/occupancy_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

namespace sp = substation_perception::core;

namespace
{
const Eigen::Vector3d kCabinet(0.80, 0.60, 2.00);

Eigen::Matrix3d yawRot(double deg)
{
  return Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

sp::EnclosureObservation obs(const Eigen::Vector3d& p, double yaw_deg = 0.0, double stamp = 0.0, double sigma = 0.01,
                             const std::string& face = "-y")
{
  sp::EnclosureObservation o;
  o.class_name = "cabinet_large";
  o.dimensions = kCabinet;
  o.position = p;
  o.rotation = yawRot(yaw_deg);
  for (int i = 0; i < 3; ++i) o.covariance[i * 7] = sigma * sigma;
  for (int i = 3; i < 6; ++i) o.covariance[i * 7] = 0.01 * 0.01;
  o.face = face;
  o.stamp = stamp;
  return o;
}

std::string tempDir()
{
  char tmpl[] = "/tmp/test_enclosure_map_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (d == nullptr) throw std::runtime_error("mkdtemp failed");
  return d;
}

std::string readAll(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

double rotErrDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
  return std::abs(Eigen::AngleAxisd(Eigen::Matrix3d(a.transpose() * b)).angle()) * 180.0 / M_PI;
}

/// A flat organized "cloud" of points on a plane z = depth in front of the camera (camera optical frame).
std::vector<float> wallCloud(int w, int h, float depth)
{
  std::vector<float> pts(4 * static_cast<std::size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
    {
      float* p = &pts[4 * (static_cast<std::size_t>(v) * w + u)];
      p[0] = (u - w / 2) * depth / 300.0f;
      p[1] = (v - h / 2) * depth / 300.0f;
      p[2] = depth;
      p[3] = 0.0f;
    }
  return pts;
}

sp::CloudView view(const std::vector<float>& pts, int w, int h)
{
  sp::CloudView c = sp::CloudView::packedXyz(pts.data(), w, h);
  return c;
}
}  // namespace

// ------------------------------------------------------------------------------------------------ registry
TEST(EnclosureRegistry, FusesRepeatedSightingsAndConfirms)
{
  sp::EnclosureRegistryConfig config;
  config.confirm_sightings = 3;
  sp::EnclosureRegistry reg(config);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  const Eigen::Vector3d truth(1.0, 2.0, 1.0);
  double first_err = 0.0;
  for (int i = 0; i < 50; ++i)
  {
    const sp::ObserveResult r =
        reg.observe(obs(truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), noise(rng) * 50.0, i * 0.1));
    ASSERT_TRUE(r.accepted);
    EXPECT_EQ(r.id, 1u);
    EXPECT_EQ(r.created, i == 0);
    EXPECT_EQ(r.newly_confirmed, i == 2);
    if (i == 0) first_err = (reg.enclosures()[0].position - truth).norm();
  }
  ASSERT_EQ(reg.enclosures().size(), 1u);
  const sp::Enclosure& e = reg.enclosures()[0];
  EXPECT_TRUE(e.confirmed);
  EXPECT_EQ(e.times_seen, 50);
  EXPECT_DOUBLE_EQ(e.first_seen, 0.0);
  EXPECT_NEAR(e.last_seen, 4.9, 1e-12);
  EXPECT_LT((e.position - truth).norm(), 0.006);  // ~ 0.01 * sqrt(3) / sqrt(50) = 2.4 mm expected
  EXPECT_LT((e.position - truth).norm(), first_err + 1e-9);
  EXPECT_LT(rotErrDeg(e.rotation, Eigen::Matrix3d::Identity()), 0.5);
  EXPECT_NEAR(std::sqrt(e.covariance[0]), 0.01 / std::sqrt(50.0), 1e-4);
  EXPECT_EQ(e.mostSeenFace(), "-y");
  EXPECT_EQ(e.face_counts[sp::faceIndex("-y")], 50);
}

TEST(EnclosureRegistry, CovarianceWeightsTheFusion)
{
  sp::EnclosureRegistry reg;
  reg.observe(obs(Eigen::Vector3d(0, 0, 1), 0, 0, 0.001));  // precise
  reg.observe(obs(Eigen::Vector3d(0.1, 0, 1), 0, 0, 0.1));  // vague, 10 cm off
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_LT(reg.enclosures()[0].position.x(), 0.001);  // moved by 1e-6 / (1e-6 + 1e-2) * 0.1 = 10 um
}

TEST(EnclosureRegistry, SymmetricEquivalentAssociatesAndKeepsTheFrame)
{
  sp::EnclosureRegistry reg;
  reg.observe(obs(Eigen::Vector3d(0, 0, 1), 3.0, 0.0, 0.01, "-y"));
  // The same box reported in its 180-degree-about-z equivalent frame (the chain saw it from behind): same
  // enclosure, rotation unchanged modulo nothing, the face counted as the enclosure's +y.
  const sp::ObserveResult r = reg.observe(obs(Eigen::Vector3d(0.005, 0, 1), 183.0, 1.0, 0.01, "-y"));
  EXPECT_FALSE(r.created);
  ASSERT_EQ(reg.enclosures().size(), 1u);
  const sp::Enclosure& e = reg.enclosures()[0];
  EXPECT_LT(rotErrDeg(e.rotation, yawRot(3.0)), 0.1);
  EXPECT_EQ(e.face_counts[sp::faceIndex("-y")], 1);
  EXPECT_EQ(e.face_counts[sp::faceIndex("+y")], 1);
}

TEST(EnclosureRegistry, AdjacentBoxesAFewCentimetresApartStaySeparate)
{
  sp::EnclosureRegistry reg;
  // A row with 1 cm gaps, each box seen 20 times with 1 cm noise.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int i = 0; i < 20; ++i)
    for (int b = 0; b < 4; ++b) reg.observe(obs(Eigen::Vector3d(b * 0.81 + noise(rng), noise(rng), 1.0), 0.0, i));
  ASSERT_EQ(reg.enclosures().size(), 4u);
  for (int b = 0; b < 4; ++b)
  {
    EXPECT_NEAR(reg.enclosures()[b].position.x(), b * 0.81, 0.01);
    EXPECT_EQ(reg.enclosures()[b].times_seen, 20);
  }
  // Another class elsewhere is another enclosure; in the space of a confirmed one it is a conflicting sighting.
  sp::EnclosureObservation other = obs(Eigen::Vector3d(0, 3, 1));
  other.class_name = "switchgear";
  EXPECT_TRUE(reg.observe(other).created);
  other.position = Eigen::Vector3d(0, 0, 1);
  const sp::ObserveResult r = reg.observe(other);
  EXPECT_TRUE(r.conflicting);
  EXPECT_FALSE(r.created);
  EXPECT_EQ(reg.enclosures().size(), 5u);
}

TEST(EnclosureRegistry, InconsistentSightingsOfAConfirmedBoxStartNothing)
{
  sp::EnclosureRegistryConfig config;
  config.confirm_sightings = 3;
  sp::EnclosureRegistry reg(config);
  // A wrong first sighting (the front face taken for a side face: 90 degrees off, 16 cm away) then the true box.
  reg.observe(obs(Eigen::Vector3d(0.16, 0, 1), 90.0, 0.0));
  for (int i = 0; i < 3; ++i) reg.observe(obs(Eigen::Vector3d(0, 0, 1), 0.0, 0.1 * (i + 1)));
  ASSERT_EQ(reg.enclosures().size(), 1u) << "the tentative rival goes when the true box is confirmed";
  EXPECT_TRUE(reg.enclosures()[0].confirmed);
  EXPECT_NEAR(reg.enclosures()[0].position.x(), 0.0, 1e-9);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(reg.observe(obs(Eigen::Vector3d(0.16, 0, 1), 90.0, 1.0 + i)).conflicting);
  EXPECT_EQ(reg.enclosures().size(), 1u);
  EXPECT_EQ(reg.enclosures()[0].times_seen, 3);
}

TEST(EnclosureRegistry, AFarWrongFaceIsReplacedByNearSightingsUnderItsId)
{
  // The bay scene's box on a pedestal: seen first from 4 m with a wrong face (90 degrees off, its centre 3 cm off,
  // rotation sigma ~3 deg), confirmed so; then from 1 m with the right face (sigma ~0.1 deg). The near sightings
  // fail the confirmed box's gates; they agree among themselves and carry far more information: they take its place.
  sp::EnclosureRegistryConfig config;
  config.confirm_sightings = 3;
  sp::EnclosureRegistry reg(config);
  const auto with_rotation_sigma = [](sp::EnclosureObservation o, double sigma_rad)
  {
    for (int i = 3; i < 6; ++i) o.covariance[static_cast<std::size_t>(i * 7)] = sigma_rad * sigma_rad;
    return o;
  };
  for (int i = 0; i < 8; ++i)
    reg.observe(with_rotation_sigma(obs(Eigen::Vector3d(0.03, 0, 1), 90.0, 0.1 * i, 0.03), 0.05));
  ASSERT_EQ(reg.enclosures().size(), 1u);
  const std::uint32_t id = reg.enclosures()[0].id;
  ASSERT_TRUE(reg.enclosures()[0].confirmed);
  sp::ObserveResult r;
  for (int i = 0; i < 2; ++i)
  {
    r = reg.observe(with_rotation_sigma(obs(Eigen::Vector3d(0, 0, 1), 0.0, 1.0 + 0.1 * i, 0.002), 0.002));
    EXPECT_TRUE(r.conflicting) << "not yet: fewer than confirm_sightings";
  }
  EXPECT_EQ(reg.challengers(), 1u);
  r = reg.observe(with_rotation_sigma(obs(Eigen::Vector3d(0, 0, 1), 0.0, 1.2, 0.002), 0.002));
  EXPECT_TRUE(r.replaced);
  EXPECT_FALSE(r.conflicting);
  EXPECT_EQ(r.id, id);
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_EQ(reg.enclosures()[0].id, id);
  EXPECT_TRUE(reg.enclosures()[0].confirmed);
  EXPECT_NEAR(reg.enclosures()[0].position.x(), 0.0, 1e-6);
  EXPECT_LT(rotErrDeg(reg.enclosures()[0].rotation, yawRot(0.0)), 1e-3);
  EXPECT_EQ(reg.challengers(), 0u);
  // Far wrong sightings after that cannot take it back: they are tens of times less certain.
  for (int i = 0; i < 20; ++i)
    EXPECT_TRUE(reg.observe(with_rotation_sigma(obs(Eigen::Vector3d(0.03, 0, 1), 90.0, 2.0 + 0.1 * i, 0.03), 0.05))
                    .conflicting);
  EXPECT_LT(rotErrDeg(reg.enclosures()[0].rotation, yawRot(0.0)), 1e-3);
  // A challenger nobody sees again is forgotten after the tentative timeout.
  reg.expire(2.0 + 0.1 * 19 + config.tentative_timeout_s + 0.1);
  EXPECT_EQ(reg.challengers(), 0u);
}

TEST(EnclosureRegistry, GatesOnRotationAndOverlap)
{
  sp::EnclosureRegistry reg;
  reg.observe(obs(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(reg.observe(obs(Eigen::Vector3d(0, 0, 1), 45.0)).created);   // 45 deg off: not the same box
  EXPECT_TRUE(reg.observe(obs(Eigen::Vector3d(0.3, 0, 1), 0.0)).created);  // centre 30 cm off (> 0.35 * 0.6)
  EXPECT_NEAR(sp::boxIoU(Eigen::Isometry3d::Identity(), kCabinet, Eigen::Isometry3d::Identity(), kCabinet), 1.0, 1e-12);
  Eigen::Isometry3d shifted = Eigen::Isometry3d::Identity();
  shifted.translation().x() = 0.81;
  EXPECT_EQ(sp::boxIoU(Eigen::Isometry3d::Identity(), kCabinet, shifted, kCabinet), 0.0);
  shifted.translation().x() = 0.4;  // half overlapping: 1/3
  EXPECT_NEAR(sp::boxIoU(Eigen::Isometry3d::Identity(), kCabinet, shifted, kCabinet), 1.0 / 3.0, 0.01);
}

TEST(EnclosureRegistry, SingleFalseDetectionExpires)
{
  sp::EnclosureRegistryConfig config;
  config.confirm_sightings = 3;
  config.tentative_timeout_s = 2.0;
  sp::EnclosureRegistry reg(config);
  for (int i = 0; i < 5; ++i) reg.observe(obs(Eigen::Vector3d(0, 0, 1), 0, i * 0.5));
  reg.observe(obs(Eigen::Vector3d(5, 0, 1), 0, 2.0));  // once only
  EXPECT_EQ(reg.enclosures().size(), 2u);
  EXPECT_EQ(reg.expire(3.0), 0);
  EXPECT_EQ(reg.expire(4.5), 1);
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_TRUE(reg.enclosures()[0].confirmed);
  EXPECT_EQ(reg.expire(1e9), 0);  // confirmed ones stay for good
}

TEST(EnclosureRegistry, AClockThatJumpsBackRestartsTheTentativeTimeouts)
{
  // A bag that loops, a simulation restarted: the stamps jump back. A tentative box last seen at 100 s was "seen in
  // the future" of the new clock and never expired (until the clock passed 100 s again); now its age restarts.
  sp::EnclosureRegistryConfig config;
  config.confirm_sightings = 3;
  config.tentative_timeout_s = 2.0;
  sp::EnclosureRegistry reg(config);
  reg.observe(obs(Eigen::Vector3d(5, 0, 1), 0, 100.0));  // once only
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_EQ(reg.expire(1.0), 0);  // the clock went back to 1 s: not expired at once...
  EXPECT_EQ(reg.expire(2.5), 0);
  EXPECT_EQ(reg.expire(3.5), 1);  // ...but 2 s after the jump, as any other
  EXPECT_TRUE(reg.enclosures().empty());
}

TEST(EnclosureRegistry, BadObservationsAreRejectedAndChangeNothing)
{
  sp::EnclosureRegistry reg;
  reg.observe(obs(Eigen::Vector3d(0, 0, 1)));
  const sp::Enclosure before = reg.enclosures()[0];
  sp::EnclosureObservation nan_pose = obs(Eigen::Vector3d(NAN, 0, 1));
  sp::EnclosureObservation inf_rot = obs(Eigen::Vector3d(0, 0, 1));
  inf_rot.rotation(0, 0) = INFINITY;
  sp::EnclosureObservation zero_dims = obs(Eigen::Vector3d(0, 0, 1));
  zero_dims.dimensions.z() = 0.0;
  sp::EnclosureObservation neg_dims = obs(Eigen::Vector3d(0, 0, 1));
  neg_dims.dimensions.x() = -0.8;
  sp::EnclosureObservation nan_cov = obs(Eigen::Vector3d(0, 0, 1));
  nan_cov.covariance[7] = NAN;
  sp::EnclosureObservation skew = obs(Eigen::Vector3d(0, 0, 1));
  skew.rotation *= 2.0;
  sp::EnclosureObservation no_class = obs(Eigen::Vector3d(0, 0, 1));
  no_class.class_name.clear();
  for (const sp::EnclosureObservation* o : {&nan_pose, &inf_rot, &zero_dims, &neg_dims, &nan_cov, &skew, &no_class})
  {
    const sp::ObserveResult r = reg.observe(*o);
    EXPECT_FALSE(r.accepted);
    EXPECT_FALSE(r.problem.empty());
  }
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_EQ(reg.enclosures()[0].times_seen, before.times_seen);
  EXPECT_EQ(reg.enclosures()[0].position, before.position);
  // A zero covariance is floored, not a division by zero.
  sp::EnclosureObservation zero_cov = obs(Eigen::Vector3d(0.001, 0, 1));
  zero_cov.covariance.fill(0.0);
  EXPECT_TRUE(reg.observe(zero_cov).accepted);
  EXPECT_TRUE(reg.enclosures()[0].position.allFinite());
}

TEST(EnclosureRegistry, ClearBoxAndConfig)
{
  sp::EnclosureRegistry reg;
  reg.observe(obs(Eigen::Vector3d(0, 0, 1)));
  reg.observe(obs(Eigen::Vector3d(3, 0, 1)));
  EXPECT_EQ(reg.clearBox(Eigen::Vector3d(2, -1, 0), Eigen::Vector3d(4, 1, 2)), 1);
  ASSERT_EQ(reg.enclosures().size(), 1u);
  EXPECT_EQ(reg.enclosures()[0].id, 1u);
  EXPECT_TRUE(reg.observe(obs(Eigen::Vector3d(3, 0, 1))).created);
  EXPECT_EQ(reg.enclosures().back().id, 3u);  // ids are never reused
  sp::EnclosureRegistryConfig bad;
  bad.confirm_sightings = 0;
  EXPECT_THROW(sp::EnclosureRegistry{bad}, sp::ConfigError);
}

// ------------------------------------------------------------------------------------------------ inspection path
TEST(InspectionPath, ClosedLoopAtStandoffFacingTheFace)
{
  sp::Enclosure e;
  e.dimensions = kCabinet;
  e.position = Eigen::Vector3d(2, 1, 1);
  e.rotation = yawRot(30.0);
  e.face_counts[sp::faceIndex("+x")] = 4;
  sp::InspectionPathRequest req;
  req.standoff = 0.15;
  req.step = 0.1;
  const sp::InspectionPath path = sp::inspectionPath(e, req);
  ASSERT_TRUE(path.ok()) << path.error;
  EXPECT_EQ(path.face, "+x");  // the most seen
  // Periphery of the +x face: 0.6 x 2.0 -> perimeter 5.2 m at 0.1 m: 52 poses + the closing one.
  ASSERT_EQ(path.poses.size(), 53u);
  EXPECT_TRUE(path.poses.front().isApprox(path.poses.back()));
  const Eigen::Vector3d normal = e.rotation.col(0);
  for (std::size_t i = 0; i < path.poses.size(); ++i)
  {
    const Eigen::Vector3d p = path.poses[i].translation() - e.position;
    EXPECT_NEAR(p.dot(normal), 0.4 + 0.15, 1e-9);                        // on the standoff plane
    EXPECT_NEAR(path.poses[i].linear().col(0).dot(-normal), 1.0, 1e-9);  // looking at the face
    EXPECT_NEAR(path.poses[i].linear().col(2).z(), 1.0, 1e-9);           // upright on a vertical face
    EXPECT_NEAR(path.poses[i].linear().determinant(), 1.0, 1e-9);
    const Eigen::Vector3d q = e.rotation.transpose() * p;  // on the periphery rectangle
    EXPECT_NEAR(std::max(std::abs(q.y()) / 0.3, std::abs(q.z()) / 1.0), 1.0, 1e-9);
    if (i > 0)
    {
      EXPECT_LE((path.poses[i].translation() - path.poses[i - 1].translation()).norm(), 0.1 + 1e-9);
    }
  }
  // Counter-clockwise seen from outside: (p1 - p0) x (p2 - p1) along the outward normal.
  const Eigen::Vector3d a = path.poses[1].translation() - path.poses[0].translation();
  const Eigen::Vector3d b = path.poses[8].translation() - path.poses[6].translation();
  EXPECT_GT(a.cross(b).dot(normal), 0.0);

  req.face = "+z";  // the top: looking down, still a proper frame
  const sp::InspectionPath top = sp::inspectionPath(e, req);
  ASSERT_TRUE(top.ok());
  EXPECT_NEAR(top.poses[0].linear().col(0).z(), -1.0, 1e-9);
  EXPECT_NEAR(top.poses[0].translation().z() - e.position.z(), 1.15, 1e-9);

  req.face = "front";
  EXPECT_FALSE(sp::inspectionPath(e, req).ok());
  req.face = "-y";
  req.step = 0.0;
  EXPECT_FALSE(sp::inspectionPath(e, req).ok());
  req.step = 0.1;
  req.standoff = -1.0;
  EXPECT_FALSE(sp::inspectionPath(e, req).ok());
}

// ------------------------------------------------------------------------------------------------ octree
TEST(OccupancyMap, InsertsACloudWithFreeSpaceAndRange)
{
  sp::OccupancyMapConfig config;
  config.resolution = 0.05;
  config.max_range = 3.0;
  config.cloud_decimation = 1;
  sp::OccupancyMap map(config);
  const int w = 160, h = 120;
  const std::vector<float> near = wallCloud(w, h, 2.0f);
  Eigen::Isometry3d cam = Eigen::Isometry3d::Identity();  // optical frame == map here: z forward
  for (int i = 0; i < 3; ++i)
  {
    const sp::InsertStats s = map.insertCloud(view(near, w, h), cam);
    EXPECT_EQ(s.valid_points, w * h);
    EXPECT_GT(s.endpoints, 100);
    EXPECT_LT(s.endpoints, w * h / 4);  // merged per voxel
  }
  EXPECT_GT(map.occupancy(Eigen::Vector3d(0.01, 0.01, 2.0)), 0.5);  // the wall
  EXPECT_LT(map.occupancy(Eigen::Vector3d(0.01, 0.01, 1.0)), 0.5);  // free in front of it
  EXPECT_LT(map.occupancy(Eigen::Vector3d(0.01, 0.01, 2.5)), 0.0);  // unknown behind it
  // Beyond max_range: free up to the range, no endpoint.
  sp::OccupancyMap far_map(config);
  const std::vector<float> far = wallCloud(w, h, 4.0f);
  far_map.insertCloud(view(far, w, h), cam);
  EXPECT_LT(far_map.occupancy(Eigen::Vector3d(0.01, 0.01, 4.0)), 0.0);
  EXPECT_LT(far_map.occupancy(Eigen::Vector3d(0.01, 0.01, 2.9)), 0.5);
  EXPECT_GE(far_map.occupancy(Eigen::Vector3d(0.01, 0.01, 2.9)), 0.0);
  EXPECT_TRUE(far_map.occupiedVoxels().empty());
  // NaN points and a NaN pose are skipped.
  std::vector<float> nan_cloud(4 * w * h, NAN);
  EXPECT_EQ(map.insertCloud(view(nan_cloud, w, h), cam).valid_points, 0);
  Eigen::Isometry3d nan_pose = cam;
  nan_pose.translation().x() = NAN;
  EXPECT_EQ(map.insertCloud(view(near, w, h), nan_pose).valid_points, 0);
}

TEST(OccupancyMap, BoxesClearBoxAndBinaryRoundTrip)
{
  sp::OccupancyMap map;
  Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
  box.translation() = Eigen::Vector3d(1, 1, 1);
  box.linear() = yawRot(20.0);
  const int n = map.insertBox(box, Eigen::Vector3d(0.4, 0.2, 0.5));
  EXPECT_NEAR(n, 0.4 * 0.2 * 0.5 / 0.05 / 0.05 / 0.05, 60);
  EXPECT_GT(map.occupancy(Eigen::Vector3d(1, 1, 1)), 0.9);
  EXPECT_EQ(map.insertBox(box, Eigen::Vector3d(0, 1, 1)), 0);
  const std::size_t voxels = map.occupiedVoxels().size();
  EXPECT_GT(voxels, 0u);

  const std::string bt = map.toBinary();
  const sp::OccupancyMap copy = sp::OccupancyMap::fromBinary(bt, map.config());
  EXPECT_EQ(copy.occupiedVoxels().size(), voxels);
  EXPECT_GT(copy.occupancy(Eigen::Vector3d(1, 1, 1)), 0.5);
  sp::OccupancyMapConfig other;
  other.resolution = 0.1;
  try
  {
    sp::OccupancyMap::fromBinary(bt, other);
    ADD_FAILURE() << "other resolution accepted";
  }
  catch (const sp::ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sp::OccupancyMap::fromBinary("garbage", map.config()), sp::ConfigError);
  EXPECT_THROW(sp::OccupancyMap::fromBinary(bt.substr(0, 60), map.config()), sp::ConfigError);

  // Clearing the half x < 1 leaves the other half.
  map.clearBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.0, 2, 2));
  EXPECT_LT(map.occupancy(Eigen::Vector3d(0.9, 1, 1)), 0.5);
  EXPECT_GE(map.occupancy(Eigen::Vector3d(0.9, 1, 1)), 0.0);
  EXPECT_GT(map.occupancy(Eigen::Vector3d(1.1, 1, 1)), 0.9);
  sp::OccupancyMapConfig bad;
  bad.hit = 0.4;
  EXPECT_THROW(sp::OccupancyMap{bad}, sp::ConfigError);
}

// ------------------------------------------------------------------------------------------------ persistence
class MapStoreTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    dir_ = tempDir();
    map_.insertBox(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.4, 0.4, 0.4));
    for (int i = 0; i < 5; ++i) reg_.observe(obs(Eigen::Vector3d(1, 2, 1), 10.0, 100.0 + i, 0.01, "+x"));
    reg_.observe(obs(Eigen::Vector3d(4, 2, 1), 0.0, 104.0));
  }
  void TearDown() override
  {
    if (std::system(("rm -rf " + dir_).c_str()) != 0) ADD_FAILURE() << "cannot remove " << dir_;
  }
  std::string dir_;
  sp::OccupancyMap map_;
  sp::EnclosureRegistry reg_;
};

TEST_F(MapStoreTest, RoundTrip)
{
  const sp::SavedMapInfo info = sp::saveMap(dir_, "bay", map_, reg_, "map");
  EXPECT_EQ(info.enclosures, 2u);
  EXPECT_TRUE(sp::mapExists(dir_, "bay"));
  sp::OccupancyMap map;
  sp::EnclosureRegistry reg;
  sp::loadMap(dir_, "bay", &map, &reg);
  EXPECT_EQ(map.occupiedVoxels().size(), map_.occupiedVoxels().size());
  ASSERT_EQ(reg.enclosures().size(), 2u);
  EXPECT_EQ(reg.nextId(), reg_.nextId());
  for (std::size_t i = 0; i < 2; ++i)
  {
    const sp::Enclosure& a = reg_.enclosures()[i];
    const sp::Enclosure& b = reg.enclosures()[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.class_name, b.class_name);
    EXPECT_LT((a.position - b.position).norm(), 1e-12);
    EXPECT_LT((a.rotation - b.rotation).norm(), 1e-12);
    EXPECT_EQ(a.covariance, b.covariance);
    EXPECT_EQ(a.times_seen, b.times_seen);
    EXPECT_EQ(a.first_seen, b.first_seen);
    EXPECT_EQ(a.last_seen, b.last_seen);
    EXPECT_EQ(a.confirmed, b.confirmed);
    EXPECT_EQ(a.face_counts, b.face_counts);
  }
  // A second save is a new generation; the old tree is removed after the commit.
  const sp::SavedMapInfo second = sp::saveMap(dir_, "bay", map_, reg_, "map");
  EXPECT_NE(second.octree_path, info.octree_path);
  EXPECT_NE(::access(info.octree_path.c_str(), F_OK), 0);
}

TEST_F(MapStoreTest, InterruptedSaveLeavesThePreviousMapIntact)
{
  sp::saveMap(dir_, "bay", map_, reg_, "map");
  const std::string yaml_before = readAll(dir_ + "/bay.yaml");
  // Change the map, then "crash" between writing the new YAML and renaming it over the old one.
  sp::EnclosureRegistry changed = reg_;
  changed.clear();
  sp::OccupancyMap bigger;
  bigger.insertBox(Eigen::Isometry3d::Identity(), Eigen::Vector3d(2, 2, 2));
  EXPECT_THROW(sp::saveMap(dir_, "bay", bigger, changed, "map", [] { throw std::runtime_error("power cut"); }),
               std::runtime_error);
  EXPECT_EQ(readAll(dir_ + "/bay.yaml"), yaml_before);
  sp::OccupancyMap map;
  sp::EnclosureRegistry reg;
  sp::loadMap(dir_, "bay", &map, &reg);  // the previous map, whole
  EXPECT_EQ(reg.enclosures().size(), 2u);
  EXPECT_EQ(map.occupiedVoxels().size(), map_.occupiedVoxels().size());
  // The same for one file: a failure before the rename leaves the old content and no temporary file.
  const std::string f = dir_ + "/plain.txt";
  sp::writeFileAtomic(f, "old");
  EXPECT_THROW(sp::writeFileAtomic(f, "new", [] { throw std::runtime_error("kill"); }), std::runtime_error);
  EXPECT_EQ(readAll(f), "old");
  EXPECT_NE(::access((f + ".tmp").c_str(), F_OK), 0);
  // A later save succeeds and cleans the leftovers.
  sp::saveMap(dir_, "bay", bigger, changed, "map");
  sp::loadMap(dir_, "bay", &map, &reg);
  EXPECT_TRUE(reg.enclosures().empty());
}

TEST_F(MapStoreTest, CorruptFilesOrOtherResolutionLeaveTheCurrentMapUntouched)
{
  const sp::SavedMapInfo info = sp::saveMap(dir_, "bay", map_, reg_, "map");
  sp::OccupancyMap current;
  current.insertBox(Eigen::Isometry3d::Identity(), Eigen::Vector3d(1, 1, 1));
  sp::EnclosureRegistry current_reg;
  current_reg.observe(obs(Eigen::Vector3d(9, 9, 1)));
  const std::size_t voxels = current.occupiedVoxels().size();
  const auto expectUntouched = [&](const std::string& what)
  {
    try
    {
      sp::loadMap(dir_, "bay", &current, &current_reg);
      ADD_FAILURE() << what << ": loaded";
    }
    catch (const sp::ConfigError& e)
    {
      std::printf("  %-28s -> %s\n", what.c_str(), e.what());
    }
    EXPECT_EQ(current.occupiedVoxels().size(), voxels) << what;
    ASSERT_EQ(current_reg.enclosures().size(), 1u) << what;
    EXPECT_EQ(current_reg.enclosures()[0].position.x(), 9.0) << what;
  };
  // Other resolution.
  {
    sp::OccupancyMapConfig c;
    c.resolution = 0.1;
    sp::OccupancyMap coarse(c);
    sp::EnclosureRegistry r;
    coarse.insertBox(Eigen::Isometry3d::Identity(), Eigen::Vector3d(1, 1, 1));
    sp::saveMap(dir_, "coarse", coarse, r, "map");
    sp::OccupancyMap before_map;
    try
    {
      sp::loadMap(dir_, "coarse", &current, &current_reg);
      ADD_FAILURE() << "other resolution loaded";
    }
    catch (const sp::ConfigError& e)
    {
      EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos);
    }
    EXPECT_EQ(current.occupiedVoxels().size(), voxels);
  }
  const std::string bt = readAll(info.octree_path);
  // A flipped byte in the tree.
  {
    std::string broken = bt;
    broken[broken.size() / 2] ^= 0x5a;
    std::ofstream(info.octree_path, std::ios::binary) << broken;
    expectUntouched("flipped byte in .bt");
  }
  // A truncated tree.
  std::ofstream(info.octree_path, std::ios::binary) << bt.substr(0, bt.size() / 2);
  expectUntouched("truncated .bt");
  std::ofstream(info.octree_path, std::ios::binary) << bt;
  // A truncated / garbage YAML.
  const std::string yaml = readAll(dir_ + "/bay.yaml");
  std::ofstream(dir_ + "/bay.yaml") << yaml.substr(0, yaml.size() / 2);
  expectUntouched("truncated YAML");
  std::ofstream(dir_ + "/bay.yaml") << "{{{ not yaml";
  expectUntouched("garbage YAML");
  std::ofstream(dir_ + "/bay.yaml") << "format: something_else\n";
  expectUntouched("other format");
  std::ofstream(dir_ + "/bay.yaml") << yaml;
  // Missing map.
  try
  {
    sp::loadMap(dir_, "nothing_here", &current, &current_reg);
    ADD_FAILURE() << "missing map loaded";
  }
  catch (const sp::ConfigError&)
  {
  }
  sp::loadMap(dir_, "bay", &current, &current_reg);  // the restored file loads
  EXPECT_EQ(current_reg.enclosures().size(), 2u);
}

TEST(MapStore, RejectsNamesThatAreNotPlainFileNames)
{
  for (const char* bad : {"", "..", "../etc", "a/b", "/tmp/x", "a..b", ".hidden", "sp ace", "x\n"})
    EXPECT_FALSE(sp::checkMapName(bad).empty()) << "'" << bad << "'";
  for (const char* good : {"bay", "bay_2024-05-01", "row.v2"}) EXPECT_TRUE(sp::checkMapName(good).empty()) << good;
  sp::OccupancyMap map;
  sp::EnclosureRegistry reg;
  EXPECT_THROW(sp::saveMap("/tmp", "../evil", map, reg, "map"), sp::ConfigError);
  EXPECT_THROW(sp::loadMap("/tmp", "a/b", &map, &reg), sp::ConfigError);
}
