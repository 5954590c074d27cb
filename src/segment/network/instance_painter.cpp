#include "instance_painter.h"

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
PixelBox toPixelBox(const Candidate& box, const Letterbox& lb, int image_width, int image_height)
{
  // Pixel u is inside when its centre u + 0.5 lies in [x0, x1).
  auto first = [](double edge) { return static_cast<int>(std::ceil(edge - 0.5)); };
  PixelBox p;
  p.u0 = std::max(0, first(lb.toImageX(box.x0)));
  p.u1 = std::min(image_width, first(lb.toImageX(box.x1)));
  p.v0 = std::max(0, first(lb.toImageY(box.y0)));
  p.v1 = std::min(image_height, first(lb.toImageY(box.y1)));
  return p;
}

void paintBox(const PixelBox& box, std::uint16_t id, InstanceMasks& masks)
{
  for (int v = box.v0; v < box.v1; ++v)
  {
    std::uint16_t* row = masks.labels.data() + static_cast<std::size_t>(v) * masks.width;
    for (int u = box.u0; u < box.u1; ++u)
      if (row[u] == 0) row[u] = id;
  }
}

namespace
{
/// For n image pixels from `first`: the two prototype cells (indices into the crop's buffer) and the weight of
/// the second, for pixel centres mapped image -> input -> prototypes (half-pixel, clamped at the grid's border).
void sampleAxis(int first, int n, double scale, int pad, double cells_per_input, int grid, int buffer_origin,
                int buffer_size, std::vector<int>& a, std::vector<int>& b, std::vector<float>& w)
{
  a.resize(n);
  b.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const double input = (first + i + 0.5) * scale + pad;
    const double f = std::min(std::max(input * cells_per_input - 0.5, 0.0), static_cast<double>(grid - 1));
    const int c = static_cast<int>(std::floor(f));
    const int c_next = std::min(c + 1, grid - 1);
    a[i] = std::min(std::max(c - buffer_origin, 0), buffer_size - 1);
    b[i] = std::min(std::max(c_next - buffer_origin, 0), buffer_size - 1);
    w[i] = static_cast<float>(f - c);
  }
}
}  // namespace

void paintMask(const Candidate& box, const PixelBox& pixels, const std::vector<float>& coefficients,
               const cv::Mat& prototypes, const Letterbox& lb, float threshold, std::uint16_t id, MaskScratch& s,
               InstanceMasks& masks)
{
  if (pixels.empty()) return;
  const int nm = prototypes.size[1], ph = prototypes.size[2], pw = prototypes.size[3];
  const double kx = static_cast<double>(pw) / lb.input_width, ky = static_cast<double>(ph) / lb.input_height;
  // The crop: cells c with x0 <= c < x1 in prototype coordinates (as YOLOv8's crop_mask).
  const int c0 = std::max(0, static_cast<int>(std::ceil(box.x0 * kx)));
  const int c1 = std::min(pw, static_cast<int>(std::ceil(box.x1 * kx)));
  const int r0 = std::max(0, static_cast<int>(std::ceil(box.y0 * ky)));
  const int r1 = std::min(ph, static_cast<int>(std::ceil(box.y1 * ky)));
  if (c1 <= c0 || r1 <= r0) return;
  // Buffer: the crop with a border of two zero cells (samples next to the crop read zeros).
  const int bw = c1 - c0 + 4, bh = r1 - r0 + 4;
  s.cells.assign(static_cast<std::size_t>(bw) * bh, 0.0f);
  const int cw = c1 - c0;
  for (int r = r0; r < r1; ++r)
  {
    float* acc = s.cells.data() + static_cast<std::size_t>(r - r0 + 2) * bw + 2;
    for (int k = 0; k < nm; ++k)
    {
      const float ck = coefficients[k];
      if (ck == 0.0f) continue;
      const float* p = prototypes.ptr<float>() + (static_cast<std::size_t>(k) * ph + r) * pw + c0;
      for (int c = 0; c < cw; ++c) acc[c] += ck * p[c];
    }
    for (int c = 0; c < cw; ++c) acc[c] = 1.0f / (1.0f + std::exp(-acc[c]));
  }
  const int nu = pixels.u1 - pixels.u0, nv = pixels.v1 - pixels.v0;
  sampleAxis(pixels.u0, nu, lb.scale_x, lb.pad_left, kx, pw, c0 - 2, bw, s.column_a, s.column_b, s.column_w);
  sampleAxis(pixels.v0, nv, lb.scale_y, lb.pad_top, ky, ph, r0 - 2, bh, s.row_a, s.row_b, s.row_w);
  for (int j = 0; j < nv; ++j)
  {
    const float* ra = s.cells.data() + static_cast<std::size_t>(s.row_a[j]) * bw;
    const float* rb = s.cells.data() + static_cast<std::size_t>(s.row_b[j]) * bw;
    const float wy = s.row_w[j];
    std::uint16_t* out = masks.labels.data() + static_cast<std::size_t>(pixels.v0 + j) * masks.width + pixels.u0;
    for (int i = 0; i < nu; ++i)
    {
      if (out[i] != 0) continue;
      const int a = s.column_a[i], b = s.column_b[i];
      const float wx = s.column_w[i];
      const float top = ra[a] + wx * (ra[b] - ra[a]);
      const float bottom = rb[a] + wx * (rb[b] - rb[a]);
      if (top + wy * (bottom - top) > threshold) out[i] = id;
    }
  }
}

}  // namespace core
}  // namespace substation_perception
