// The simulated camera's depth-noise model: statistics, invalid pixels, flying pixels, determinism.
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

namespace core = substation_perception::core;

namespace
{
/// Catalog box with label `id`, centre `centre`, no rotation.
core::SceneObject box(const Eigen::Vector3d& dims, const Eigen::Vector3d& centre, std::uint16_t id)
{
  core::SceneObject o;
  o.class_name = id > 0 ? "cabinet" : "wall";
  o.dimensions = dims;
  o.T_map_object.translation() = centre;
  o.instance_id = id;
  return o;
}

/// A wall facing a camera at the origin that looks along map +x; its face is at distance d and fills the image.
core::Scene frontalWall(double d)
{
  core::Scene scene;
  scene.has_floor = false;
  scene.objects.push_back(box(Eigen::Vector3d(0.2, 40.0, 40.0), Eigen::Vector3d(d + 0.1, 0, 0), 0));
  return scene;
}

/// Only the Gaussian part of the noise, nothing made invalid but by range and incidence.
core::DepthNoiseModel gaussianOnly()
{
  core::DepthNoiseModel noise;
  noise.dropout_probability = 0.0;
  noise.flying_pixel_probability = 0.0;
  noise.max_range_m = 10.0;
  return noise;
}

const Eigen::Isometry3d kCamera = core::opticalPose(core::CameraKeyframe{0.0, Eigen::Vector3d::Zero(), 0.0, 0.0, 0.0});

struct Cloud
{
  Cloud(const core::SceneRenderer& renderer, std::uint64_t frame = 0, const Eigen::Isometry3d& T_map_cam = kCamera)
    : K(renderer.intrinsics()),
      points(4 * static_cast<std::size_t>(K.width) * K.height),
      labels(static_cast<std::size_t>(K.width) * K.height)
  {
    renderer.render(T_map_cam, frame, core::FrameBuffers{points.data(), nullptr, labels.data()});
  }
  std::size_t size() const { return labels.size(); }
  float z(std::size_t i) const { return points[4 * i + 2]; }
  float z(int u, int v) const { return z(static_cast<std::size_t>(v) * K.width + u); }
  int invalid() const
  {
    int n = 0;
    for (std::size_t i = 0; i < size(); ++i) n += std::isnan(z(i));
    return n;
  }
  core::CameraIntrinsics K;
  std::vector<float> points;
  std::vector<std::uint16_t> labels;
};
}  // namespace

TEST(SimNoise, SigmaGrowsWithTheSquareOfDepth)
{
  const core::DepthNoiseModel noise;
  EXPECT_DOUBLE_EQ(noise.sigma(2.0, 615.0), 4.0 * 0.08 / (615.0 * 0.05));
  EXPECT_DOUBLE_EQ(noise.sigma(4.0, 615.0), 4.0 * noise.sigma(2.0, 615.0));
  EXPECT_TRUE(noise.validate().empty());
}

TEST(SimNoise, DepthStatisticsMatchTheModelAtSeveralDepths)
{
  const core::CameraIntrinsics K;
  for (const double d : {1.0, 2.0, 4.0})
  {
    for (const std::uint64_t seed : {1u, 2u, 3u})
    {
      const core::SceneRenderer renderer(frontalWall(d), K, gaussianOnly(), seed);
      const Cloud cloud(renderer, 5);
      double sum = 0.0, sum_sq = 0.0;
      int within_one_sigma = 0;
      const double sigma = gaussianOnly().sigma(d, K.fx);
      for (std::size_t i = 0; i < cloud.size(); ++i)
      {
        const double e = cloud.z(i) - d;
        ASSERT_TRUE(std::isfinite(e)) << "pixel " << i << " invalid at d = " << d << ", seed " << seed;
        sum += e;
        sum_sq += e * e;
        within_one_sigma += std::abs(e) <= sigma;
      }
      const double n = static_cast<double>(cloud.size());
      const double mean = sum / n;
      const double std_dev = std::sqrt(sum_sq / n - mean * mean);
      EXPECT_NEAR(std_dev / sigma, 1.0, 0.05) << "d = " << d << ", seed " << seed;
      EXPECT_NEAR(mean, 0.0, 5.0 * sigma / std::sqrt(n)) << "d = " << d << ", seed " << seed;
      EXPECT_NEAR(within_one_sigma / n, 0.6827, 0.005) << "d = " << d << ", seed " << seed << ": not Gaussian";
    }
  }
}

TEST(SimNoise, NoiseIsAlongTheRay)
{
  const core::CameraIntrinsics K;
  const core::SceneRenderer renderer(frontalWall(2.0), K, gaussianOnly(), 9);
  const Cloud cloud(renderer);
  for (int v = 0; v < K.height; v += 37)
    for (int u = 0; u < K.width; u += 41)
    {
      const float* p = &cloud.points[4 * (static_cast<std::size_t>(v) * K.width + u)];
      EXPECT_NEAR(p[0] / p[2], (u - K.cx) / K.fx, 1e-6) << u << "," << v;
      EXPECT_NEAR(p[1] / p[2], (v - K.cy) / K.fy, 1e-6) << u << "," << v;
    }
}

