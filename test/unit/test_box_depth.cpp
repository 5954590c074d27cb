// BoxDepthEstimator and ProximityMonitor on synthetic organized clouds: both methods, the bad inputs
// (boxes outside or cut by the image, zero-size, NaN only, masks of another size), and the alert hysteresis.
#include "substation_perception/core/box_depth.h"
#include "substation_perception/core/config_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace core = substation_perception::core;

namespace
{
constexpr int kW = 160;
constexpr int kH = 120;
constexpr double kF = 150.0;

/// A fronto-parallel wall at depth `back` everywhere, and a nearer plane at `front` over the pixels of rect.
struct Synthetic
{
  std::vector<float> xyz = std::vector<float>(3 * kW * kH);
  std::vector<std::uint8_t> labels = std::vector<std::uint8_t>(kW * kH, 0);

  void fill(double back)
  {
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) set(u, v, back, 0);
  }
  void set(int u, int v, double z, std::uint8_t label)
  {
    float* p = &xyz[3 * (v * kW + u)];
    p[0] = static_cast<float>((u - kW / 2.0) / kF * z);
    p[1] = static_cast<float>((v - kH / 2.0) / kF * z);
    p[2] = static_cast<float>(z);
    labels[v * kW + u] = label;
  }
  void rect(int u0, int v0, int u1, int v1, double z, std::uint8_t label)
  {
    for (int v = v0; v < v1; ++v)
      for (int u = u0; u < u1; ++u) set(u, v, z, label);
  }
  core::CloudView cloud() const
  {
    core::CloudView c;
    c.data = reinterpret_cast<const std::uint8_t*>(xyz.data());
    c.width = kW;
    c.height = kH;
    c.point_step = 12;
    c.row_step = 12 * kW;
    return c;
  }
  core::LabelView mask(int width = kW, int height = kH) const
  {
    core::LabelView l;
    l.data = labels.data();
    l.width = width;
    l.height = height;
    l.step = width;
    l.bytes_per_pixel = 1;
    return l;
  }
};

core::Detection2D box(std::uint16_t id, int x, int y, int w, int h, const std::string& cls = "disconnector")
{
  core::Detection2D d;
  d.id = id;
  d.class_name = cls;
  d.roi_x = x;
  d.roi_y = y;
  d.roi_width = w;
  d.roi_height = h;
  return d;
}

TEST(BoxDepthConfig, Validate)
{
  core::BoxDepthConfig c;
  EXPECT_EQ(c.validate(), "");
  c.downsample = 0;
  EXPECT_NE(c.validate().find("downsample"), std::string::npos);
  c = core::BoxDepthConfig();
  c.center_rate = 1.5;
  EXPECT_NE(c.validate().find("center_rate"), std::string::npos);
  c = core::BoxDepthConfig();
  c.nearest_fraction = 0.0;
  EXPECT_THROW(core::BoxDepthEstimator e(c), core::ConfigError);
  core::ProximityConfig p;
  p.clearance["transformer"] = -1.0;
  EXPECT_THROW(core::ProximityMonitor m(p), core::ConfigError);
}

TEST(BoxDepth, PaperMethodAveragesTheNearestPoints)
{
  Synthetic s;
  s.fill(3.0);
  s.rect(40, 30, 120, 90, 2.0, 1);
  core::BoxDepthConfig c;
  c.method = core::DepthMethod::kPaper;
  core::BoxDepthEstimator paper(c);
  const core::DepthResult r = paper.estimateOne(s.cloud(), nullptr, box(1, 40, 30, 80, 60));
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.status, core::DepthStatus::kOk);
  // Central 70 % of 80 x 60 = 56 x 42 points, the nearest 10 % of them.
  EXPECT_EQ(r.n_points, static_cast<int>(std::ceil(0.1 * 56 * 42)));
  EXPECT_GT(r.distance, 2.0f);
  EXPECT_LT(r.distance, 2.01f);  // the nearest points lie at the box centre
  c.downsample = 8;
  paper.setConfig(c);
  EXPECT_EQ(paper.estimateOne(s.cloud(), nullptr, box(1, 40, 30, 80, 60)).n_points, 7 * 6 / 10 + 1);
}

TEST(BoxDepth, RobustIgnoresANearerOccluderInTheBox)
{
  Synthetic s;
  s.fill(4.0);
  s.rect(20, 20, 140, 100, 3.0, 1);  // the object fills its box
  s.rect(50, 20, 75, 100, 1.5, 2);   // a post in front of it, 25 of its 120 columns
  const core::Detection2D object = box(1, 20, 20, 120, 80, "circuit_breaker");
  core::BoxDepthConfig c;
  c.use_masks = false;
  core::BoxDepthEstimator robust(c);
  const core::DepthResult r = robust.estimateOne(s.cloud(), nullptr, object);
  ASSERT_TRUE(r.valid);
  EXPECT_FALSE(r.used_mask);
  EXPECT_NEAR(r.position.z(), 3.0, 1e-4);
  EXPECT_LT(r.spread, 0.1f);  // the wall's ranges over the box, not the post's
  c.method = core::DepthMethod::kPaper;
  core::BoxDepthEstimator paper(c);
  EXPECT_NEAR(paper.estimateOne(s.cloud(), nullptr, object).position.z(), 1.5, 1e-4);  // the paper's failure

  // With the mask only the object's own pixels count, the whole box.
  core::BoxDepthEstimator masked((core::BoxDepthConfig()));
  const core::LabelView mask = s.mask();
  const core::DepthResult m = masked.estimateOne(s.cloud(), &mask, object);
  EXPECT_TRUE(m.used_mask);
  EXPECT_EQ(m.n_points, 120 * 80 - 25 * 80);  // every mask pixel: one connected layer
  EXPECT_NEAR(m.position.z(), 3.0, 1e-4);
}

