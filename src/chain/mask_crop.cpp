#include "substation_perception/chain/mask_crop.h"

#include "cloud_access.h"
#include "substation_perception/common/config_error.h"
#include "thread_scratch.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace substation_perception
{
namespace core
{
std::string MaskCropConfig::validate() const
{
  if (erode_px < 0 || erode_px > 50) return "erode_px: must be in [0, 50]";
  if (min_points < 3) return "min_points: must be >= 3";
  if (stride < 1 || stride > 8) return "stride: must be in [1, 8]";
  if (stride_min_pixels < 0) return "stride_min_pixels: must be >= 0";
  if (!(depth_bin_rel > 0.0 && depth_bin_rel < 0.5)) return "depth_bin_rel: must be in (0, 0.5)";
  if (!(depth_bin_min_m > 0.0)) return "depth_bin_min_m: must be positive";
  if (!(depth_gap_m > 0.0)) return "depth_gap_m: must be positive";
  if (!(depth_gap_rel >= 0.0)) return "depth_gap_rel: must be >= 0";
  if (!std::isfinite(max_depth_spread_m)) return "max_depth_spread_m: must be finite (<= 0 for no limit)";
  return std::string();
}

namespace
{
/// Label of pixel u in a row, for 8- or 16-bit images (memcpy: ROS rows need not be 2-byte aligned).
template <typename T>
inline int labelAt(const std::uint8_t* row, int u)
{
  T l;
  std::memcpy(&l, row + sizeof(T) * u, sizeof(T));
  return l;
}

/// Bounding boxes and pixel counts of the ids in [1, max_id] within the window [x0, x1] x [y0, y1];
/// `only` > 0 restricts the scan to that id.
template <typename T>
void scanRegions(const LabelView& labels, int x0, int y0, int x1, int y1, int max_id, int only, LabelRegion* regions)
{
  // Runs of one label: the region is updated once per run, not per pixel. Background runs cost a compare.
  for (int v = y0; v <= y1; ++v)
  {
    const std::uint8_t* row = labels.data + static_cast<std::size_t>(v) * labels.step;
    int u = x0;
    while (u <= x1)
    {
      const int id = labelAt<T>(row, u);
      const int start = u;
      while (++u <= x1 && labelAt<T>(row, u) == id)
      {
      }
      if (id == 0 || id > max_id || (only > 0 && id != only)) continue;
      LabelRegion& r = regions[only > 0 ? 0 : id];
      if (r.pixels == 0)
      {
        r.x0 = start;
        r.y0 = v;
        r.x1 = u - 1;
      }
      r.pixels += u - start;
      r.x0 = std::min(r.x0, start);
      r.x1 = std::max(r.x1, u - 1);
      r.y1 = v;  // rows are scanned in order
    }
  }
}

void scan(const LabelView& labels, int x0, int y0, int x1, int y1, int max_id, int only, LabelRegion* regions)
{
  if (labels.bytes_per_pixel == 1)
    scanRegions<std::uint8_t>(labels, x0, y0, x1, y1, max_id, only, regions);
  else
    scanRegions<std::uint16_t>(labels, x0, y0, x1, y1, max_id, only, regions);
}

}  // namespace

std::vector<LabelRegion> labelRegions(const LabelView& labels, int max_id)
{
  std::vector<LabelRegion> regions(static_cast<std::size_t>(std::max(0, max_id) + 1));
  if (!labels.validate().empty() || max_id <= 0) return regions;
  scan(labels, 0, 0, labels.width - 1, labels.height - 1, max_id, 0, regions.data());
  return regions;
}

namespace
{
MaskCropResult failure(MaskCropResult result, FitStatus status, const std::string& message)
{
  result.status = status;
  result.message = message;
  result.indices.clear();
  return result;
}

/// A run of mask pixels [a, b] (inclusive) in one row.
struct Run
{
  int a, b;
};

/// The runs of one id in rows y0..y1 of a window: runs of row y0 + k are runs[offset[k]] .. runs[offset[k + 1]).
struct RowRuns
{
  int y0 = 0, y1 = -1;
  std::vector<Run> runs;
  std::vector<int> offset;
};

/// Bit i set where label u + i of the row is id, for i < count <= 64 (bits from count up: any value).
/// `readable`: labels of the row from u on that may be read.
template <typename T>
inline std::uint64_t matchBits(const std::uint8_t* row, int u, int count, int readable, std::uint16_t id)
{
#if defined(__SSE2__)
  if (readable >= 64)
  {
    std::uint64_t bits = 0;
    const T* p = reinterpret_cast<const T*>(row) + u;  // read with loadu: no alignment assumed
    if (sizeof(T) == 1)
    {
      const __m128i want = _mm_set1_epi8(static_cast<char>(id));
      for (int k = 0; k < 4; ++k)
      {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * k));
        bits |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, want))))
                << (16 * k);
      }
    }
    else
    {
      const __m128i want = _mm_set1_epi16(static_cast<short>(id));
      for (int k = 0; k < 4; ++k)
      {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * k));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * k + 8));
        const __m128i eq = _mm_packs_epi16(_mm_cmpeq_epi16(a, want), _mm_cmpeq_epi16(b, want));
        bits |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm_movemask_epi8(eq))) << (16 * k);
      }
    }
    return bits;
  }
