// BoxDepthEstimator and ProximityMonitor on synthetic organized clouds: both methods, the bad inputs
// (boxes outside or cut by the image, zero-size, NaN only, masks of another size), and the alert hysteresis.
#include "substation_perception/common/config_error.h"
#include "substation_perception/depth/box_depth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace core = substation_perception::core;

// The BoxDepthEstimator of before the in-place passes: the reference that they must reproduce.
namespace box_depth_reference
{
using namespace substation_perception::core;

namespace detail
{
constexpr int kBins = 1024;

/// Pixel rectangle [u0, u1) x [v0, v1).
struct Rect
{
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
};

/// The central `rate` of a rectangle (at least one pixel each way).
inline Rect central(const Rect& r, double rate)
{
  Rect c;
  const int w = std::max(1, static_cast<int>(std::lround(rate * r.width())));
  const int h = std::max(1, static_cast<int>(std::lround(rate * r.height())));
  c.u0 = r.u0 + (r.width() - w) / 2;
  c.v0 = r.v0 + (r.height() - h) / 2;
  c.u1 = c.u0 + w;
  c.v1 = c.v0 + h;
  return c;
}

inline void readPoint(const CloudView& cloud, const std::uint8_t* row, int u, float* x, float* y, float* z)
{
  const std::uint8_t* p = row + static_cast<std::size_t>(u) * cloud.point_step;
  std::memcpy(x, p + cloud.x_offset, sizeof(float));
  std::memcpy(y, p + cloud.y_offset, sizeof(float));
  std::memcpy(z, p + cloud.z_offset, sizeof(float));
}

/// Mean range, centroid and range standard deviation of the samples with lo <= r <= hi.
/// Mean range (or, with median, the median range from a fine histogram: no sort), centroid and range
/// standard deviation of the samples with lo <= r <= hi.
template <typename Sample>
inline void accumulate(const Sample* s, int n, float lo, float hi, int max_count, DepthResult* out, bool median = false)
{
  constexpr int kFine = 1024;
  std::uint32_t fine[kFine];
  if (median) std::fill(fine, fine + kFine, 0u);
  const float fine_scale = hi > lo ? kFine / (hi - lo) : 0.0f;
  double sx = 0.0, sy = 0.0, sz = 0.0, sr = 0.0, srr = 0.0;
  int count = 0;
  for (int i = 0; i < n && count < max_count; ++i)
  {
    const float r = s[i].r;
    if (r < lo || r > hi) continue;
    sx += s[i].x;
    sy += s[i].y;
    sz += s[i].z;
    sr += r;
    srr += static_cast<double>(r) * r;
    if (median) ++fine[std::min(kFine - 1, static_cast<int>((r - lo) * fine_scale))];
    ++count;
  }
  out->n_points = count;
  if (count == 0) return;
  const double inv = 1.0 / count;
  out->position =
      Eigen::Vector3f(static_cast<float>(sx * inv), static_cast<float>(sy * inv), static_cast<float>(sz * inv));
  const double mean = sr * inv;
  out->distance = static_cast<float>(mean);
  out->spread = static_cast<float>(std::sqrt(std::max(0.0, srr * inv - mean * mean)));
  if (median && fine_scale > 0.0f)
  {
    // The bin holding the middle point, interpolated inside it.
    const double half = 0.5 * count;
    double below = 0.0;
    int b = 0;
    while (b + 1 < kFine && below + fine[b] < half) below += fine[b++];
    const double within = fine[b] > 0 ? (half - below) / fine[b] : 0.5;
    out->distance = static_cast<float>(lo + (b + within) / fine_scale);
  }
}
}  // namespace detail
using namespace detail;

/// The straightforward implementation (gather the finite points of the box into an array of structs, then
/// histogram and accumulate over the array) that the estimator's in-place passes must reproduce.
class ReferenceEstimator
{
public:
  explicit ReferenceEstimator(const BoxDepthConfig& config) : config_(config) {}
  DepthResult estimateOne(const CloudView& cloud, const LabelView* labels, const Detection2D& detection);

private:
  struct Sample
  {
    float x, y, z, r;
  };
  void paper(const Sample* s, int n, DepthResult* out);
  void robust(const Sample* s, const std::uint8_t* weight, int n, DepthResult* out);