TEST(SimNoise, DisabledNoiseGivesTheExactDepth)
{
  core::DepthNoiseModel noise;
  noise.enabled = false;
  const core::SceneRenderer renderer(frontalWall(3.0), core::CameraIntrinsics(), noise);
  const Cloud cloud(renderer);
  for (std::size_t i = 0; i < cloud.size(); ++i) ASSERT_FLOAT_EQ(cloud.z(i), 3.0f) << i;
}

TEST(SimNoise, RangeLimitsInvalidatePixels)
{
  const core::CameraIntrinsics K;
  const core::DepthNoiseModel noise = gaussianOnly();  // valid between 0.2 and 10 m
  const int n = K.width * K.height;
  EXPECT_EQ(Cloud(core::SceneRenderer(frontalWall(10.5), K, noise)).invalid(), n) << "beyond max range";
  EXPECT_EQ(Cloud(core::SceneRenderer(frontalWall(9.5), K, noise)).invalid(), 0);
  EXPECT_EQ(Cloud(core::SceneRenderer(frontalWall(0.15), K, noise)).invalid(), n) << "nearer than min range";
  // A far wall still carries its label where its depth is invalid.
  core::Scene scene = frontalWall(12.0);
  scene.objects[0].instance_id = 3;
  const Cloud far(core::SceneRenderer(scene, K, noise));
  EXPECT_EQ(far.invalid(), n);
  EXPECT_EQ(far.labels[1000], 3);
}

TEST(SimNoise, GrazingAnglesAreInvalid)
{
  // The floor seen by a level camera 1 m above it: the incidence angle is 90 degrees minus the ray's
  // depression, so the rows just below the horizon are beyond max_incidence_deg.
  core::Scene scene;
  scene.floor_height = -1.0;
  core::DepthNoiseModel noise = gaussianOnly();
  noise.max_range_m = 100.0;
  noise.max_incidence_deg = 80.0;
  const core::CameraIntrinsics K;
  const core::SceneRenderer renderer(scene, K, noise, 4);
  const Cloud cloud(renderer);
  int grazing = 0, steep = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; u += 8)
    {
      const Eigen::Vector3d ray = K.ray(u, v).normalized();
      if (ray.y() <= 0.0)  // at or above the horizon: no floor
      {
        EXPECT_TRUE(std::isnan(cloud.z(u, v)));
        continue;
      }
      const double incidence_deg = std::acos(ray.y()) * 180.0 / M_PI;  // floor normal = optical -y
      if (incidence_deg > 80.5)
      {
        EXPECT_TRUE(std::isnan(cloud.z(u, v))) << u << "," << v << " at " << incidence_deg << " deg";
        ++grazing;
      }
      else if (incidence_deg < 79.5)
      {
        EXPECT_FALSE(std::isnan(cloud.z(u, v))) << u << "," << v << " at " << incidence_deg << " deg";
        ++steep;
      }
    }
  EXPECT_GT(grazing, 1000);
  EXPECT_GT(steep, 1000);
}

TEST(SimNoise, RandomDropoutHasTheConfiguredRate)
{
  core::DepthNoiseModel noise = gaussianOnly();
  noise.dropout_probability = 0.1;
  const core::SceneRenderer renderer(frontalWall(2.0), core::CameraIntrinsics(), noise, 11);
  const Cloud cloud(renderer, 2);
  EXPECT_NEAR(cloud.invalid() / static_cast<double>(cloud.size()), 0.1, 0.003) << "seed 11";
}