#endif
  std::uint64_t bits = 0;
  for (int i = 0; i < count; ++i) bits |= static_cast<std::uint64_t>(labelAt<T>(row, u + i) == id) << i;
  return bits;
}

/// Runs of `id` in the window and the id's region in it: one pass over its label pixels, 64 at a time as
/// a bit mask (SSE2 compares), the run ends from the mask's transitions. This replaces a cv::compare,
/// countNonZero, boundingRect and cv::erode of the window, which took 72 us of a cabinet's 117 us crop; the bit
/// masks replace a scan of 4 or 8 labels per 64-bit word with a label loop at each run end, which was ~8 % of
/// the chain (perf).
template <typename T>
LabelRegion runsOfT(const LabelView& labels, std::uint16_t id, int x0, int y0, int x1, int y1, RowRuns& out)
{
  LabelRegion r;
  out.y0 = y0;
  out.y1 = y1;
  out.runs.clear();
  out.offset.assign(1, 0);
  const bool possible = sizeof(T) > 1 || id < 256;  // an 8-bit label is never 256 or more
  for (int v = y0; v <= y1; ++v)
  {
    const std::uint8_t* row = labels.data + static_cast<std::size_t>(v) * labels.step;
    bool in_run = false;
    int start = 0;
    const auto close = [&](int end)
    {
      out.runs.push_back(Run{start, end});
      if (r.pixels == 0)
      {
        r.x0 = start;
        r.x1 = end;
        r.y0 = v;
      }
      r.pixels += end - start + 1;
      r.x0 = std::min(r.x0, start);
      r.x1 = std::max(r.x1, end);
      r.y1 = v;
    };
    for (int u = x0; possible && u <= x1; u += 64)
    {
      const int count = std::min(64, x1 - u + 1);
      const std::uint64_t bits = matchBits<T>(row, u, count, labels.width - u, id);
      // Bit i of t: label u + i differs from the one before it (the first compared with the run state).
      std::uint64_t t = bits ^ ((bits << 1) | static_cast<std::uint64_t>(in_run));
      if (count < 64) t &= (std::uint64_t(1) << count) - 1;
      while (t != 0)
      {
        const int i = __builtin_ctzll(t);
        t &= t - 1;
        if (in_run)
          close(u + i - 1);
        else
          start = u + i;
        in_run = !in_run;
      }
    }
    if (in_run) close(x1);
    out.offset.push_back(static_cast<int>(out.runs.size()));
  }
  return r;
}

LabelRegion runsOf(const LabelView& labels, std::uint16_t id, int x0, int y0, int x1, int y1, RowRuns& out)
{
  if (x1 < x0 || y1 < y0)
  {
    out.y0 = 0;
    out.y1 = -1;
    out.runs.clear();
    out.offset.assign(1, 0);
    return LabelRegion();
  }
  return labels.bytes_per_pixel == 1 ? runsOfT<std::uint8_t>(labels, id, x0, y0, x1, y1, out)
                                     : runsOfT<std::uint16_t>(labels, id, x0, y0, x1, y1, out);
}