TEST(BoxDepth, BadInputsAreFlaggedAndTheOthersStillComputed)
{
  Synthetic s;
  s.fill(2.5);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 10; v < 40; ++v)
    for (int u = 10; u < 40; ++u)
    {
      float* p = &s.xyz[3 * (v * kW + u)];
      p[0] = p[1] = p[2] = nan;
    }
  for (int u = 100; u < 110; ++u) s.xyz[3 * (50 * kW + u)] = std::numeric_limits<float>::infinity();
  std::vector<core::Detection2D> d = {
      box(1, 60, 40, 40, 40),                                    // ok
      box(2, -20, 50, 40, 30),                                   // cut by the left border
      box(3, 200, 10, 20, 20),                                   // wholly outside
      box(4, 70, 70, 0, 10),                                     // zero width
      box(5, 10, 10, 30, 30),                                    // NaN only
      box(6, -1000000000, -1000000000, 2000000000, 2000000000),  // huge: clipped to the image, no overflow
      box(7, 95, 45, 20, 10),                                    // some +inf points: skipped
  };
  core::BoxDepthEstimator robust((core::BoxDepthConfig()));
  const auto r = robust.estimate(s.cloud(), nullptr, d);
  ASSERT_EQ(r.size(), d.size());
  EXPECT_EQ(r[0].status, core::DepthStatus::kOk);
  EXPECT_NEAR(r[0].position.z(), 2.5, 1e-4);
  EXPECT_EQ(r[1].status, core::DepthStatus::kClipped);
  EXPECT_TRUE(r[1].valid);
  EXPECT_EQ(r[2].status, core::DepthStatus::kOutsideImage);
  EXPECT_FALSE(r[2].valid);
  EXPECT_EQ(r[3].status, core::DepthStatus::kZeroSize);
  EXPECT_EQ(r[4].status, core::DepthStatus::kNoValidPoints);
  EXPECT_FALSE(r[4].valid);
  EXPECT_EQ(r[5].status, core::DepthStatus::kClipped);
  EXPECT_EQ(r[6].status, core::DepthStatus::kOk);
  EXPECT_TRUE(std::isfinite(r[6].distance));
  EXPECT_STREQ(core::toString(r[4].status), "no_valid_points");

  // A mask of another size is ignored: box estimate, flagged. A mask without the id: box estimate, flagged.
  const core::LabelView wrong = s.mask(kW / 2, kH);
  const core::DepthResult w = robust.estimateOne(s.cloud(), &wrong, d[0]);
  EXPECT_EQ(w.status, core::DepthStatus::kMaskSizeMismatch);
  EXPECT_TRUE(w.valid);
  EXPECT_FALSE(w.used_mask);
  const core::LabelView empty = s.mask();
  const core::DepthResult e = robust.estimateOne(s.cloud(), &empty, d[0]);
  EXPECT_EQ(e.status, core::DepthStatus::kMaskEmpty);
  EXPECT_TRUE(e.valid);
}

TEST(ProximityMonitor, HysteresisPerIdAndClass)
{
  core::ProximityConfig c;
  c.clearance["disconnector"] = 1.5;
  c.hysteresis = 0.2;
  c.max_missed_frames = 3;
  core::ProximityMonitor monitor(c);
  EXPECT_EQ(monitor.clearanceOf("disconnector"), 1.5);
  EXPECT_EQ(monitor.clearanceOf("trench"), 0.0);
  const std::vector<core::Detection2D> d = {box(1, 0, 0, 1, 1, "disconnector"), box(2, 0, 0, 1, 1, "trench")};
  auto frame = [&](float distance)
  {
    std::vector<core::DepthResult> r(2);
    for (auto& x : r)
    {
      x.valid = true;
      x.distance = distance;
    }
    return monitor.update(d, r);
  };
  EXPECT_TRUE(frame(2.0f).empty());
  auto e = frame(1.45f);
  ASSERT_EQ(e.size(), 1u);  // the trench has no clearance
  EXPECT_TRUE(e[0].active);
  EXPECT_EQ(e[0].id, 1);
  EXPECT_TRUE(frame(1.6f).empty());  // inside the hysteresis band: still active, no event
  EXPECT_TRUE(frame(1.4f).empty());
  EXPECT_TRUE(monitor.active(1, "disconnector"));
  e = frame(1.75f);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_FALSE(e[0].active);
  EXPECT_FALSE(monitor.active(1, "disconnector"));
  // An invalid result keeps the state; an object unseen for max_missed_frames is forgotten (alert cleared).
  frame(1.0f);
  std::vector<core::DepthResult> invalid(2);
  EXPECT_TRUE(monitor.update(d, invalid).empty());
  EXPECT_TRUE(monitor.active(1, "disconnector"));
  EXPECT_TRUE(monitor.update({}, {}).empty());
  EXPECT_TRUE(monitor.update({}, {}).empty());
  e = monitor.update({}, {});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_TRUE(e[0].lost);
  EXPECT_FALSE(e[0].active);
}

}  // namespace