  BoxDepthConfig config_;
  bool mask_layer_ = false;
  std::vector<Sample> samples_;
  std::vector<std::uint8_t> weights_;
  std::vector<float> ranges_;
};

DepthResult ReferenceEstimator::estimateOne(const CloudView& cloud, const LabelView* labels, const Detection2D& d)
{
  DepthResult out;
  if (d.roi_width <= 0 || d.roi_height <= 0)
  {
    out.status = DepthStatus::kZeroSize;
    return out;
  }
  // 64-bit so a huge ROI cannot overflow before it is clipped.
  const long long bu1 = static_cast<long long>(d.roi_x) + d.roi_width;
  const long long bv1 = static_cast<long long>(d.roi_y) + d.roi_height;
  Rect box;
  box.u0 = std::max(0, d.roi_x);
  box.v0 = std::max(0, d.roi_y);
  box.u1 = static_cast<int>(std::min<long long>(cloud.width, bu1));
  box.v1 = static_cast<int>(std::min<long long>(cloud.height, bv1));
  if (box.width() <= 0 || box.height() <= 0)
  {
    out.status = DepthStatus::kOutsideImage;
    return out;
  }
  const bool clipped = box.u0 != d.roi_x || box.v0 != d.roi_y || box.u1 != bu1 || box.v1 != bv1;
  DepthStatus flag = clipped ? DepthStatus::kClipped : DepthStatus::kOk;

  const bool robust = config_.method == DepthMethod::kRobust;
  bool mask = false;
  if (robust && config_.use_masks && labels != nullptr && labels->data != nullptr)
  {
    if (labels->width != cloud.width || labels->height != cloud.height)
    {
      flag = DepthStatus::kMaskSizeMismatch;
    }
    else
    {
      for (int v = box.v0; v < box.v1 && !mask; v += config_.downsample)
        for (int u = box.u0; u < box.u1; u += config_.downsample)
          if (labels->at(u, v) == d.id)
          {
            mask = true;
            break;
          }
      if (!mask) flag = DepthStatus::kMaskEmpty;
    }
  }

  // Gather the finite points of the box into the scratch buffers (grown, never shrunk). The paper's method
  // samples its central region only; the robust one samples the whole box but builds its histogram from the
  // central region, the inner half counting more (the object fills it; occluders and floor less so).
  const Rect center = central(box, config_.center_rate);
  const Rect region = (mask || robust) ? box : center;
  const Rect inner = central(center, 0.5);
  const int ds = config_.downsample;
  const std::size_t capacity = static_cast<std::size_t>((region.width() + ds - 1) / ds) *
                               static_cast<std::size_t>((region.height() + ds - 1) / ds);
  if (samples_.size() < capacity)
  {
    samples_.resize(capacity);
    weights_.resize(capacity);
  }
  int n = 0;
  for (int v = region.v0; v < region.v1; v += ds)
  {
    const std::uint8_t* row = cloud.data + static_cast<std::size_t>(v) * cloud.row_step;
    const bool center_row = v >= center.v0 && v < center.v1;
    const bool inner_row = v >= inner.v0 && v < inner.v1;
    for (int u = region.u0; u < region.u1; u += ds)
    {
      if (mask && labels->at(u, v) != d.id) continue;
      float x, y, z;
      readPoint(cloud, row, u, &x, &y, &z);
      const float r = std::sqrt(x * x + y * y + z * z);
      if (!(r < std::numeric_limits<float>::infinity())) continue;  // a coordinate NaN or Inf, or r beyond float
      if (!(z > 0.0f)) continue;                                    // 0, 0, 0: realsense's "no return"
      Sample& s = samples_[n];
      s.x = x;
      s.y = y;
      s.z = z;
      s.r = r;
      if (mask)
        weights_[n] = 1;
      else
        weights_[n] =
            (inner_row && u >= inner.u0 && u < inner.u1) ? 3 : (center_row && u >= center.u0 && u < center.u1);
      ++n;
    }
  }
  out.used_mask = mask;
  if (n < config_.min_points)
  {
    out.status = DepthStatus::kNoValidPoints;
    out.n_points = n;
    return out;
  }
  mask_layer_ = mask;
  if (robust)
    this->robust(samples_.data(), weights_.data(), n, &out);
  else
    paper(samples_.data(), n, &out);
  out.status = out.n_points > 0 ? flag : DepthStatus::kNoValidPoints;
  out.valid = out.status != DepthStatus::kNoValidPoints;
  return out;
}

inline void ReferenceEstimator::paper(const Sample* s, int n, DepthResult* out)
{
  if (ranges_.size() < static_cast<std::size_t>(n)) ranges_.resize(n);
  for (int i = 0; i < n; ++i) ranges_[i] = s[i].r;
  const int k = std::max(1, std::min(n, static_cast<int>(std::ceil(config_.nearest_fraction * n))));
  std::nth_element(ranges_.begin(), ranges_.begin() + (k - 1), ranges_.begin() + n);
  const float threshold = ranges_[k - 1];
  // Points below the k-th range are all in; ties at it fill up to k.
  accumulate(s, n, 0.0f, threshold, k, out);
}

inline void ReferenceEstimator::robust(const Sample* s, const std::uint8_t* weight, int n, DepthResult* out)
{
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  for (int i = 0; i < n; ++i)
  {
    if (weight[i] == 0) continue;
    lo = std::min(lo, s[i].r);
    hi = std::max(hi, s[i].r);
  }
  if (hi < lo) return;  // nothing in the central region: no estimate
  // Bins of bin_width from lo, 1024 at most: farther samples overflow.
  const float width = static_cast<float>(config_.bin_width);
  const float inv_width = 1.0f / width;
  const float span = (hi - lo) * inv_width;
  const bool overflow = !(span < static_cast<float>(kBins));
  const int bins = overflow ? kBins : static_cast<int>(span) + 1;
  // With a mask, n / 8 sub-bins in all (256 to 2048) that give the median too.
  const int sub = mask_layer_ ? std::max(1, std::min(2048, std::max(256, n / 8)) / bins) : 1;
  const float scale = inv_width * static_cast<float>(sub);
  const int top = overflow ? kBins * sub : bins * sub - 1;  // top itself: the overflow
  std::vector<std::uint32_t> f(top + 1, 0u);
  for (int i = 0; i < n; ++i)
    if (weight[i] != 0) f[static_cast<int>(std::min(static_cast<float>(top), (s[i].r - lo) * scale))] += weight[i];
  float hist[kBins + 4] = {0.0f};
  float* h = hist + 2;  // two empty bins either side for the smoothing kernel
  for (int b = 0; b < bins; ++b)
    for (int k = b * sub; k < (b + 1) * sub; ++k) h[b] += static_cast<float>(f[k]);
  // Up to the farthest sample in range (with an overflow the bins go on, empty, beyond it).
  int used = bins;
  while (used > 1 && h[used - 1] == 0.0f) --used;
  float smooth[kBins] = {0.0f};
  int peak = 0;
  for (int b = 0; b < used; ++b)
  {
    smooth[b] = h[b - 2] + 2.0f * h[b - 1] + 3.0f * h[b] + 2.0f * h[b + 1] + h[b + 2];
    if (smooth[b] > smooth[peak]) peak = b;
  }
  // The layer around the mode: bins until the smoothed density drops below layer_fraction of the peak.
  // With a mask every pixel is the object's: keep its whole surface (a side face seen at a grazing angle
  // spreads thinly over many bins) and drop only what an empty gap separates (flying pixels, bleed).
  const float floor_value = mask_layer_ ? 0.5f : static_cast<float>(config_.layer_fraction) * smooth[peak];
  int b0 = peak, b1 = peak;
  while (b0 > 0 && smooth[b0 - 1] >= floor_value) --b0;
  while (b1 + 1 < used && smooth[b1 + 1] >= floor_value) ++b1;
  // The median from the sub-bins when at least 256 of them split the layer, else from a fine histogram.
  const bool sub_median = mask_layer_ && (b1 + 1 - b0) * sub >= 256;
  accumulate(s, n, lo + b0 * width, lo + (b1 + 1) * width, n, out, !sub_median);
  if (!sub_median || out->n_points == 0) return;
  // The median from the layer's sub-bins: the one that holds the middle sample, interpolated inside it.
  double total = 0.0;
  for (int k = b0 * sub; k < (b1 + 1) * sub; ++k) total += f[k];
  double below = 0.0;
  int k = b0 * sub;
  while (k + 1 < (b1 + 1) * sub && below + f[k] < 0.5 * total) below += f[k++];
  out->distance = static_cast<float>(lo + (k + (f[k] > 0 ? (0.5 * total - below) / f[k] : 0.5)) / scale);
}

}  // namespace box_depth_reference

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