/// Row v of the mask eroded by a (2e + 1)^2 square: the intersection over rows v - e .. v + e of their runs,
/// each shrunk by e at both ends, as out[0, returned count). Rows outside the image, and run ends at the image
/// border, count as mask (as cv::erode's default border does); rows outside the window as background.
/// The buffers are sized first and written field by field: a push_back of a Run built in registers went
/// through the stack as two 32-bit stores read back as one 64-bit load, a store-forwarding stall that was
/// a fifth of cropMask's time (perf).
int erodedRow(const RowRuns& runs, int v, int e, int height, int width, std::vector<Run>& out,
              std::vector<Run>& row_runs, std::vector<Run>& both)
{
  const int r0 = std::max(0, v - e), r1 = std::min(height - 1, v + e);
  if (r0 < runs.y0 || r1 > runs.y1) return 0;
  // An intersection of sorted lists of disjoint runs has fewer runs than the lists together.
  const std::size_t total = static_cast<std::size_t>(runs.offset[r1 - runs.y0 + 1] - runs.offset[r0 - runs.y0]) + 1;
  if (out.size() < total) out.resize(total);
  if (row_runs.size() < total) row_runs.resize(total);
  if (both.size() < total) both.resize(total);
  int n_out = 0;
  for (int row = r0; row <= r1; ++row)
  {
    Run* const dst = row == r0 ? out.data() : row_runs.data();
    int n_row = 0;
    const Run* begin = runs.runs.data() + runs.offset[row - runs.y0];
    const Run* end = runs.runs.data() + runs.offset[row - runs.y0 + 1];
    for (const Run* r = begin; r != end; ++r)
    {
      const int a = r->a == 0 ? 0 : r->a + e, b = r->b == width - 1 ? width - 1 : r->b - e;
      dst[n_row].a = a;
      dst[n_row].b = b;
      n_row += a <= b;
    }
    if (row == r0)
    {
      n_out = n_row;
    }
    else
    {
      const Run* o = out.data();
      const Run* w = row_runs.data();
      Run* x = both.data();
      int i = 0, j = 0, n = 0;
      while (i < n_out && j < n_row)
      {
        const int a = std::max(o[i].a, w[j].a), b = std::min(o[i].b, w[j].b);
        x[n].a = a;
        x[n].b = b;
        n += a <= b;
        (o[i].b < w[j].b ? i : j) += 1;
      }
      out.swap(both);
      n_out = n;
    }
    if (n_out == 0) return 0;
  }
  return n_out;
}

