/// \file
/// \brief BoxDepthEstimator: the paper's nearest-fraction estimate and the robust depth-mode estimate,
/// reading the organized cloud in place (doc/box_depth.md).
#include "substation_perception/core/box_depth.h"

#include "substation_perception/core/config_error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr int kBins = 256;

/// Pixel rectangle [u0, u1) x [v0, v1).
struct Rect
{
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
};

/// The central `rate` of a rectangle (at least one pixel each way).
Rect central(const Rect& r, double rate)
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

inline bool finite3(float x, float y, float z)
{
  // One test for NaN and +-Inf of all three: x - x is NaN for both.
  return (x - x) == 0.0f && (y - y) == 0.0f && (z - z) == 0.0f;
}

/// Mean range, centroid and range standard deviation of the samples with lo <= r <= hi.
/// Mean range (or, with median, the median range from a fine histogram: no sort), centroid and range
/// standard deviation of the samples with lo <= r <= hi.
template <typename Sample>
void accumulate(const Sample* s, int n, float lo, float hi, int max_count, DepthResult* out, bool median = false)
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
}  // namespace

std::string BoxDepthConfig::validate() const
{
  if (downsample < 1 || downsample > 64) return "downsample: must be in [1, 64]";
  if (!(center_rate > 0.0 && center_rate <= 1.0)) return "center_rate: must be in (0, 1]";
  if (!(nearest_fraction > 0.0 && nearest_fraction <= 1.0)) return "nearest_fraction: must be in (0, 1]";
  if (!(bin_width > 0.0 && bin_width <= 1.0)) return "bin_width: must be in (0, 1] m";
  if (!(layer_fraction > 0.0 && layer_fraction < 1.0)) return "layer_fraction: must be in (0, 1)";
  if (min_points < 1) return "min_points: must be >= 1";
  return std::string();
}

const char* toString(DepthStatus status)
{
  switch (status)
  {
    case DepthStatus::kOk:
      return "ok";
    case DepthStatus::kClipped:
      return "clipped";
    case DepthStatus::kMaskSizeMismatch:
      return "mask_size_mismatch";
    case DepthStatus::kMaskEmpty:
      return "mask_empty";
    case DepthStatus::kOutsideImage:
      return "outside_image";
    case DepthStatus::kZeroSize:
      return "zero_size";
    case DepthStatus::kNoValidPoints:
      return "no_valid_points";
  }
  return "unknown";
}

BoxDepthEstimator::BoxDepthEstimator(const BoxDepthConfig& config)
{
  setConfig(config);
}

void BoxDepthEstimator::setConfig(const BoxDepthConfig& config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("box_depth", problem);
  config_ = config;
}

std::vector<DepthResult> BoxDepthEstimator::estimate(const CloudView& cloud, const LabelView* labels,
                                                     const std::vector<Detection2D>& detections)
{
  std::vector<DepthResult> results;
  results.reserve(detections.size());
  for (const Detection2D& d : detections) results.push_back(estimateOne(cloud, labels, d));
  return results;
}

DepthResult BoxDepthEstimator::estimateOne(const CloudView& cloud, const LabelView* labels, const Detection2D& d)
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
      if (!finite3(x, y, z)) continue;
      Sample& s = samples_[n];
      s.x = x;
      s.y = y;
      s.z = z;
      s.r = std::sqrt(x * x + y * y + z * z);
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

void BoxDepthEstimator::paper(const Sample* s, int n, DepthResult* out)
{
  if (ranges_.size() < static_cast<std::size_t>(n)) ranges_.resize(n);
  for (int i = 0; i < n; ++i) ranges_[i] = s[i].r;
  const int k = std::max(1, std::min(n, static_cast<int>(std::ceil(config_.nearest_fraction * n))));
  std::nth_element(ranges_.begin(), ranges_.begin() + (k - 1), ranges_.begin() + n);
  const float threshold = ranges_[k - 1];
  // Points below the k-th range are all in; ties at it fill up to k.
  accumulate(s, n, 0.0f, threshold, k, out);
}

