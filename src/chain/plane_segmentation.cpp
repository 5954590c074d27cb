// Own RANSAC instead of pcl::SACSegmentation, measured with bench/bench_chain on this project's machines
// (one core, shared with other builds): PCL (RANSAC plane, 5 mm, 1000 iterations max, coefficient
// refinement) took 1.7-15 ms per box on the real scenes of ../shared/data/boxes (4.7k-31k points) and
// 26 ms-1.5 s per box on the simulated bay (1.3k-71k points at 3-6 m, where the noise exceeds the band and
// adaptive termination never stops it early); this file took 0.3-1.4 ms and 0.08-2.1 ms on the same
// segments, finding up to three planes.
#include "substation_perception/chain/plane_segmentation.h"

#include "cloud_access.h"
#include "fast_random.h"
#include "simd4.h"
#include "substation_perception/common/config_error.h"
#include "thread_scratch.h"
#include "upright_surface.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace substation_perception
{
namespace core
{
std::string PlaneSegmentationConfig::validate() const
{
  if (!(distance_threshold > 0.0) || !std::isfinite(distance_threshold)) return "distance_threshold: must be positive";
  if (!(threshold_range_m > 0.0)) return "threshold_range_m: must be positive";
  if (max_iterations < 1) return "max_iterations: must be >= 1";
  if (min_iterations < 1 || min_iterations > max_iterations) return "min_iterations: must be in [1, max_iterations]";
  if (!(probability > 0.0 && probability < 1.0)) return "probability: must be in (0, 1)";
  if (sample_size < 10) return "sample_size: must be >= 10";
  if (refit_iterations < 1) return "refit_iterations: must be >= 1";
  if (!(refit_band_scale >= 1.0 && refit_band_scale <= 10.0)) return "refit_band_scale: must be in [1, 10]";
  if (refit_sample_size != 0 && refit_sample_size < 50) return "refit_sample_size: must be 0 (all) or >= 50";
  if (max_planes < 1 || max_planes > 3) return "max_planes: must be 1, 2 or 3";
  if (min_inliers < 3) return "min_inliers: must be >= 3";
  if (!(min_face_fraction >= 0.0 && min_face_fraction < 1.0)) return "min_face_fraction: must be in [0, 1)";
  if (!(orthogonality_tolerance_deg > 0.0 && orthogonality_tolerance_deg < 45.0))
    return "orthogonality_tolerance_deg: must be in (0, 45)";
  if (!up.allFinite() || (!up.isZero() && !(up.norm() > 1e-6))) return "up: must be zero (unknown) or a direction";
  return std::string();
}

namespace
{
/// Weighted first and second moments of points; the plane through them by the smallest eigenvector.
struct Moments
{
  double w = 0, sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;

  void add(double wt, const Eigen::Vector3f& p)
  {
    const double x = p.x(), y = p.y(), z = p.z();
    w += wt;
    sx += wt * x;
    sy += wt * y;
    sz += wt * z;
    xx += wt * x * x;
    xy += wt * x * y;
    xz += wt * x * z;
    yy += wt * y * y;
    yz += wt * y * z;
    zz += wt * z * z;
  }

  /// Least-squares plane of points whose noise lies along `ray` (a depth camera's: along the view ray; nullptr:
  /// isotropic noise, orthogonal regression); false when there is no weight or the points are collinear. With
  /// scatter C = A + s^2 r r^T (A: the spread within the plane, n its null direction), C n = s^2 (r . n) r, so the
  /// normal is C^-1 r. The smallest eigenvector of C (orthogonal regression) is that only for isotropic noise: a
  /// face at a slant tilts towards the view ray's side by ~s^2 / (its spread), 1.5 deg for a cabinet at 5 m.
  bool plane(const Eigen::Vector3d* ray, Eigen::Vector3d& normal, double& offset, Eigen::Vector3d& centroid,
             bool* resolved_out = nullptr) const
  {
    if (!(w > 0.0)) return false;
    centroid = Eigen::Vector3d(sx, sy, sz) / w;
    Eigen::Matrix3d c;
    c << xx / w, xy / w, xz / w, xy / w, yy / w, yz / w, xz / w, yz / w, zz / w;
    c -= centroid * centroid.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(c);
    const Eigen::Vector3d lambda = eig.eigenvalues();
    if (!(lambda(1) > 0.0) || lambda(1) < 1e-6 * lambda(2)) return false;
    // The ray model only where the face is resolved (its smaller spread at least kResolved times the noise, in
    // variance): a face no wider than its depth noise (a small box at 4-6 m) shows no orientation, and C^-1 r then
    // turns towards r, facing the camera whatever the face does (bay scene beyond 4 m: rotation p90 23 deg; with
    // the gate 5 deg). There orthogonal regression, unless it lies edge-on to the view ray (more than 80 deg off,
    // where no depth camera sees a face): then the ray's plane, the only one the camera could have seen.
    constexpr double kResolved = 10.0, kMinCosIncidence = 0.17;
    const bool resolved = lambda(1) >= kResolved * lambda(0);
    if (resolved_out != nullptr) *resolved_out = resolved;
    if (ray == nullptr || (!resolved && std::abs(eig.eigenvectors().col(0).dot(*ray)) >= kMinCosIncidence))
    {
      normal = eig.eigenvectors().col(0).normalized();
      offset = -normal.dot(centroid);
      return true;
    }
    // C^-1 r through the eigenvectors; a noise-free plane's zero eigenvalue floored (its direction then wins).
    const Eigen::Vector3d along = eig.eigenvectors().transpose() * *ray;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) n += along(k) / std::max(lambda(k), 1e-12 * lambda(2)) * eig.eigenvectors().col(k);
    normal = n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(eig.eigenvectors().col(0));
    offset = -normal.dot(centroid);
    return true;
  }
};

struct Plane
{
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int inliers = 0;
  bool resolved = true;  ///< its last refit found the face wider than its depth noise (Moments::plane)
};

/// The points of a segment, gathered once as structure of arrays for the 4-lane passes, relative to the
/// first point (floats keep sub-micron precision), padded to a multiple of 4 with points that are never
/// inliers (band 0). owner is a float (-1 = none, else the plane index) to stay in the float lanes.
struct Workspace
{
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  float *x = nullptr, *y = nullptr, *z = nullptr;
  float* t = nullptr;  // inlier band at the point's depth
  float* owner = nullptr;
  int* organized = nullptr;  // organized index of each gathered point
  int n = 0;                 // real points
  int padded = 0;            // n rounded up to 4
  float t0 = 0.005f;

  /// Room for `capacity` points in each array. The six arrays share one buffer, staggered so that no two
  /// start at the same offset modulo 4 KiB: as separate large vectors they were all page-aligned, and the
  /// gather's stores to x[i], y[i], z[i] then alias each other in the store buffer (4K aliasing). Measured:
  /// the gather of a 17.8k-point segment 10 % faster (219 -> 196 us); most of what is left is the cloud's
  /// memory (~5 ns per point on this machine even for an isolated copy loop).
  void reserve(std::size_t capacity)
  {
    // Whole 4 KiB pages per array plus 1088 bytes: the arrays start 0, 1088, 2176, 3264, 256 and (organized,
    // in its own buffer with the same page alignment) 1344 bytes into a page.
    const std::size_t stride = (capacity + 1023) / 1024 * 1024 + 272;
    if (floats.size() < 5 * stride) floats.resize(5 * stride);
    if (ints.size() < capacity + 336) ints.resize(capacity + 336);
    x = floats.data();
    y = x + stride;
    z = y + stride;
    t = z + stride;
    owner = t + stride;
    organized = ints.data() + 336;
  }

private:
  std::vector<float> floats;
  std::vector<int> ints;

public:
  Eigen::Vector3f point(int i) const { return Eigen::Vector3f(x[i], y[i], z[i]); }
  float residual(const Eigen::Vector3f& nf, float d, int i) const
  {
    return nf.x() * x[i] + nf.y() * y[i] + nf.z() * z[i] + d;
  }
  /// |residual| of lanes i..i+3 to a plane.
  detail::F4 absResidual4(const detail::F4* plane, int i) const
  {
    using namespace detail;
    return abs4(plane[0] * load4(&x[i]) + plane[1] * load4(&y[i]) + plane[2] * load4(&z[i]) + plane[3]);
  }
};

/// A plane's coefficients splatted across lanes.
void splatPlane(const Plane& p, detail::F4* out)
{
  out[0] = detail::splat4(static_cast<float>(p.n.x()));
  out[1] = detail::splat4(static_cast<float>(p.n.y()));
  out[2] = detail::splat4(static_cast<float>(p.n.z()));
  out[3] = detail::splat4(static_cast<float>(p.d));
}

/// Signed distance of a point to a plane, both relative to the workspace origin (> 0: camera side).
inline double sideOf(const Plane& plane, const Eigen::Vector3d& p)
{
  return plane.n.dot(p) + plane.d;
}

/// Normal towards the camera: the camera (at -origin in workspace coordinates) is on the positive side.
void orientTowardsCamera(Plane& plane, const Eigen::Vector3d& origin)
{
  if (sideOf(plane, -origin) < 0.0)
  {
    plane.n = -plane.n;
    plane.d = -plane.d;
  }
}

/// The points owned by `owner`, in gathered order, 4 lanes at a time and branch-free (every lane is stored,
/// the count advances only for owned points). `out` must hold ws.padded entries; returns the count.
int ownedPoints(const Workspace& ws, float owner, int* out)
{
  using namespace detail;
  const F4 lo = splat4(owner - 0.5f), hi = splat4(owner + 0.5f);
  int c = 0;
  for (int i = 0; i < ws.padded; i += 4)
  {
    const F4 o = load4(&ws.owner[i]);
    const int bits = bits4(and4(less4(lo, o), less4(o, hi)));
    out[c] = i;
    c += bits & 1;
    out[c] = i + 1;
    c += (bits >> 1) & 1;
    out[c] = i + 2;
    c += (bits >> 2) & 1;
    out[c] = i + 3;
    c += (bits >> 3) & 1;
  }
  // Padding lanes (band 0) are never claimed, so they belong to -1; they are the last entries.
  return owner < 0.0f ? c - (ws.padded - ws.n) : c;
}

/// About min(count, available) random points owned by `owner` (count 0: all), in gathered order: stratified
/// sampling (one random point in each of count equal strata). When the owned points are a small part of the
/// segment, they are first listed in one branch-free pass (a compare per point) and the strata are drawn
/// from that list; otherwise the strata run over the whole segment and points of other owners are skipped,
/// which touches only ~count * n / available points. Measured: the first path replaced a random draw per
/// point, and sampling went from 28 % to 14 % of PlaneSegmentation's time on a 1.3k-point segment (which
/// took 155 us before, 79 us after this and the per-thread scratch changes).
void subsample(const Workspace& ws, float owner, int available, int count, detail::FastRandom& rng,
               std::vector<int>& out)
{
  out.clear();
  if (available <= 0 || ws.n <= 0) return;
  if (count <= 0 || count > available) count = available;  // 0: all of them
  const double visits = static_cast<double>(count) * ws.n / available;
  if (count == available || 2.0 * visits >= ws.n)
  {
    out.resize(static_cast<std::size_t>(ws.padded) + 4);
    const int m = ownedPoints(ws, owner, out.data());
    if (count >= m)
    {
      out.resize(static_cast<std::size_t>(m));
      return;
    }
    // count of m, one per stratum, in place (positions only grow, so out[k] reads a not yet written entry).
    const std::uint64_t step = static_cast<std::uint64_t>(static_cast<double>(m) / count * 4294967296.0);
    std::uint64_t pos = 0;
    for (int k = 0; k < count; ++k, pos += step)
    {
      const std::uint64_t jitter = ((rng.next() >> 32) * step) >> 32;  // uniform in [0, step)
      out[k] = out[std::min<std::uint64_t>(m - 1, (pos + jitter) >> 32)];
    }
    out.resize(static_cast<std::size_t>(count));
    return;
  }
  // Strata of equal width in 32.32 fixed point; a random offset inside each (integer arithmetic only).
  const std::uint64_t step = static_cast<std::uint64_t>(ws.n / std::max(1.0, visits) * 4294967296.0);
  const std::uint64_t end = static_cast<std::uint64_t>(ws.n) << 32;
  out.resize(static_cast<std::size_t>(visits) + 2);
  int c = 0;
  for (std::uint64_t pos = 0; pos < end && c + 1 < static_cast<int>(out.size()); pos += step)
  {
    const std::uint64_t jitter = ((rng.next() >> 32) * step) >> 32;
    const int i = std::min(ws.n - 1, static_cast<int>((pos + jitter) >> 32));
    out[c] = i;
    c += ws.owner[i] == owner ? 1 : 0;
  }
  out.resize(static_cast<std::size_t>(c));
}

/// A subsample gathered as structure of arrays (padded with weight-0 points) for the 4-lane refit, its
/// coordinates relative to its own mean so the float moments keep their precision.
struct Sample
{
  std::vector<float> x, y, z, inv_t, w;              // w = noise weight (t0 / t)^2
  std::vector<float> a, b, iz;                       // camera x / z, y / z, 1 / z: the inverse-depth regression
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // in workspace coordinates
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // workspace to camera: p_cam = p_ws + origin
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();    // unit view ray to the centre: the depth noise's direction
  int padded = 0;

  void gather(const Workspace& ws, const std::vector<int>& points, float band_scale, bool inverse_depth)
  {
    const int s = static_cast<int>(points.size());
    padded = (s + 3) / 4 * 4;
    for (std::vector<float>* v : {&x, &y, &z, &inv_t, &w}) v->resize(static_cast<std::size_t>(padded));
    for (int k = s; k < padded; ++k) x[k] = y[k] = z[k] = inv_t[k] = w[k] = 0.0f;  // padding: weight 0
    origin = ws.origin;
    centre.setZero();
    for (const int i : points) centre += ws.point(i).cast<double>();
    if (s > 0) centre /= s;
    const Eigen::Vector3d from_camera = centre + ws.origin;  // the camera sits at -origin
    if (from_camera.norm() > 0.0) ray = from_camera.normalized();
    const Eigen::Vector3f c = centre.cast<float>();
    for (int k = 0; k < s; ++k)
    {
      const int i = points[k];
      x[k] = ws.x[i] - c.x();
      y[k] = ws.y[i] - c.y();
      z[k] = ws.z[i] - c.z();
      inv_t[k] = 1.0f / (band_scale * ws.t[i]);
      const float rel = ws.t0 / ws.t[i];
      w[k] = rel * rel;
    }
    if (inverse_depth)
    {
      for (std::vector<float>* v : {&a, &b, &iz}) v->resize(static_cast<std::size_t>(padded));
      for (int k = s; k < padded; ++k) a[k] = b[k] = iz[k] = 0.0f;
      // Camera coordinates in float (a segment's points are within metres of the origin, their depth > 0).
      const Eigen::Vector3f o = (ws.origin + centre).cast<float>();
      for (int k = 0; k < s; ++k)
      {
        const float cz = z[k] + o.z(), inv_z = cz > 1e-6f ? 1.0f / cz : 0.0f;
        a[k] = (x[k] + o.x()) * inv_z;
        b[k] = (y[k] + o.y()) * inv_z;
        iz[k] = inv_z;
      }
    }
  }
};

/// Iteratively reweighted least squares on a sample: Tukey weights (1 - (r/t)^2)^2 inside the band times
/// the noise weight (t0 / t)^2. Moments in 4 float lanes over blocks of 256 points, summed in double.
/// inverse_depth: the plane from the regression of 1/z on (x/z, y/z) instead of the scatter (the sample gathered
/// with them); see the last refit in segmentPlanes.
Plane refit(const Sample& sample, Plane plane, int iterations, bool along_ray, bool inverse_depth = false)
{
  using namespace detail;
  // Work relative to the sample centre: d' = d + n . centre.
  plane.d += plane.n.dot(sample.centre);
  for (int it = 0; it < iterations; ++it)
  {
    F4 coeff[4];
    splatPlane(plane, coeff);
    const F4 zero = splat4(0.0f), one = splat4(1.0f);
    double sum[18] = {0};
    const int moments = inverse_depth ? 18 : 10;
    const bool untukeyed = inverse_depth && it == 0;
    for (int block = 0; block < sample.padded; block += 256)
    {
      F4 acc[18];
      for (F4& a : acc) a = zero;
      const int end = std::min(sample.padded, block + 256);
      for (int k = block; k < end; k += 4)
      {
        const F4 x = load4(&sample.x[k]), y = load4(&sample.y[k]), z = load4(&sample.z[k]);
        const F4 q = (coeff[0] * x + coeff[1] * y + coeff[2] * z + coeff[3]) * load4(&sample.inv_t[k]);
        const F4 a = one - q * q;
        // The last refit's first pass weighs the points the face owns (all inside its band) by their noise alone:
        // Tukey weights about the search's plane, which orthogonal regression turned by degrees, would hold it
        // there for iterations.
        const F4 wt = untukeyed ? load4(&sample.w[k]) : select4(less4(zero, a), a * a * load4(&sample.w[k]), zero);
        const F4 wx = wt * x, wy = wt * y, wz = wt * z;
        acc[0] = acc[0] + wt;
        acc[1] = acc[1] + wx;
        acc[2] = acc[2] + wy;
        acc[3] = acc[3] + wz;
        acc[4] = acc[4] + wx * x;
        acc[5] = acc[5] + wx * y;
        acc[6] = acc[6] + wx * z;
        acc[7] = acc[7] + wy * y;
        acc[8] = acc[8] + wy * z;
        acc[9] = acc[9] + wz * z;
        if (inverse_depth)
        {
          const F4 pa = load4(&sample.a[k]), pb = load4(&sample.b[k]), pz = load4(&sample.iz[k]);
          const F4 wa = wt * pa, wb = wt * pb;
          acc[10] = acc[10] + wa * pa;
          acc[11] = acc[11] + wa * pb;
          acc[12] = acc[12] + wa;
          acc[13] = acc[13] + wb * pb;
          acc[14] = acc[14] + wb;
          acc[15] = acc[15] + wa * pz;
          acc[16] = acc[16] + wb * pz;
          acc[17] = acc[17] + wt * pz;
        }
      }
      for (int m = 0; m < moments; ++m)
      {
        float lanes[4];
        store4(lanes, acc[m]);
        sum[m] += static_cast<double>(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
      }
    }
    Moments weighted;
    weighted.w = sum[0];
    weighted.sx = sum[1];
    weighted.sy = sum[2];
    weighted.sz = sum[3];
    weighted.xx = sum[4];
    weighted.xy = sum[5];
    weighted.xz = sum[6];
    weighted.yy = sum[7];
    weighted.yz = sum[8];
    weighted.zz = sum[9];
    Plane next;
    if (!weighted.plane(along_ray ? &sample.ray : nullptr, next.n, next.d, next.centroid, &next.resolved)) break;
    if (inverse_depth)
    {
      // 1/z = ta x/z + tb y/z + tc: the plane ta x + tb y + tc z = 1 in camera coordinates. The regressors are
      // the pixel's ray (noise-free) and stereo noise makes 1/z's error about equal everywhere: least squares
      // is the maximum-likelihood plane, with neither orthogonal regression's pull towards the view ray nor
      // C^-1 r's single ray for all points.
      Eigen::Matrix3d m;
      m << sum[10], sum[11], sum[12], sum[11], sum[13], sum[14], sum[12], sum[14], sum[0];
      const Eigen::Vector3d theta = m.ldlt().solve(Eigen::Vector3d(sum[15], sum[16], sum[17]));
      if (theta.allFinite() && theta.norm() > 0.0)
      {
        next.n = theta.normalized();
        next.d = next.n.dot(sample.centre + sample.origin) - 1.0 / theta.norm();  // p_cam = q + centre + origin
        next.centroid -= (next.n.dot(next.centroid) + next.d) * next.n;           // onto the plane
      }
    }
    if (next.n.dot(plane.n) < 0.0)
    {
      next.n = -next.n;
      next.d = -next.d;
    }
    // Converged: the normal moved less than 1e-6 rad and the plane less than a micrometre (the weights,
    // and so the next step, would not change).
    const bool converged = (next.n - plane.n).norm() < 1e-6 && std::abs(next.d - plane.d) < 1e-6;
    plane = next;
    if (converged) break;
  }
  // Back to workspace coordinates.
  plane.d -= plane.n.dot(sample.centre);
  plane.centroid += sample.centre;
  return plane;
}

/// Iterations of the last refit in inverse depth: the first, without Tukey weights, lands near the ML plane, the
/// second weighs the band again. (Five Tukey-weighted ones from the search's plane: far 88.7 % as these two give
/// 88.3 %, at 0.07 ms more a bay frame in bench_chain.)
constexpr int kFinalRefitIterations = 2;

/// Marks the inliers of a plane among the free points (owner -1) with `mark`; returns their count.
int claimInliers(Workspace& ws, const Plane& plane, float mark)
{
  using namespace detail;
  F4 coeff[4];
  splatPlane(plane, coeff);
  const F4 mark4 = splat4(mark), zero = splat4(0.0f);
  int count = 0;
  for (int i = 0; i < ws.padded; i += 4)
  {
    const F4 owner = load4(&ws.owner[i]);
    // owner < 0 and |r| < t
    const F4 in = and4(less4(owner, zero), less4(ws.absResidual4(coeff, i), load4(&ws.t[i])));
    count += count4(bits4(in));
    store4(&ws.owner[i], select4(in, mark4, owner));
  }
  return count;
}

/// RANSAC's subsample of the free points, gathered as structure of arrays (padded with zeros to a multiple
/// of 4) with the squared band of each point: per-thread scratch.
struct RansacSample
{
  std::vector<int> sample;
  std::vector<float> sx, sy, sz, st2;
};

/// Draws and gathers RANSAC's sample; returns its size (below 3: nothing to fit).
int gatherRansacSample(const Workspace& ws, int n_free, const PlaneSegmentationConfig& config, detail::FastRandom& rng,
                       RansacSample& buffers)
{
  std::vector<int>& sample = buffers.sample;
  subsample(ws, -1.0f, n_free, config.sample_size, rng, sample);
  const int s = static_cast<int>(sample.size());
  if (s < 3) return s;
  const int padded = (s + 3) / 4 * 4;
  std::vector<float>&sx = buffers.sx, &sy = buffers.sy, &sz = buffers.sz, &st2 = buffers.st2;
  for (std::vector<float>* v : {&sx, &sy, &sz, &st2}) v->assign(static_cast<std::size_t>(padded), 0.0f);
  for (int k = 0; k < s; ++k)
  {
    const int i = sample[k];
    sx[k] = ws.x[i];
    sy[k] = ws.y[i];
    sz[k] = ws.z[i];
    st2[k] = ws.t[i] * ws.t[i];
  }
  return s;
}

/// The iteration cap: config.max_iterations, lowered (not below min_iterations) when a plane worth keeping
/// has at least min_fraction of the points: with inlier ratio >= w, log(1 - p) / log(1 - w^3) draws find an
/// all-inlier sample with probability p.
int iterationCap(const PlaneSegmentationConfig& config, double min_fraction, double log_fail)
{
  int max_iterations = config.max_iterations;
  if (min_fraction > 0.0)
  {
    const double w3 = std::pow(std::min(1.0, min_fraction), 3.0);
    if (w3 < 1.0) max_iterations = std::min<double>(max_iterations, std::ceil(log_fail / std::log(1.0 - w3)));
    max_iterations = std::max(max_iterations, config.min_iterations);
  }
  return max_iterations;
}

/// MSAC on a random subsample of the free points (owner -1). `others` are the planes already accepted:
/// a hypothesis must be near-orthogonal to all of them. A plane worth keeping has at least `min_fraction`
/// of the free points, which bounds the iterations needed to find it. Returns the inlier fraction of the
/// best hypothesis on the sample, 0 when none was found.
double ransac(const Workspace& ws, int n_free, double min_fraction, const std::vector<Plane>& others,
              const PlaneSegmentationConfig& config, detail::FastRandom& rng, Plane& best, int& iterations)
{
  using namespace detail;
  RansacSample& buffers = detail::threadScratch<RansacSample>();
  const int s = gatherRansacSample(ws, n_free, config, rng, buffers);
  if (s < 3) return 0.0;
  const int padded = (s + 3) / 4 * 4;
  const std::vector<float>&sx = buffers.sx, &sy = buffers.sy, &sz = buffers.sz, &st2 = buffers.st2;
  const double max_dot = std::sin(config.orthogonality_tolerance_deg * M_PI / 180.0);
  const double log_fail = std::log(1.0 - config.probability);
  float best_cost = std::numeric_limits<float>::infinity();
  int best_count = 0;
  const int max_iterations = iterationCap(config, min_fraction, log_fail);
  int needed = max_iterations;
  int it = 0;
  for (; it < max_iterations && (it < needed || it < config.min_iterations); ++it)
  {
    const int a = rng.below(s);
    int b = rng.below(s - 1);
    b += b >= a ? 1 : 0;
    int c = rng.below(s - 2);
    c += c >= std::min(a, b) ? 1 : 0;
    c += c >= std::max(a, b) ? 1 : 0;
    const Eigen::Vector3f pa(sx[a], sy[a], sz[a]);
    const Eigen::Vector3f ab = Eigen::Vector3f(sx[b], sy[b], sz[b]) - pa;
    const Eigen::Vector3f ac = Eigen::Vector3f(sx[c], sy[c], sz[c]) - pa;
    Eigen::Vector3f n = ab.cross(ac);
    const float nn = n.norm();
    // Nearly collinear samples give an arbitrary normal: skip them (sin of the angle < 0.05).
    if (!(nn > 0.05f * ab.norm() * ac.norm())) continue;
    n /= nn;
    bool orthogonal = true;
    for (const Plane& o : others) orthogonal = orthogonal && std::abs(n.cast<double>().dot(o.n)) <= max_dot;
    if (!orthogonal) continue;
    const F4 nx = splat4(n.x()), ny = splat4(n.y()), nz = splat4(n.z()), d = splat4(-n.dot(pa));
    F4 cost4 = splat4(0.0f);
    int count = 0;
    for (int k = 0; k < padded; k += 4)
    {
      const F4 r = nx * load4(&sx[k]) + ny * load4(&sy[k]) + nz * load4(&sz[k]) + d;
      const F4 r2 = r * r, t2 = load4(&st2[k]);
      const F4 in = less4(r2, t2);
      cost4 = cost4 + select4(in, r2, t2);  // MSAC: truncated quadratic loss
      count += count4(bits4(in));
    }
    float lanes[4];
    store4(lanes, cost4);
    const float cost = lanes[0] + lanes[1] + lanes[2] + lanes[3];
    if (cost < best_cost)
    {
      best_cost = cost;
      best_count = count;
      best.n = n.cast<double>();
      best.d = -n.dot(pa);
      const double w = static_cast<double>(count) / s;
      const double denom = std::log(std::max(1e-12, 1.0 - w * w * w));
      needed = denom < 0.0 ? static_cast<int>(std::ceil(log_fail / denom)) : config.max_iterations;
    }
  }
  iterations += it;
  return best_count >= 3 ? static_cast<double>(best_count) / s : 0.0;
}

PlaneSegmentationResult failure(PlaneSegmentationResult result, FitStatus status, const std::string& message)
{
  result.status = status;
  result.message = message;
  result.faces.clear();
  return result;
}

/// The usual input (MaskCrop's): every index in the cloud and ascending, every point valid. Gathers the
/// points into ws.x/y/z/organized without a test per point (the caller checked the index range); only when
/// a point turns out invalid is the list compacted. Returns the number of valid points; `ascending` tells
/// whether their indices ascend. The gather with a bounds test, validity and order bookkeeping per point was
/// 37 % of PlaneSegmentation on a 4.9k-point segment (rdtsc sections); this path is ~25 % faster (12 -> 9 TSC
/// cycles a point there, most of the rest waiting for the cloud's memory).
int gatherDense(const CloudView& cloud, const int* const idx, const int m, const int descents, Workspace& ws,
                bool& ascending)
{
  // Locals for everything the loops touch: the int store to organized[] may alias the CloudView's int
  // fields and the workspace's members, which would otherwise be reloaded for every point.
  float *const xs = ws.x, *const ys = ws.y, *const zs = ws.z;
  int* const organized = ws.organized;
  const std::uint8_t* const data = cloud.data;
  const std::size_t step = cloud.point_step;
  const int xo = cloud.x_offset, yo = cloud.y_offset, zo = cloud.z_offset;
  for (int i = 0; i < m; ++i)
  {
    const std::uint8_t* p = data + static_cast<std::size_t>(idx[i]) * step;
    xs[i] = detail::PointReader::readFloat(p + xo);
    ys[i] = detail::PointReader::readFloat(p + yo);
    zs[i] = detail::PointReader::readFloat(p + zo);
    organized[i] = idx[i];
  }
  int invalid = 0;
  for (int i = 0; i < m; ++i) invalid += !detail::usable(Eigen::Vector3f(xs[i], ys[i], zs[i]));
  int n = m;
  ascending = descents == 0;
  if (invalid > 0)
  {
    // Compact in place; the order is judged among the valid points only.
    n = 0;
    for (int i = 0; i < m; ++i)
    {
      const Eigen::Vector3f q(xs[i], ys[i], zs[i]);
      xs[n] = q.x();
      ys[n] = q.y();
      zs[n] = q.z();
      organized[n] = organized[i];
      n += detail::usable(q) ? 1 : 0;
    }
    ascending = true;
    for (int i = 1; i < n; ++i) ascending = ascending && organized[i] > organized[i - 1];
  }
  return n;
}

/// A depth image, indices in range: each point made from its pixel and depth (2 bytes read, not 12).
int gatherDepth(const CloudView& cloud, const int* const idx, const int m, Workspace& ws, bool& ascending)
{
  const detail::PointReader reader(cloud);
  float *const xs = ws.x, *const ys = ws.y, *const zs = ws.z;
  int* const organized = ws.organized;
  int n = 0, previous = -1;
  ascending = true;
  for (int i = 0; i < m; ++i)
  {
    const Eigen::Vector3f q = reader.point(idx[i]);
    xs[n] = q.x();
    ys[n] = q.y();
    zs[n] = q.z();
    organized[n] = idx[i];
    const bool ok = detail::usable(q);
    ascending = ascending && (!ok || idx[i] > previous);
    previous = ok ? idx[i] : previous;
    n += ok ? 1 : 0;
  }
  return n;
}

/// Indices outside the cloud or a cloud with padded rows: the gather with a test per point. Returns the
/// number of valid points and whether their indices ascend.
int gatherChecked(const CloudView& cloud, const std::vector<int>& indices, Workspace& ws, bool& ascending)
{
  const detail::PointReader reader(cloud);
  const int n_cloud = cloud.size();
  float *const xs = ws.x, *const ys = ws.y, *const zs = ws.z;
  int* const organized = ws.organized;
  int n = 0;
  ascending = true;
  int previous = -1;
  for (const int index : indices)
  {
    if (index < 0 || index >= n_cloud) continue;
    const Eigen::Vector3f q = reader.point(index);
    xs[n] = q.x();
    ys[n] = q.y();
    zs[n] = q.z();
    organized[n] = index;
    const bool ok = detail::usable(q);
    ascending = ascending && (!ok || index > previous);
    previous = ok ? index : previous;
    n += ok ? 1 : 0;
  }
  return n;
}

/// Gathers the valid points of `indices` into the workspace (absolute coordinates); returns their count.
/// Two passes that vectorise check the indices first (range, order), to pick gatherDense when they allow.
int gatherPoints(const CloudView& cloud, const std::vector<int>& indices, Workspace& ws, bool& ascending)
{
  const bool dense = cloud.row_step == cloud.width * cloud.point_step;
  const int n_cloud = cloud.size();
  const int m = static_cast<int>(indices.size());
  const int* const idx = indices.data();
  int lo_index = m > 0 ? idx[0] : 0, hi_index = lo_index, descents = 0;
  for (int i = 1; i < m; ++i)
  {
    lo_index = std::min(lo_index, idx[i]);
    hi_index = std::max(hi_index, idx[i]);
    descents += idx[i] <= idx[i - 1];
  }
  const bool in_range = m > 0 && lo_index >= 0 && hi_index < n_cloud;
  if (in_range && cloud.isDepthImage()) return gatherDepth(cloud, idx, m, ws, ascending);
  if (dense && in_range) return gatherDense(cloud, idx, m, descents, ws, ascending);
  return gatherChecked(cloud, indices, ws, ascending);
}

/// Coordinates relative to the first point and the z^2-growing band, 4 points at a time (reads and writes
/// up to 3 points past n, which the workspace has room for); sets ws.origin, ws.n and ws.padded.
void makeRelative(Workspace& ws, int n, float inv_range2)
{
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  if (n > 0) origin = Eigen::Vector3f(ws.x[0], ws.y[0], ws.z[0]);
  {
    using namespace detail;
    const F4 ox = splat4(origin.x()), oy = splat4(origin.y()), oz = splat4(origin.z());
    const F4 t0 = splat4(ws.t0), k = splat4(inv_range2), one = splat4(1.0f);
    for (int i = 0; i < n; i += 4)
    {
      const F4 z = load4(&ws.z[i]);
      const F4 s2 = k * z * z;
      store4(&ws.t[i], t0 * select4(less4(one, s2), s2, one));
      store4(&ws.x[i], load4(&ws.x[i]) - ox);
      store4(&ws.y[i], load4(&ws.y[i]) - oy);
      store4(&ws.z[i], z - oz);
    }
  }
  ws.origin = origin.cast<double>();
  ws.n = n;
  ws.padded = (n + 3) / 4 * 4;
}

/// The refit's subsample and its gathered copy: per-thread scratch.
struct RefitBuffers
{
  std::vector<int> points;
  Sample sample;
};

/// Refit of a plane on a subsample of the points owned by `owner` (`available` of them), normal towards the camera.
Plane refitOwned(const Workspace& ws, float owner, int available, const Plane& plane, int iterations,
                 const PlaneSegmentationConfig& config, detail::FastRandom& rng, RefitBuffers& buffers,
                 bool inverse_depth = false)
{
  subsample(ws, owner, available, config.refit_sample_size, rng, buffers.points);
  buffers.sample.gather(ws, buffers.points, static_cast<float>(config.refit_band_scale), inverse_depth);
  Plane refitted = refit(buffers.sample, plane, iterations, config.noise_along_ray, inverse_depth);
  orientTowardsCamera(refitted, ws.origin);
  return refitted;
}

/// A refitted candidate against the planes already accepted: near-orthogonal to each, and convex: each face
/// lies behind the other's plane, which rules out a floor or wall seen through the mask (the box stands in
/// front of it).
bool fitsAccepted(const Plane& plane, const std::vector<Plane>& planes, const Workspace& ws,
                  const PlaneSegmentationConfig& config, double max_dot)
{
  bool keep = true;
  for (const Plane& o : planes)
  {
    const double tol = 2.0 * config.threshold(std::max(o.centroid.z(), plane.centroid.z()) + ws.origin.z());
    keep = keep && std::abs(plane.n.dot(o.n)) <= max_dot;
    keep = keep && sideOf(plane, o.centroid) <= tol && sideOf(o, plane.centroid) <= tol;
  }
  return keep;
}

/// Up to three planes in the order a ray meets them. For a point with signed residual r to a plane at distance s
/// from the camera, r / s = 1 - |p - c| / (distance along the point's ray to the plane): the larger r / s, the farther
/// along the ray the plane lies, whatever the point's measured depth (its noise moves it along the same ray);
/// r / s >= 1: the ray never reaches the plane from its camera side.
struct RayOrder
{
  detail::F4 coeff[3][4];
  float inv_s[3] = {0.0f, 0.0f, 0.0f};
  int n = 0;

  RayOrder(const std::vector<Plane>& planes, const Workspace& ws)
  {
    for (const Plane& p : planes) add(p, ws);
  }
  void add(const Plane& p, const Workspace& ws)
  {
    splatPlane(p, coeff[n]);
    inv_s[n] = static_cast<float>(1.0 / std::max(1e-6, sideOf(p, -ws.origin)));
    ++n;
  }
  /// Lanes i..i+3: the plane farthest along each point's ray (-1 where the ray reaches none) and |r| to it.
  void farthest(const Workspace& ws, int i, detail::F4& best_j, detail::F4& best_r) const
  {
    using namespace detail;
    const F4 x = load4(&ws.x[i]), y = load4(&ws.y[i]), z = load4(&ws.z[i]), one = splat4(1.0f);
    F4 best_q = splat4(-std::numeric_limits<float>::max());
    best_r = splat4(std::numeric_limits<float>::max());
    best_j = splat4(-1.0f);
    for (int j = 0; j < n; ++j)
    {
      const F4 r = coeff[j][0] * x + coeff[j][1] * y + coeff[j][2] * z + coeff[j][3];
      const F4 q = r * splat4(inv_s[j]);
      const F4 farther = and4(less4(best_q, q), less4(q, one));
      best_q = select4(farther, q, best_q);
      best_r = select4(farther, abs4(r), best_r);
      best_j = select4(farther, splat4(static_cast<float>(j)), best_j);
    }
  }
};

/// The share of the points plane k claimed whose ray sees it (it lies farther along the ray than every plane
/// before it; see assignSeenFace). A true further face is where the rays see it: 0.97-1.0 of its points in the
/// corner and oblique views. A "face" that RANSAC made of the first face's own noise (at 5 m its band is 13 cm,
/// a third of a small box's width, and the ~5 % of its points outside it fit a crossing plane) crosses the first
/// plane, and the rays see it on one side of the crossing only: 0.34-0.62 in the far views.
double seenShare(const Workspace& ws, const Plane& plane, float k, const std::vector<Plane>& before)
{
  using namespace detail;
  if (before.size() > 2) return 0.0;
  RayOrder order(before, ws);
  order.add(plane, ws);
  const F4 lo = splat4(k - 0.5f), hi = splat4(k + 0.5f), self = splat4(static_cast<float>(before.size()));
  int claimed = 0, seen = 0;
  for (int i = 0; i < ws.padded; i += 4)
  {
    const F4 o = load4(&ws.owner[i]);
    const F4 mine = and4(less4(lo, o), less4(o, hi));
    F4 best_j, best_r;
    order.farthest(ws, i, best_j, best_r);
    const F4 is_self = and4(less4(self - splat4(0.5f), best_j), less4(best_j, self + splat4(0.5f)));
    claimed += count4(bits4(mine));
    seen += count4(bits4(and4(mine, is_self)));
  }
  return claimed > 0 ? static_cast<double>(seen) / claimed : 0.0;
}

/// How bent the points one plane owns are across it: r ~ a + b h + c h^2 (r the residual, h the horizontal
/// coordinate along the plane; on at most 512 of them), |c| over its standard error. Two faces at an angle inside
/// one band (the bay's junction box on its vertical edge at 4.1-4.4 m: one plane, resolved, 0.47 x 0.45 m) bend
/// them by the fold's depth: 20-26 there; single faces 0.2-3.2 in the bench frame (one unresolved 9.6).
double foldAcross(const Workspace& ws, const Plane& plane, float owner, const Eigen::Vector3d& up)
{
  const Eigen::Vector3d across = up.cross(plane.n);
  if (across.norm() < 0.1) return 0.0;  // a level plane: no vertical fold across it
  const Eigen::Vector3d h_dir = across.normalized();
  // The normal equations' sums as scalars (an Eigen 3x3 accumulated per point stayed in memory: 0.4 of the upright
  // surface's time in bench_chain); h and r in float relative to the centroid, the sums in double.
  const Eigen::Vector3f hf = h_dir.cast<float>(), nf = plane.n.cast<float>(), cf = plane.centroid.cast<float>();
  const float rf = static_cast<float>(plane.n.dot(plane.centroid) + plane.d);
  double s1 = 0.0, sh = 0.0, sh2 = 0.0, sh3 = 0.0, sh4 = 0.0, sr = 0.0, shr = 0.0, sh2r = 0.0, rr = 0.0;
  int m = 0;
  const int step = std::max(1, ws.n / 512);
  for (int i = 0; i < ws.n; i += step)
  {
    if (ws.owner[i] != owner) continue;
    const float dx = ws.x[i] - cf.x(), dy = ws.y[i] - cf.y(), dz = ws.z[i] - cf.z();
    const double h = hf.x() * dx + hf.y() * dy + hf.z() * dz, r = nf.x() * dx + nf.y() * dy + nf.z() * dz + rf;
    const double h2 = h * h;
    s1 += 1.0;
    sh += h;
    sh2 += h2;
    sh3 += h2 * h;
    sh4 += h2 * h2;
    sr += r;
    shr += h * r;
    sh2r += h2 * r;
    rr += r * r;
    ++m;
  }
  if (m < 20) return 0.0;
  Eigen::Matrix3d a;
  a << s1, sh, sh2, sh, sh2, sh3, sh2, sh3, sh4;
  const Eigen::Vector3d rhs(sr, shr, sh2r);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(a);
  const Eigen::Vector3d beta = ldlt.solve(rhs);
  const double var = std::max(0.0, rr - beta.dot(rhs)) / (m - 3);
  const double var_c = var * ldlt.solve(Eigen::Vector3d::UnitZ())(2);  // (A^-1)_cc
  return var_c > 0.0 && beta.allFinite() ? std::abs(beta(2)) / std::sqrt(var_c) : 0.0;
}

/// The surface fit is also tried for one resolved plane whose band is this wide (a box seen on its edge then fits
/// inside it: from 2.8 m) and whose points bend across it by this many standard errors (foldAcross).
constexpr double kFoldBand = 0.04, kMinFold = 6.0;

/// Points of the upright surface's fit: it only tells the faces apart, and the bay scene's figures were the same with
/// 256 as with 1024 (whole boxes beyond 4 m 94.8 %) at a third of the cost; 128 lost far faces (upright_surface.cpp).
constexpr int kSurfacePoints = 256;

/// The faces of the box's visible surface about config.up (detail::UprightSurface) where the search's planes may
/// hold several faces in one (the dominant one unresolved, or one plane bent across, foldAcross) and the surface
/// explains the points better with at least two faces; empty otherwise. Their planes are left to the last refit.
std::vector<Plane> uprightSurfaceFaces(const Workspace& ws, const std::vector<Plane>& planes,
                                       const PlaneSegmentationConfig& config)
{
  const bool folded = planes.size() == 1 && config.threshold(planes[0].centroid.z() + ws.origin.z()) >= kFoldBand &&
                      foldAcross(ws, planes[0], 0.0f, config.up.normalized()) >= kMinFold;
  if (planes[0].resolved && !folded) return {};
  detail::SurfacePoints points;
  points.x = ws.x;
  points.y = ws.y;
  points.z = ws.z;
  points.t = ws.t;
  points.n = ws.n;
  points.origin = ws.origin;
  const detail::UprightSurface surface(points, config.up, kSurfacePoints);
  detail::SurfaceModel greedy;
  greedy.planes = static_cast<int>(planes.size());
  for (int j = 0; j < greedy.planes; ++j)
  {
    greedy.n[j] = planes[j].n;
    greedy.d[j] = planes[j].d;
  }
  surface.score(greedy);
  const detail::SurfaceModel m = surface.fit();
  if (!(m.cost < greedy.cost)) return {};
  const int n = ws.n;
  const int needed_extra = std::max(config.min_inliers, static_cast<int>(std::ceil(config.min_face_fraction * n)));
  const double scale = static_cast<double>(n) / std::max(1, surface.size());  // the counts are of the subsample
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int p, int q) { return m.counts[p] > m.counts[q]; });
  std::vector<Plane> faces;
  for (int k = 0; k < 3; ++k)
  {
    const int j = order[k];
    if (m.counts[j] * scale < (k == 0 ? config.min_inliers : needed_extra)) continue;
    Plane f;
    f.n = m.n[j];
    f.d = m.d[j];
    f.resolved = false;  // the last refit, in inverse depth, from the points the surface gives it
    faces.push_back(f);
  }
  // One face is what the greedy search fits as well (its last refit is the ML plane); the surface is for the faces it
  // did not tell apart (the harder set's far views 89.0 % this way, 88.3 % taking one-face surfaces).
  if (faces.size() < 2) faces.clear();
  return faces;
}

/// A further face must be seen at this share of its points (seenShare); far views 88 -> 90 % with the check.
constexpr double kMinSeenShare = 0.7;

/// Greedy extraction of up to max_planes planes among the free points: RANSAC, refit, the checks against
/// the planes found so far, then the plane claims its inliers (owner = its index). Adds the RANSAC
/// iterations to `iterations`.
std::vector<Plane> findPlanes(Workspace& ws, const PlaneSegmentationConfig& config, detail::FastRandom& rng,
                              RefitBuffers& refit_buffers, int& iterations)
{
  const int n = ws.n;
  std::vector<Plane> planes;
  const double max_dot = std::sin(config.orthogonality_tolerance_deg * M_PI / 180.0);
  int n_free = n;
  for (int k = 0; k < config.max_planes; ++k)
  {
    const int needed = k == 0 ? config.min_inliers
                              : std::max(config.min_inliers, static_cast<int>(std::ceil(config.min_face_fraction * n)));
    if (n_free < needed) break;
    Plane plane;
    const double fraction =
        ransac(ws, n_free, k == 0 ? 0.0 : static_cast<double>(needed) / n_free, planes, config, rng, plane, iterations);
    // The sample already tells whether the plane can have enough inliers (half of it, for sampling noise).
    if (fraction <= 0.0 || fraction * n_free < 0.5 * needed) break;
    plane = refitOwned(ws, -1.0f, n_free, plane, config.refit_iterations, config, rng, refit_buffers);
    if (!fitsAccepted(plane, planes, ws, config, max_dot)) break;
    // Claim the inliers in the same pass that counts them; give them back if there are too few.
    plane.inliers = claimInliers(ws, plane, static_cast<float>(k));
    if (plane.inliers < needed || (k > 0 && seenShare(ws, plane, static_cast<float>(k), planes) < kMinSeenShare))
    {
      for (int i = 0; i < ws.padded; ++i) ws.owner[i] = ws.owner[i] == k ? -1.0f : ws.owner[i];
      break;
    }
    n_free -= plane.inliers;
    planes.push_back(plane);
  }
  return planes;
}

/// Every point to the face its ray sees (within that plane's band, else none); counts[j]: the points of plane j.
/// The planes are faces of one convex box (fitsAccepted), and a ray enters a convex body through the last of its
/// face planes it crosses: the face seen is the plane farthest along the ray. That depends on the ray alone, not
/// on the point's noisy depth, so points near the fold between two faces are split at the fold. The plane each
/// point fits best (the smaller residual) split them by the noise instead, which at 4 m (an 8 cm band, as deep as
/// a small box) gave a face a strip of its neighbour: the bay's whole boxes up to 4 m 79.4 -> 88.2 % (with seenShare).
void assignSeenFace(Workspace& ws, const RayOrder& order, int (&counts)[3])
{
  using namespace detail;
  const F4 none = splat4(-1.0f);
  for (int i = 0; i < ws.padded; i += 4)
  {
    F4 best_j, best_r;
    order.farthest(ws, i, best_j, best_r);
    const F4 owner = select4(less4(best_r, load4(&ws.t[i])), best_j, none);
    store4(&ws.owner[i], owner);
    for (int j = 0; j < order.n; ++j)
    {
      const F4 mine = splat4(static_cast<float>(j));
      counts[j] += count4(bits4(and4(less4(owner, mine + splat4(0.5f)), less4(mine - splat4(0.5f), owner))));
    }
  }
}

/// The inliers of plane j among the points it owns (any point when it is the only plane), as organized
/// indices in gathered order, 4 lanes at a time and written branch-free (every lane is stored, the count
/// advances only for inliers). Returns the sum of their squared residuals.
double collectInliers(const Workspace& ws, const detail::F4 (&coeff)[4], int j, int n_planes, std::vector<int>& out)
{
  using namespace detail;
  const F4 lo = splat4(j - 0.5f), hi = splat4(j + 0.5f);
  out.resize(static_cast<std::size_t>(ws.padded));
  int* dst = out.data();
  int count = 0;
  F4 r2sum = splat4(0.0f);
  for (int i = 0; i < ws.padded; i += 4)
  {
    const F4 r = ws.absResidual4(coeff, i);
    F4 in = less4(r, load4(&ws.t[i]));
    if (n_planes > 1)
    {
      const F4 owner = load4(&ws.owner[i]);
      in = and4(in, and4(less4(lo, owner), less4(owner, hi)));
    }
    r2sum = r2sum + select4(in, r * r, splat4(0.0f));
    const int bits = bits4(in);
    dst[count] = ws.organized[i];
    count += bits & 1;
    dst[count] = ws.organized[i + 1];
    count += (bits >> 1) & 1;
    dst[count] = ws.organized[i + 2];
    count += (bits >> 2) & 1;
    dst[count] = ws.organized[i + 3];
    count += (bits >> 3) & 1;
  }
  out.resize(static_cast<std::size_t>(count));
  float lanes[4];
  store4(lanes, r2sum);
  return static_cast<double>(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
}

/// The faces in camera coordinates, into result.faces; a later face with too few inliers is dropped, the
/// dominant one failing that fails the segment.
PlaneSegmentationResult finishFaces(PlaneSegmentationResult result, std::vector<PlaneFace>& faces,
                                    const std::vector<Plane>& planes, const double (&sum2)[3], const Workspace& ws,
                                    bool ascending, const PlaneSegmentationConfig& config)
{
  const int n = ws.n;
  for (int j = 0; j < static_cast<int>(planes.size()); ++j)
  {
    PlaneFace& face = faces[j];
    if (face.inliers.size() < static_cast<std::size_t>(config.min_inliers))
    {
      if (j > 0) continue;
      std::ostringstream msg;
      msg << "the dominant plane kept only " << face.inliers.size() << " inliers after the refit";
      return failure(result, FitStatus::kNoPlane, msg.str());
    }
    face.normal = planes[j].n;
    face.offset = planes[j].d - planes[j].n.dot(ws.origin);
    face.centroid = planes[j].centroid + ws.origin;
    if (!ascending) std::sort(face.inliers.begin(), face.inliers.end());  // output follows the input order
    face.inlier_ratio = static_cast<double>(face.inliers.size()) / n;
    face.rms = std::sqrt(sum2[j] / face.inliers.size());
    result.faces.push_back(std::move(face));
  }
  return result;
}
}  // namespace

PlaneSegmentationResult segmentPlanes(const CloudView& cloud, const std::vector<int>& indices,
                                      const PlaneSegmentationConfig& config)
{
  const std::string config_problem = config.validate();
  if (!config_problem.empty()) throw ConfigError("plane_segmentation", config_problem);
  PlaneSegmentationResult result;
  const std::string cloud_problem = cloud.validate();
  if (!cloud_problem.empty()) return failure(result, FitStatus::kInvalidInput, "cloud: " + cloud_problem);

  // Gather the valid points once; every later pass reads this compact buffer. Per-thread scratch: a
  // frame's segments reuse it instead of allocating (and page-faulting) megabytes each.
  Workspace& ws = detail::threadScratch<Workspace>();
  // Room for the 4-lane passes to read (and ignore) up to 3 points past the end.
  ws.reserve(indices.size() + 4);
  ws.t0 = static_cast<float>(config.distance_threshold);
  const float inv_range2 = config.threshold_grows_with_range
                               ? static_cast<float>(1.0 / (config.threshold_range_m * config.threshold_range_m))
                               : 0.0f;
  bool ascending = true;
  const int n = gatherPoints(cloud, indices, ws, ascending);
  makeRelative(ws, n, inv_range2);
  result.n_points = n;
  if (n < config.min_inliers)
  {
    std::ostringstream msg;  // only on failure: a stream costs a locale lookup
    msg << "segment has " << n << " valid points, fewer than min_inliers " << config.min_inliers;
    return failure(result, n == 0 && !indices.empty() ? FitStatus::kAllInvalid : FitStatus::kTooFewPoints, msg.str());
  }
  for (int i = n; i < ws.padded; ++i) ws.x[i] = ws.y[i] = ws.z[i] = ws.t[i] = 0.0f;  // band 0: never an inlier
  std::fill(ws.owner, ws.owner + ws.padded, -1.0f);

  detail::FastRandom rng(config.seed);
  RefitBuffers& refit_buffers = detail::threadScratch<RefitBuffers>();
  std::vector<Plane> planes = findPlanes(ws, config, rng, refit_buffers, result.iterations);
  if (planes.empty())
  {
    std::ostringstream msg;
    msg << "no plane with at least " << config.min_inliers << " inliers among " << n << " points";
    return failure(result, FitStatus::kNoPlane, msg.str());
  }

  // A small far box fits inside one band (the white box at 4 m: its three faces within 8 cm of one plane across
  // them), and the greedy search then takes that plane; where the boxes stand upright and the dominant face is not
  // resolved (Moments::plane), or is one plane whose points bend across it (foldAcross), the box's visible surface is
  // fitted as one model, and kept where it explains the points better (uprightSurfaceFaces).
  std::vector<Plane> surface_faces;
  if (config.upright_surface && !config.up.isZero()) surface_faces = uprightSurfaceFaces(ws, planes, config);
  const bool surface = !surface_faces.empty();
  if (surface) planes = surface_faces;
  const int n_planes = static_cast<int>(planes.size());
  detail::F4 coeff[3][4];
  for (int j = 0; j < n_planes; ++j) splatPlane(planes[j], coeff[j]);
  if (n_planes > 1 || surface)
  {
    // Give every point to the face its ray sees and refit once, so no face keeps a strip of its neighbour.
    int counts[3] = {0, 0, 0};
    assignSeenFace(ws, RayOrder(planes, ws), counts);
    for (int j = 0; j < n_planes; ++j)
    {
      if (!surface)
        planes[j] = refitOwned(ws, static_cast<float>(j), counts[j], planes[j], 1, config, rng, refit_buffers);
      planes[j].inliers = counts[j];
    }
    if (surface)
    {
      // The joint fit's planes stay; their centroids from the points each owns, onto the plane.
      Eigen::Vector3d sum[3] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
      for (int i = 0; i < ws.n; ++i)
        if (ws.owner[i] >= 0.0f) sum[static_cast<int>(ws.owner[i])] += ws.point(i).cast<double>();
      for (int j = 0; j < n_planes; ++j)
      {
        const Eigen::Vector3d c = sum[j] / std::max(1, counts[j]);
        planes[j].centroid = c - (planes[j].n.dot(c) + planes[j].d) * planes[j].n;
      }
    }
    for (int j = 0; j < n_planes; ++j) splatPlane(planes[j], coeff[j]);
  }
  if (config.final_inverse_depth_refit)
  {
    // Once the faces are found and each point has its face, each face that is not resolved (where the search fell
    // back to orthogonal regression) gets its plane again from its own points in inverse depth (refit). Orthogonal
    // regression turns a small far face towards the camera (from the true pixels of the bay's small boxes: within
    // 2 deg in 28 % / 0 % of views at 3-4 / 4-6 m, the inverse-depth plane in 100 % / 100 %), but it holds the
    // search together: the inverse-depth plane, used there, leans into the strip of the neighbouring face inside
    // the band and takes its points (a small box seen on its corner at 4 m became one plane of both faces). So it
    // comes last. eval_accuracy --hard --upright: far 66 -> 88 %; the bay's whole boxes 76.5 / 80.3 -> 79.4 / 83.4 %
    // (up to / beyond 4 m).
    for (int j = 0; j < n_planes; ++j)
    {
      // A resolved face's C^-1 r is already the ray model's plane (its points' rays all but parallel); a second
      // subsample would only add its own noise (a cabinet at 2.5 m: 0.08 -> 0.21 deg on one seed).
      if (planes[j].resolved) continue;
      const int owned = planes[j].inliers;
      planes[j] = refitOwned(ws, static_cast<float>(j), owned, planes[j], kFinalRefitIterations, config, rng,
                             refit_buffers, true);
      planes[j].inliers = owned;
    }
    for (int j = 0; j < n_planes; ++j) splatPlane(planes[j], coeff[j]);
  }

  // Output pass: the inliers of each final plane, then the faces in camera coordinates.
  std::vector<PlaneFace> faces(static_cast<std::size_t>(n_planes));
  double sum2[3] = {0.0, 0.0, 0.0};
  for (int j = 0; j < n_planes; ++j) sum2[j] = collectInliers(ws, coeff[j], j, n_planes, faces[j].inliers);
  return finishFaces(std::move(result), faces, planes, sum2, ws, ascending, config);
}

}  // namespace core
}  // namespace substation_perception