/// Depth window [lo, hi] of the cluster around the histogram mode (see MaskCropConfig).
void depthGate(const std::vector<float>& zs, double zmin, double zmax, const MaskCropConfig& config, float& mode_z,
               float& lo, float& hi)
{
  // The median only sets the bin width: a strided subsample of ~255 depths is plenty.
  std::vector<float> sorted;
  const std::size_t stride = std::max<std::size_t>(1, zs.size() / 255);
  for (std::size_t i = 0; i < zs.size(); i += stride) sorted.push_back(zs[i]);
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  double bin = std::max(config.depth_bin_min_m, config.depth_bin_rel * median);
  const int kMaxBins = 4096;
  const double span_bins = (zmax - zmin) / bin;  // in double: an int cast of a huge span would overflow
  int nbins = span_bins < kMaxBins ? static_cast<int>(span_bins) + 1 : kMaxBins + 1;
  if (nbins > kMaxBins)
  {
    bin = (zmax - zmin) / (kMaxBins - 1);
    nbins = kMaxBins;
  }
  // Four interleaved histograms: neighbouring pixels fall into the same bin, and one histogram would
  // serialise on that counter's store-to-load latency.
  std::vector<int> sub(4 * static_cast<std::size_t>(nbins), 0);
  const float inv_bin = static_cast<float>(1.0 / bin), zmin_f = static_cast<float>(zmin);
  const int last = nbins - 1;
  const std::size_t n = zs.size();
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4)
    for (int l = 0; l < 4; ++l) ++sub[4 * std::min(last, static_cast<int>((zs[i + l] - zmin_f) * inv_bin)) + l];
  for (; i < n; ++i) ++sub[4 * std::min(last, static_cast<int>((zs[i] - zmin_f) * inv_bin))];
  std::vector<int> hist(static_cast<std::size_t>(nbins));
  for (int b = 0; b < nbins; ++b) hist[b] = sub[4 * b] + sub[4 * b + 1] + sub[4 * b + 2] + sub[4 * b + 3];
  const double inv_bin_d = 1.0 / bin;

  // Mode of the 3-bin smoothed histogram: robust to one noisy bin.
  int mode = 0;
  int best = -1;
  for (int i = 0; i < nbins; ++i)
  {
    const int s = hist[i] + (i > 0 ? hist[i - 1] : 0) + (i + 1 < nbins ? hist[i + 1] : 0);
    if (s > best)
    {
      best = s;
      mode = i;
    }
  }
  mode_z = static_cast<float>(zmin + (mode + 0.5) * bin);
  const double gap = std::max(config.depth_gap_m, config.depth_gap_rel * mode_z);
  const int gap_bins = std::max(1, static_cast<int>(std::ceil(gap * inv_bin_d)));
  const int spread_bins =
      config.max_depth_spread_m > 0.0 ? static_cast<int>(std::ceil(config.max_depth_spread_m * inv_bin_d)) : nbins;

  int hi_bin = mode, empty_run = 0;
  for (int i = mode + 1; i < nbins && i - mode <= spread_bins && empty_run < gap_bins; ++i)
  {
    if (hist[i] == 0)
    {
      ++empty_run;
      continue;
    }
    empty_run = 0;
    hi_bin = i;
  }
  int lo_bin = mode;
  empty_run = 0;
  for (int i = mode - 1; i >= 0 && mode - i <= spread_bins && empty_run < gap_bins; --i)
  {
    if (hist[i] == 0)
    {
      ++empty_run;
      continue;
    }
    empty_run = 0;
    lo_bin = i;
  }
  lo = static_cast<float>(zmin + lo_bin * bin);
  hi = static_cast<float>(zmin + (hi_bin + 1) * bin);
}

/// What the input checks found: empty when the inputs are fine.
std::string inputProblem(const CloudView& cloud, const LabelView& labels, std::uint16_t id, FitStatus& status)
{
  status = FitStatus::kInvalidInput;
  const std::string cloud_problem = cloud.validate();
  if (!cloud_problem.empty()) return "cloud: " + cloud_problem;
  const std::string label_problem = labels.validate();
  if (!label_problem.empty()) return "label image: " + label_problem;
  if (labels.width != cloud.width || labels.height != cloud.height)
  {
    std::ostringstream msg;  // only on failure: a stream costs a locale lookup
    msg << "label image is " << labels.width << "x" << labels.height << " but the cloud is " << cloud.width << "x"
        << cloud.height;
    status = FitStatus::kSizeMismatch;
    return msg.str();
  }
  if (id == 0) return "id 0 is the background label";
  return std::string();
}

/// The mask's bounding box and which image borders it touches, into the result.
void setRoi(const LabelRegion& r, int w, int h, MaskCropResult& result)
{
  result.roi_x = r.x0;
  result.roi_y = r.y0;
  result.roi_width = r.x1 - r.x0 + 1;
  result.roi_height = r.y1 - r.y0 + 1;
  result.touches_left = r.x0 == 0;
  result.touches_top = r.y0 == 0;
  result.touches_right = r.x1 == w - 1;
  result.touches_bottom = r.y1 == h - 1;
}

/// The stride doubles while the mask would still give stride_min_pixels points or more (up to
/// config.stride): every segment keeps between ~stride_min_pixels / 4 and stride_min_pixels points.
int strideFor(int pixels, const MaskCropConfig& config)
{
  int stride = 1;
  while (2 * stride <= config.stride &&
         static_cast<double>(pixels) / (static_cast<double>(stride) * stride) >= config.stride_min_pixels)
    stride *= 2;
  return stride;
}