void BoxDepthEstimator::robust(const Sample* s, const std::uint8_t* weight, int n, DepthResult* out)
{
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  for (int i = 0; i < n; ++i)
  {
    if (weight[i] == 0) continue;
    lo = std::min(lo, s[i].r);
    hi = std::max(hi, s[i].r);
  }
  if (hi < lo) return;  // nothing in the central region: no estimate
  const float width = std::max(static_cast<float>(config_.bin_width), (hi - lo) / (kBins - 1) * 1.0001f);
  const float inv_width = 1.0f / width;
  const int bins = std::min(kBins, static_cast<int>((hi - lo) * inv_width) + 1);
  float hist[kBins + 4] = {0.0f};
  float* h = hist + 2;  // two empty bins either side for the smoothing kernel
  for (int i = 0; i < n; ++i)
    if (weight[i] != 0)
      h[std::min(bins - 1, static_cast<int>((s[i].r - lo) * inv_width))] += static_cast<float>(weight[i]);
  float smooth[kBins] = {0.0f};
  int peak = 0;
  for (int b = 0; b < bins; ++b)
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
  while (b1 + 1 < bins && smooth[b1 + 1] >= floor_value) ++b1;
  accumulate(s, n, lo + b0 * width, lo + (b1 + 1) * width, n, out, true);
}

// ---------------------------------------------------------------- proximity alerts

const std::vector<std::string>& equipmentClasses()
{
  static const std::vector<std::string> classes = {"transformer",  "circuit_breaker", "oil_level_gauge",
                                                   "disconnector", "trench",          "robot_ramp"};
  return classes;
}

std::string ProximityConfig::validate() const
{
  for (const auto& c : clearance)
    if (!(c.second > 0.0 && std::isfinite(c.second))) return "alerts/" + c.first + "/clearance: must be > 0 m";
  if (!(hysteresis >= 0.0 && std::isfinite(hysteresis))) return "alert_hysteresis: must be >= 0 m";
  if (max_missed_frames < 1) return "alert_max_missed_frames: must be >= 1";
  return std::string();
}

ProximityMonitor::ProximityMonitor(const ProximityConfig& config)
{
  setConfig(config);
}

void ProximityMonitor::setConfig(const ProximityConfig& config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("proximity", problem);
  config_ = config;
}

double ProximityMonitor::clearanceOf(const std::string& class_name) const
{
  const auto it = config_.clearance.find(class_name);
  return it == config_.clearance.end() ? 0.0 : it->second;
}

bool ProximityMonitor::active(std::uint16_t id, const std::string& class_name) const
{
  const auto it = state_.find(std::make_pair(class_name, id));
  return it != state_.end() && it->second.active;
}

std::vector<ProximityEvent> ProximityMonitor::update(const std::vector<Detection2D>& detections,
                                                     const std::vector<DepthResult>& results)
{
  std::vector<ProximityEvent> events;
  for (auto& entry : state_) ++entry.second.missed;
  for (std::size_t i = 0; i < detections.size() && i < results.size(); ++i)
  {
    const Detection2D& d = detections[i];
    const double clearance = clearanceOf(d.class_name);
    if (clearance <= 0.0) continue;
    State& s = state_[std::make_pair(d.class_name, d.id)];
    s.missed = 0;  // seen, even without a distance
    if (!results[i].valid) continue;
    s.distance = results[i].distance;
    const bool enter = !s.active && s.distance < clearance;
    const bool leave = s.active && s.distance > clearance + config_.hysteresis;
    if (!enter && !leave) continue;
    s.active = enter;
    ProximityEvent e;
    e.id = d.id;
    e.class_name = d.class_name;
    e.distance = s.distance;
    e.clearance = static_cast<float>(clearance);
    e.active = enter;
    events.push_back(e);
  }
  for (auto it = state_.begin(); it != state_.end();)
  {
    if (it->second.missed < config_.max_missed_frames)
    {
      ++it;
      continue;
    }
    if (it->second.active)
    {
      ProximityEvent e;
      e.class_name = it->first.first;
      e.id = it->first.second;
      e.distance = it->second.distance;
      e.clearance = static_cast<float>(clearanceOf(e.class_name));
      e.lost = true;
      events.push_back(e);
    }
    it = state_.erase(it);
  }
  return events;
}

}  // namespace core
}  // namespace substation_perception