TEST(BoxDepth, AFarOutlierDoesNotMergeTheObjectWithItsBackground)
{
  // One sample far behind (a reflection, a flying pixel; the last: a range beyond float, invalid). The
  // bins used to widen until 256 of them reached it, and the object and the wall 3 m behind it shared one
  // (or the median's fine bins became metres wide).
  Synthetic clean;
  clean.fill(6.0);
  clean.rect(40, 30, 120, 90, 3.0, 1);
  const core::Detection2D object = box(1, 30, 20, 100, 80);
  for (bool masks : {false, true})
  {
    core::BoxDepthConfig c;
    c.use_masks = masks;
    core::BoxDepthEstimator robust(c);
    const core::LabelView clean_mask = clean.mask();
    const core::DepthResult ref = robust.estimateOne(clean.cloud(), masks ? &clean_mask : nullptr, object);
    ASSERT_TRUE(ref.valid);
    ASSERT_GT(ref.n_points, 80 * 60 * 95 / 100);  // the plane (a few of its sparse far corners are not)
    for (double far : {30.0, 1e3, 3.7e6, 1e20})
    {
      Synthetic s = clean;
      s.set(80, 60, far, 1);  // on the box's centre line, inside the object's mask
      const core::LabelView mask = s.mask();
      const core::DepthResult r = robust.estimateOne(s.cloud(), masks ? &mask : nullptr, object);
      const std::string what = std::string(masks ? "mask" : "box") + " outlier at " + std::to_string(far) + " m";
      ASSERT_TRUE(r.valid) << what;
      EXPECT_EQ(r.n_points, ref.n_points - 1) << what;  // the centre sample is the outlier now
      EXPECT_NEAR(r.distance, ref.distance, 2e-4) << what;
      EXPECT_NEAR(r.position.z(), 3.0, 1e-4) << what;
      EXPECT_NEAR(r.spread, ref.spread, 1e-4) << what;
    }
  }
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

/// A random organized cloud in a byte buffer of any layout: planes at several depths with noise, NaN and Inf
/// dropouts, far outliers, optionally quantised ranges (ties), and a label image (8- or 16-bit) that mostly follows
/// them.
struct RandomCloud
{
  int width = 97, height = 73, point_step = 16, x_offset = 0, y_offset = 4, z_offset = 8, label_bytes = 2;
  std::vector<std::uint8_t> bytes, labels;

  void make(std::mt19937* rng, double quantum)
  {
    bytes.assign(static_cast<std::size_t>(width) * height * point_step + 3, 0xAB);  // + 3: odd row ends
    labels.assign(static_cast<std::size_t>(width) * height * label_bytes, 0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.01);
    struct Plane
    {
      int u0, v0, u1, v1;
      double z;
      std::uint16_t id;
    };
    std::vector<Plane> planes = {{0, 0, width, height, 5.0, 0}};
    for (std::uint16_t id = 1; id <= 5; ++id)
    {
      const int u0 = static_cast<int>(uni(*rng) * width), v0 = static_cast<int>(uni(*rng) * height);
      planes.push_back({u0, v0, u0 + 10 + static_cast<int>(uni(*rng) * 40), v0 + 8 + static_cast<int>(uni(*rng) * 30),
                        1.0 + 3.5 * uni(*rng), static_cast<std::uint16_t>(id == 5 ? 300 : id)});
    }
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u)
      {
        const Plane* top = &planes[0];
        for (const Plane& p : planes)
          if (u >= p.u0 && u < p.u1 && v >= p.v0 && v < p.v1 && p.z < top->z) top = &p;
        double z = top->z + noise(*rng) + 0.002 * (u - top->u0);
        if (quantum > 0.0) z = quantum * std::round(z / quantum);
        float xyz[3] = {static_cast<float>((u - width / 2.0) / 80.0 * z),
                        static_cast<float>((v - height / 2.0) / 80.0 * z), static_cast<float>(z)};
        const double drop = uni(*rng);
        if (drop < 0.04)
          xyz[static_cast<int>(drop * 75) % 3] = std::numeric_limits<float>::quiet_NaN();
        else if (drop < 0.05)
          xyz[static_cast<int>(drop * 300) % 3] = -std::numeric_limits<float>::infinity();
        else if (drop < 0.053)  // far outliers up to 5e6 m, and some whose range overflows float
          for (float& c : xyz) c *= drop < 0.0525 ? static_cast<float>(std::pow(10.0, 1.0 + 6.0 * uni(*rng))) : 1e20f;
        else if (drop < 0.063)  // realsense2_camera's ordered clouds mark no return as 0, 0, 0
          xyz[0] = xyz[1] = xyz[2] = 0.0f;
        std::uint8_t* p = bytes.data() + static_cast<std::size_t>(v * width + u) * point_step;
        std::memcpy(p + x_offset, &xyz[0], 4);
        std::memcpy(p + y_offset, &xyz[1], 4);
        std::memcpy(p + z_offset, &xyz[2], 4);
        std::uint16_t label = uni(*rng) < 0.03 ? static_cast<std::uint16_t>(1 + (u + v) % 5) : top->id;
        if (label_bytes == 1) label = static_cast<std::uint8_t>(label);
        std::memcpy(labels.data() + static_cast<std::size_t>(v * width + u) * label_bytes, &label, label_bytes);
      }
  }
  core::CloudView cloud() const
  {
    core::CloudView c;
    c.data = bytes.data();
    c.width = width;
    c.height = height;
    c.point_step = point_step;
    c.row_step = width * point_step;
    c.x_offset = x_offset;
    c.y_offset = y_offset;
    c.z_offset = z_offset;
    return c;
  }
  core::LabelView mask() const
  {
    core::LabelView l;
    l.data = labels.data();
    l.width = width;
    l.height = height;
    l.step = width * label_bytes;
    l.bytes_per_pixel = label_bytes;
    return l;
  }
};