TEST(SimNoise, FlyingPixelsAppearAtDepthEdges)
{
  // A 1 m box whose face is at 1.75 m in front of the wall at 4 m.
  core::Scene scene = frontalWall(4.0);
  scene.objects.push_back(box(Eigen::Vector3d(0.5, 1.0, 1.0), Eigen::Vector3d(2.0, 0, 0), 1));
  const core::CameraIntrinsics K;
  core::DepthNoiseModel noise = gaussianOnly();
  noise.disparity_sigma_px = 0.0;  // depths are exact unless a pixel flies
  const auto between = [](const Cloud& c)
  {
    int n = 0;
    for (std::size_t i = 0; i < c.size(); ++i) n += c.z(i) > 1.76f && c.z(i) < 3.99f;
    return n;
  };
  EXPECT_EQ(between(Cloud(core::SceneRenderer(scene, K, noise))), 0);

  // Edge pixels: a 4-neighbour differs by more than edge_jump_m (here the box silhouette, both sides).
  const Cloud exact(core::SceneRenderer(scene, K, noise));
  std::vector<bool> edge(exact.size(), false);
  int edges = 0;
  for (int v = 1; v + 1 < K.height; ++v)
    for (int u = 1; u + 1 < K.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t>(v) * K.width + u;
      for (const std::size_t j : {i - 1, i + 1, i - K.width, i + K.width})
        if (std::abs(exact.z(j) - exact.z(i)) > noise.edge_jump_m) edge[i] = true;
      edges += edge[i];
    }
  ASSERT_GT(edges, 500);

  noise.flying_pixel_probability = 1.0;
  const Cloud all(core::SceneRenderer(scene, K, noise, 3));
  int flew = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
  {
    const bool blended = all.z(i) > 1.7501f && all.z(i) < 3.9999f;
    if (blended)
    {
      EXPECT_TRUE(edge[i]) << "pixel " << i << " flew but is not on an edge";
    }
    flew += blended;
    EXPECT_EQ(all.labels[i], exact.labels[i]) << "flying pixels keep their label";
  }
  EXPECT_GT(flew, edges * 9 / 10) << "seed 3";

  noise.flying_pixel_probability = 0.5;
  const int half = between(Cloud(core::SceneRenderer(scene, K, noise, 3)));
  EXPECT_NEAR(half / static_cast<double>(edges), 0.5, 0.1) << "seed 3";
}

TEST(SimNoise, EdgesAgainstNoReturnGiveNoneNotAFarDepth)
{
  // A cabinet on a floor seen from 1.2 m high: above it nothing, beside it the floor runs out beyond max_range.
  // An edge pixel there has no second surface to mix with: it gives no return (NaN), never a depth out of range
  // (the first model mixed it with the floor at the horizon, up to 3.7e6 m). Edges against the floor in range
  // still blend.
  core::Scene scene;
  scene.objects.push_back(box(Eigen::Vector3d(0.8, 0.6, 2.0), Eigen::Vector3d(3.0, 0, 1.0), 1));
  const Eigen::Isometry3d T = core::opticalPose(core::CameraKeyframe());  // at 1.2 m, looking along +x
  const core::CameraIntrinsics K;
  core::DepthNoiseModel noise = gaussianOnly();
  noise.disparity_sigma_px = 0.0;
  noise.max_range_m = 8.0;
  const Cloud exact(core::SceneRenderer(scene, K, noise), 0, T);
  noise.flying_pixel_probability = 1.0;
  const Cloud flying(core::SceneRenderer(scene, K, noise, 5), 0, T);
  int out_of_range = 0, blended = 0, dropped = 0;
  for (std::size_t i = 0; i < flying.size(); ++i)
  {
    const float z = flying.z(i), z0 = exact.z(i);
    if (std::isfinite(z) && (z < noise.min_range_m || z > noise.max_range_m)) ++out_of_range;
    if (!std::isfinite(z0)) continue;
    if (!std::isfinite(z))
      ++dropped;
    else if (std::abs(z - z0) > 1e-4f)
      ++blended;
  }
  std::printf("edge pixels: %d blended, %d dropped next to no return, %d out of range\n", blended, dropped,
              out_of_range);
  EXPECT_EQ(out_of_range, 0);
  EXPECT_GT(dropped, 100) << "the cabinet's top and the far floor's edge";
  EXPECT_GT(blended, 100) << "the cabinet's sides against the floor in range";
}

TEST(SimNoise, DeterministicForSeedAndFrame)
{
  core::Scene scene = frontalWall(3.0);
  scene.objects.push_back(box(Eigen::Vector3d(0.5, 1.0, 1.0), Eigen::Vector3d(2.0, 0.3, 0.2), 1));
  const core::CameraIntrinsics K;
  const core::DepthNoiseModel noise;  // every noise source on
  const core::SceneRenderer a(scene, K, noise, 42);
  const core::SceneRenderer b(scene, K, noise, 42);
  const core::SceneRenderer other_seed(scene, K, noise, 43);
  const Cloud a7(a, 7);
  const Cloud a7_again(a, 7);
  const Cloud b7(b, 7);
  const std::size_t bytes = a7.points.size() * sizeof(float);
  EXPECT_EQ(std::memcmp(a7.points.data(), a7_again.points.data(), bytes), 0) << "same renderer, same frame";
  EXPECT_EQ(std::memcmp(a7.points.data(), b7.points.data(), bytes), 0) << "same seed, another renderer";
  EXPECT_NE(std::memcmp(a7.points.data(), Cloud(other_seed, 7).points.data(), bytes), 0) << "seed 43 vs 42";
  EXPECT_NE(std::memcmp(a7.points.data(), Cloud(a, 8).points.data(), bytes), 0) << "frame 8 vs 7";
  EXPECT_EQ(a7.labels, Cloud(other_seed, 8).labels) << "labels are noise-free";
}