/// Depths of the kept points and the eroded rows' scratch: per-thread, so a frame's crops allocate nothing
/// but their results.
struct Depths  // its own type: threadScratch keeps one instance per type
{
  std::vector<float> z;
  std::vector<Run> eroded, row_runs, both;
};

/// What the crop loop found besides the points themselves.
struct KeptPoints
{
  int kept = 0, eroded_pixels = 0;
  float zmin = std::numeric_limits<float>::infinity(), zmax = -std::numeric_limits<float>::infinity();
};

/// The crop loop: every stride-th pixel of every stride-th row of the eroded mask, its organized index into
/// out_index and its depth into out_z when the point is usable.
KeptPoints keepErodedPoints(const CloudView& cloud, const RowRuns& runs, const LabelRegion& r, int stride, int e, int h,
                            int w, Depths& depths, int* const out_index, float* const out_z)
{
  const detail::PointReader reader(cloud);
  int kept = 0, eroded_pixels = 0;
  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  const int first_v = (r.y0 + stride - 1) / stride * stride;
  // Locals: the int stores below would otherwise make the compiler reload the result's and cloud's fields.
  const std::size_t point_step = static_cast<std::size_t>(cloud.point_step);
  const int cloud_width = cloud.width;
  const bool depth_image = cloud.isDepthImage();
  const std::size_t ahead = static_cast<std::size_t>(stride) * static_cast<std::size_t>(cloud.row_step);
  for (int v = first_v; v <= r.y1; v += stride)
  {
    // The eroded row: the runs of rows v - e .. v + e, each shrunk by e at both ends, intersected.
    // Outside the image counts as mask (the image border erodes nothing); outside the window as background.
    const int n_runs = erodedRow(runs, v, e, h, w, depths.eroded, depths.row_runs, depths.both);
    const std::uint8_t* points = reader.pixelBytes(0, v);
    for (int k = 0; k < n_runs; ++k)
    {
      const Run run = depths.eroded[k];
      const int u0 = (run.a + stride - 1) / stride * stride;
      for (int u = u0; u <= run.b; u += stride)
      {
        // The same column of the next kept row: each row's run is a short stream of its own, which the
        // hardware prefetchers pick up late (as in BoxDepth).
        __builtin_prefetch(points + static_cast<std::size_t>(u) * point_step + ahead);
        ++eroded_pixels;
        // Only z is kept: a depth image's point needs no x, y here.
        float z;
        if (depth_image)
        {
          z = reader.depthFromBytes(points + static_cast<std::size_t>(u) * point_step);
          if (!(z > 0.0f) || !(z < 1e6f)) continue;
        }
        else
        {
          const Eigen::Vector3f p = reader.fromBytes(points + static_cast<std::size_t>(u) * point_step, u, v);
          if (!detail::usable(p)) continue;
          z = p.z();
        }
        out_index[kept] = v * cloud_width + u;
        out_z[kept++] = z;
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
      }
    }
  }
  KeptPoints out;
  out.kept = kept;
  out.eroded_pixels = eroded_pixels;
  out.zmin = zmin;
  out.zmax = zmax;
  return out;
}

/// Depth gating: keeps the points of the depth cluster around the histogram mode (when the segment is deep
/// enough to have anything to gate) and sets the result's depth range and dominant depth.
void gateByDepth(std::vector<float>& zs, float zmin, float zmax, const MaskCropConfig& config, MaskCropResult& result)
{
  const double z_range = zmax - zmin;
  // A segment shallower than the smallest gap (and than the spread limit) has nothing to gate.
  const bool can_gate =
      z_range >=
      std::min(config.depth_gap_m, config.max_depth_spread_m > 0.0 ? config.max_depth_spread_m : config.depth_gap_m);
  if (config.depth_gating && can_gate)
  {
    float lo, hi;
    depthGate(zs, zmin, zmax, config, result.dominant_depth, lo, hi);
    if (lo > zmin || hi < zmax)
    {
      std::size_t kept = 0;
      for (std::size_t i = 0; i < zs.size(); ++i)
      {
        result.indices[kept] = result.indices[i];
        kept += (zs[i] >= lo) & (zs[i] <= hi);  // branch-free compaction
      }
      result.indices.resize(kept);
    }
    result.depth_min = std::max(lo, zmin);
    result.depth_max = std::min(hi, zmax);
  }
  else
  {
    result.depth_min = zmin;
    result.depth_max = zmax;
    std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
    result.dominant_depth = zs[zs.size() / 2];  // nothing gated: the median stands for the dominant depth
  }
}
}  // namespace