void expectSame(const core::DepthResult& a, const core::DepthResult& ref, const std::string& what)
{
  EXPECT_EQ(a.status, ref.status) << what;
  EXPECT_EQ(a.valid, ref.valid) << what;
  EXPECT_EQ(a.used_mask, ref.used_mask) << what;
  EXPECT_EQ(a.n_points, ref.n_points) << what;
  // Only the order of the double sums differs.
  EXPECT_NEAR(a.distance, ref.distance, 1e-6f * (1.0f + std::abs(ref.distance))) << what;
  EXPECT_NEAR(a.spread, ref.spread, 1e-6f) << what;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.position[k], ref.position[k], 1e-6f) << what << " axis " << k;
}

TEST(BoxDepth, InPlacePassesGiveTheReferenceResults)
{
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-20, 110), size(-2, 70);
  struct Layout
  {
    int step, xo, yo, zo, label_bytes;
  };
  // The packed 16-byte layout (fast path) and others (generic path), 16- and 8-bit labels.
  const Layout layouts[] = {{16, 0, 4, 8, 2}, {16, 0, 4, 8, 1}, {12, 0, 4, 8, 2}, {20, 8, 0, 12, 1}, {16, 4, 8, 0, 2}};
  int compared = 0, valid = 0, masked = 0;
  for (const Layout& layout : layouts)
    for (double quantum : {0.0, 0.01})
    {
      RandomCloud rc;
      rc.point_step = layout.step;
      rc.x_offset = layout.xo;
      rc.y_offset = layout.yo;
      rc.z_offset = layout.zo;
      rc.label_bytes = layout.label_bytes;
      rc.make(&rng, quantum);
      const core::CloudView cloud = rc.cloud();
      const core::LabelView mask = rc.mask();
      std::vector<core::Detection2D> detections;
      for (int i = 0; i < 40; ++i)
        detections.push_back(box(static_cast<std::uint16_t>(i % 7 == 6 ? 300 : i % 7), coord(rng), coord(rng) * 3 / 4,
                                 size(rng), size(rng)));
      detections.push_back(box(1, 0, 0, rc.width, rc.height));
      for (core::DepthMethod method : {core::DepthMethod::kPaper, core::DepthMethod::kRobust})
        for (bool masks : {false, true})
          for (int ds : {1, 2, 3, 8})
            for (double cr : {0.7, 0.25, 1.0})
            {
              core::BoxDepthConfig c;
              c.method = method;
              c.use_masks = masks;
              c.downsample = ds;
              c.center_rate = cr;
              c.min_points = ds == 8 ? 2 : 10;
              core::BoxDepthEstimator fast(c);
              box_depth_reference::ReferenceEstimator reference(c);
              for (const core::Detection2D& d : detections)
              {
                const core::DepthResult a = fast.estimateOne(cloud, masks ? &mask : nullptr, d);
                const core::DepthResult r = reference.estimateOne(cloud, masks ? &mask : nullptr, d);
                expectSame(a, r,
                           "step " + std::to_string(layout.step) + " method " +
                               std::to_string(static_cast<int>(method)) + " masks " + std::to_string(masks) + " ds " +
                               std::to_string(ds) + " cr " + std::to_string(cr) + " box " + std::to_string(d.roi_x) +
                               "," + std::to_string(d.roi_y) + " " + std::to_string(d.roi_width) + "x" +
                               std::to_string(d.roi_height));
                ++compared;
                valid += r.valid;
                masked += r.used_mask;
              }
            }
    }
  // The random boxes cover the cases: most valid, some with a mask, some not.
  EXPECT_GT(valid, compared / 2);
  EXPECT_GT(masked, compared / 20);  // a quarter of the configurations use masks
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