MaskCropResult cropMask(const CloudView& cloud, const LabelView& labels, std::uint16_t id, const MaskCropConfig& config,
                        const LabelRegion* region)
{
  const std::string config_problem = config.validate();
  if (!config_problem.empty()) throw ConfigError("mask_crop", config_problem);

  MaskCropResult result;
  FitStatus input_status;
  const std::string input_problem = inputProblem(cloud, labels, id, input_status);
  if (!input_problem.empty()) return failure(result, input_status, input_problem);

  // The window to search: the region hint, or the whole image. Pixels of the id outside it are ignored.
  const int w = labels.width, h = labels.height;
  const int wx0 = region ? std::max(0, region->x0) : 0, wy0 = region ? std::max(0, region->y0) : 0;
  const int wx1 = region ? std::min(w - 1, region->x1) : w - 1;
  const int wy1 = region ? std::min(h - 1, region->y1) : h - 1;
  RowRuns& runs = detail::threadScratch<RowRuns>();
  const LabelRegion r = runsOf(labels, id, wx0, wy0, wx1, wy1, runs);
  result.mask_pixels = r.pixels;
  if (r.pixels == 0)
  {
    std::ostringstream msg;
    msg << "id " << id << " is not in the label image";
    return failure(result, FitStatus::kIdMissing, msg.str());
  }
  if (r.pixels == w * h)
  {
    std::ostringstream msg;
    msg << "mask of id " << id << " covers the whole image (" << r.pixels << " pixels)";
    return failure(result, FitStatus::kFullMask, msg.str());
  }
  setRoi(r, w, h, result);

  // The points of the eroded mask on the stride grid, room for at most the mask pixels on that grid.
  Depths& depths = detail::threadScratch<Depths>();
  std::vector<float>& zs = depths.z;
  const int stride = strideFor(r.pixels, config);
  result.stride = stride;
  const std::size_t grid = static_cast<std::size_t>((result.roi_width + stride - 1) / stride + 1) *
                           static_cast<std::size_t>((result.roi_height + stride - 1) / stride + 1);
  const std::size_t capacity = std::min(grid, static_cast<std::size_t>(r.pixels));
  if (zs.size() < capacity) zs.resize(capacity);
  result.indices.resize(capacity);
  const KeptPoints k =
      keepErodedPoints(cloud, runs, r, stride, config.erode_px, h, w, depths, result.indices.data(), zs.data());
  result.eroded_pixels = k.eroded_pixels;
  result.indices.resize(static_cast<std::size_t>(k.kept));
  zs.resize(static_cast<std::size_t>(k.kept));  // keeps its capacity for the next segment
  result.valid_points = static_cast<int>(result.indices.size());
  if (result.eroded_pixels == 0)
  {
    std::ostringstream msg;
    msg << "all " << r.pixels << " mask pixels of id " << id << " eroded away (erode_px " << config.erode_px << ")";
    return failure(result, FitStatus::kEmptyMask, msg.str());
  }
  if (result.valid_points == 0)
  {
    std::ostringstream msg;
    msg << "all-invalid segment: " << result.eroded_pixels << " mask pixels of id " << id
        << ", none with a finite point";
    return failure(result, FitStatus::kAllInvalid, msg.str());
  }

  gateByDepth(zs, k.zmin, k.zmax, config, result);
  result.gated_points = result.valid_points - static_cast<int>(result.indices.size());
  if (static_cast<int>(result.indices.size()) < config.min_points)
  {
    std::ostringstream msg;
    msg << "only " << result.indices.size() << " valid points for id " << id << " after depth gating (min_points "
        << config.min_points << ")";
    return failure(result, FitStatus::kTooFewPoints, msg.str());
  }
  return result;
}

}  // namespace core
}  // namespace substation_perception
