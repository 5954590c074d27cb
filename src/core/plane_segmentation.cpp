#include "substation_perception/core/plane_segmentation.h"

#include "cloud_access.h"
#include "fast_random.h"
#include "substation_perception/core/config_error.h"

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
  if (!(distance_threshold > 0.0) || !std::isfinite(distance_threshold))
    return "distance_threshold: must be positive";
  if (!(threshold_range_m > 0.0)) return "threshold_range_m: must be positive";
  if (max_iterations < 1) return "max_iterations: must be >= 1";
  if (min_iterations < 1 || min_iterations > max_iterations) return "min_iterations: must be in [1, max_iterations]";
  if (!(probability > 0.0 && probability < 1.0)) return "probability: must be in (0, 1)";
  if (sample_size < 10) return "sample_size: must be >= 10";
  if (refit_iterations < 1) return "refit_iterations: must be >= 1";
  if (refit_sample_size != 0 && refit_sample_size < 50) return "refit_sample_size: must be 0 (all) or >= 50";
  if (max_planes < 1 || max_planes > 3) return "max_planes: must be 1, 2 or 3";
  if (min_inliers < 3) return "min_inliers: must be >= 3";
  if (!(min_face_fraction >= 0.0 && min_face_fraction < 1.0)) return "min_face_fraction: must be in [0, 1)";
  if (!(orthogonality_tolerance_deg > 0.0 && orthogonality_tolerance_deg < 45.0))
    return "orthogonality_tolerance_deg: must be in (0, 45)";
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

  /// Least-squares plane; false when there is no weight or the points are collinear.
  bool plane(Eigen::Vector3d& normal, double& offset, Eigen::Vector3d& centroid) const
  {
    if (!(w > 0.0)) return false;
    centroid = Eigen::Vector3d(sx, sy, sz) / w;
    Eigen::Matrix3d c;
    c << xx / w, xy / w, xz / w, xy / w, yy / w, yz / w, xz / w, yz / w, zz / w;
    c -= centroid * centroid.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(c);
    if (!(eig.eigenvalues()(1) > 0.0) || eig.eigenvalues()(1) < 1e-6 * eig.eigenvalues()(2)) return false;
    normal = eig.eigenvectors().col(0).normalized();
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
};

/// The points of a segment, gathered once as structure of arrays (so the per-point passes vectorize),
/// relative to the first point (floats keep sub-micron precision), padded to a multiple of kLanes with
/// points that are never inliers (band 0).
constexpr int kLanes = 8;
struct Workspace
{
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<float> x, y, z;
  std::vector<float> t;           // inlier band at the point's depth
  std::vector<int> organized;     // organized index of each gathered point
  std::vector<std::int32_t> owner;  // plane index, -1 none
  int n = 0;                      // real points (the arrays hold n rounded up to kLanes)
  float t0 = 0.005f;

  Eigen::Vector3f point(int i) const { return Eigen::Vector3f(x[i], y[i], z[i]); }
  float residual(const Eigen::Vector3f& nf, float d, int i) const { return nf.x() * x[i] + nf.y() * y[i] + nf.z() * z[i] + d; }
};

inline double tukey(double r, double t)
{
  const double q = r / t;
  const double a = 1.0 - q * q;
  return a > 0.0 ? a * a : 0.0;
}

/// Signed distance of a point to a plane, both relative to the workspace origin (> 0: camera side).
inline double sideOf(const Plane& plane, const Eigen::Vector3d& p) { return plane.n.dot(p) + plane.d; }

/// Normal towards the camera: the camera (at -origin in workspace coordinates) is on the positive side.
void orientTowardsCamera(Plane& plane, const Eigen::Vector3d& origin)
{
  if (sideOf(plane, -origin) < 0.0)
  {
    plane.n = -plane.n;
    plane.d = -plane.d;
  }
}

/// Up to `count` random points with owner == `owner` (all of them, in order, when there are fewer).
void subsample(const Workspace& ws, int owner, int available, int count, detail::FastRandom& rng, std::vector<int>& out)
{
  out.clear();
  if (count <= 0 || available <= count)
  {
    for (int i = 0; i < ws.n; ++i)
      if (ws.owner[i] == owner) out.push_back(i);
    return;
  }
  // Rejection sampling: cheap while the wanted points are not too rare (the caller checks that).
  out.reserve(static_cast<std::size_t>(count));
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < 64 * count; ++tries)
  {
    const int i = rng.below(ws.n);
    if (ws.owner[i] == owner) out.push_back(i);
  }
}

/// Iteratively reweighted least squares: Tukey weights inside the band times the noise weight (t0 / t)^2.
Plane refit(const Workspace& ws, const std::vector<int>& points, Plane plane, int iterations)
{
  for (int it = 0; it < iterations; ++it)
  {
    Moments weighted;
    const Eigen::Vector3f n = plane.n.cast<float>();
    const float d = static_cast<float>(plane.d);
    for (const int i : points)
    {
      const float r = ws.residual(n, d, i);
      const float t = ws.t[i];
      if (std::abs(r) >= t) continue;
      const float rel = ws.t0 / t;
      weighted.add(tukey(r, t) * rel * rel, ws.point(i));
    }
    Plane next;
    if (!weighted.plane(next.n, next.d, next.centroid)) break;
    if (next.n.dot(plane.n) < 0.0)
    {
      next.n = -next.n;
      next.d = -next.d;
    }
    plane = next;
  }
  return plane;
}

/// Inliers of a plane among the points with owner == -1, marked with `mark` (-1: count only). One
/// branch-free pass in kLanes independent lanes, which the compiler turns into SIMD.
int labelInliers(Workspace& ws, const Plane& plane, std::int32_t mark)
{
  const float nx = static_cast<float>(plane.n.x()), ny = static_cast<float>(plane.n.y());
  const float nz = static_cast<float>(plane.n.z()), d = static_cast<float>(plane.d);
  const int padded = static_cast<int>(ws.x.size());
  int lanes[kLanes] = {0};
  for (int i = 0; i < padded; i += kLanes)
  {
    for (int l = 0; l < kLanes; ++l)
    {
      const int k = i + l;
      const float r = nx * ws.x[k] + ny * ws.y[k] + nz * ws.z[k] + d;
      const bool in = ws.owner[k] < 0 && std::abs(r) < ws.t[k];
      lanes[l] += in ? 1 : 0;
      if (mark >= 0) ws.owner[k] = in ? mark : ws.owner[k];
    }
  }
  int count = 0;
  for (int l = 0; l < kLanes; ++l) count += lanes[l];
  return count;
}

/// MSAC on a random subsample of the free points (owner -1). `others` are the planes already accepted:
/// a hypothesis must be near-orthogonal to all of them. Returns false when no hypothesis was found.
bool ransac(const Workspace& ws, int n_free, const std::vector<Plane>& others, const PlaneSegmentationConfig& config,
            detail::FastRandom& rng, Plane& best, int& iterations)
{
  std::vector<int> sample;
  subsample(ws, -1, n_free, config.sample_size, rng, sample);
  const int s = static_cast<int>(sample.size());
  if (s < 3) return false;
  const int padded = (s + kLanes - 1) / kLanes * kLanes;
  std::vector<float> sx(padded, 0.0f), sy(padded, 0.0f), sz(padded, 0.0f), st2(padded, 0.0f);
  for (int k = 0; k < s; ++k)
  {
    const int i = sample[k];
    sx[k] = ws.x[i];
    sy[k] = ws.y[i];
    sz[k] = ws.z[i];
    st2[k] = ws.t[i] * ws.t[i];
  }
  const double max_dot = std::sin(config.orthogonality_tolerance_deg * M_PI / 180.0);
  const double log_fail = std::log(1.0 - config.probability);
  float best_cost = std::numeric_limits<float>::infinity();
  int best_count = 0;
  int needed = config.max_iterations;
  int it = 0;
  for (; it < config.max_iterations && (it < needed || it < config.min_iterations); ++it)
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
    const float d = -n.dot(pa);
    float cost_lanes[kLanes] = {0};
    int count_lanes[kLanes] = {0};
    for (int k = 0; k < padded; k += kLanes)
    {
      for (int l = 0; l < kLanes; ++l)
      {
        const float r = n.x() * sx[k + l] + n.y() * sy[k + l] + n.z() * sz[k + l] + d;
        const float r2 = r * r;
        const bool in = r2 < st2[k + l];
        cost_lanes[l] += in ? r2 : st2[k + l];
        count_lanes[l] += in ? 1 : 0;
      }
    }
    float cost = 0.0f;
    int count = 0;
    for (int l = 0; l < kLanes; ++l)
    {
      cost += cost_lanes[l];
      count += count_lanes[l];
    }
    if (cost < best_cost)
    {
      best_cost = cost;
      best_count = count;
      best.n = n.cast<double>();
      best.d = d;
      const double w = static_cast<double>(count) / s;
      const double denom = std::log(std::max(1e-12, 1.0 - w * w * w));
      needed = denom < 0.0 ? static_cast<int>(std::ceil(log_fail / denom)) : config.max_iterations;
    }
  }
  iterations += it;
  return best_count >= 3;
}

PlaneSegmentationResult failure(PlaneSegmentationResult result, FitStatus status, const std::string& message)
{
  result.status = status;
  result.message = message;
  result.faces.clear();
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

  // Gather the valid points once; every later pass reads this compact buffer.
  Workspace ws;
  const detail::PointReader reader(cloud);
  const int n_cloud = cloud.size();
  const std::size_t reserve = indices.size() + kLanes;
  ws.x.reserve(reserve);
  ws.y.reserve(reserve);
  ws.z.reserve(reserve);
  ws.t.reserve(reserve);
  ws.organized.reserve(indices.size());
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  ws.t0 = static_cast<float>(config.distance_threshold);
  const float inv_range2 = static_cast<float>(1.0 / (config.threshold_range_m * config.threshold_range_m));
  for (const int index : indices)
  {
    if (index < 0 || index >= n_cloud) continue;
    const Eigen::Vector3f q = reader.point(index);
    if (!detail::usable(q)) continue;
    if (ws.organized.empty()) origin = q;
    ws.x.push_back(q.x() - origin.x());
    ws.y.push_back(q.y() - origin.y());
    ws.z.push_back(q.z() - origin.z());
    const float s2 = config.threshold_grows_with_range ? std::max(1.0f, q.z() * q.z() * inv_range2) : 1.0f;
    ws.t.push_back(ws.t0 * s2);
    ws.organized.push_back(index);
  }
  ws.origin = origin.cast<double>();
  const int n = static_cast<int>(ws.organized.size());
  ws.n = n;
  result.n_points = n;
  std::ostringstream msg;
  if (n < config.min_inliers)
  {
    msg << "segment has " << n << " valid points, fewer than min_inliers " << config.min_inliers;
    return failure(result, n == 0 && !indices.empty() ? FitStatus::kAllInvalid : FitStatus::kTooFewPoints, msg.str());
  }
  const int padded = (n + kLanes - 1) / kLanes * kLanes;
  ws.x.resize(padded, 0.0f);
  ws.y.resize(padded, 0.0f);
  ws.z.resize(padded, 0.0f);
  ws.t.resize(padded, 0.0f);  // band 0: padding is never an inlier
  ws.owner.assign(static_cast<std::size_t>(padded), -1);

  detail::FastRandom rng(config.seed);
  std::vector<Plane> planes;
  std::vector<int> refit_points;
  const double max_dot = std::sin(config.orthogonality_tolerance_deg * M_PI / 180.0);
  int n_free = n;
  for (int k = 0; k < config.max_planes; ++k)
  {
    const int needed = k == 0 ? config.min_inliers
                              : std::max(config.min_inliers, static_cast<int>(std::ceil(config.min_face_fraction * n)));
    if (n_free < needed) break;
    Plane plane;
    if (!ransac(ws, n_free, planes, config, rng, plane, result.iterations)) break;
    subsample(ws, -1, n_free, config.refit_sample_size, rng, refit_points);
    plane = refit(ws, refit_points, plane, config.refit_iterations);
    orientTowardsCamera(plane, ws.origin);
    bool keep = true;
    for (const Plane& o : planes)
    {
      // Near-orthogonal after the refit, and convex: each face lies behind the other's plane, which
      // rules out a floor or wall seen through the mask (the box stands in front of it).
      const double tol = 2.0 * config.threshold(std::max(o.centroid.z(), plane.centroid.z()) + ws.origin.z());
      keep = keep && std::abs(plane.n.dot(o.n)) <= max_dot;
      keep = keep && sideOf(plane, o.centroid) <= tol && sideOf(o, plane.centroid) <= tol;
    }
    if (!keep) break;
    // Claim the inliers in the same pass that counts them; give them back if there are too few.
    plane.inliers = labelInliers(ws, plane, static_cast<std::int32_t>(k));
    if (plane.inliers < needed)
    {
      for (int i = 0; i < padded; ++i) ws.owner[i] = ws.owner[i] == k ? -1 : ws.owner[i];
      break;
    }
    n_free -= plane.inliers;
    planes.push_back(plane);
  }
  if (planes.empty())
  {
    msg << "no plane with at least " << config.min_inliers << " inliers among " << n << " points";
    return failure(result, FitStatus::kNoPlane, msg.str());
  }

  const int n_planes = static_cast<int>(planes.size());
  Eigen::Vector3f nf[3];
  float df[3];
  const auto setCoefficients = [&]() {
    for (int j = 0; j < 3; ++j)
    {
      // Absent planes get a residual that never wins.
      nf[j] = j < n_planes ? Eigen::Vector3f(planes[j].n.cast<float>()) : Eigen::Vector3f::Zero();
      df[j] = j < n_planes ? static_cast<float>(planes[j].d) : 1e30f;
    }
  };
  setCoefficients();
  if (n_planes > 1)
  {
    // Points near a shared edge went to the first plane that claimed them: give every point to the plane
    // it fits best and refit, so no face keeps a strip of its neighbour.
    std::int32_t counts[3] = {0, 0, 0};
    for (int i = 0; i < padded; ++i)
    {
      const float r0 = std::abs(ws.residual(nf[0], df[0], i)), r1 = std::abs(ws.residual(nf[1], df[1], i));
      const float r2 = std::abs(ws.residual(nf[2], df[2], i));
      const float r01 = std::min(r0, r1);
      const std::int32_t best = r2 < r01 ? 2 : (r1 < r0 ? 1 : 0);
      ws.owner[i] = std::min(r01, r2) < ws.t[i] ? best : -1;
    }
    for (int i = 0; i < n; ++i)
      if (ws.owner[i] >= 0) ++counts[ws.owner[i]];
    for (int j = 0; j < n_planes; ++j)
    {
      subsample(ws, j, counts[j], config.refit_sample_size, rng, refit_points);
      planes[j] = refit(ws, refit_points, planes[j], 1);
      orientTowardsCamera(planes[j], ws.origin);
    }
    setCoefficients();
  }

  // Output pass: the inliers of each final plane among the points it owns.
  std::vector<PlaneFace> faces(static_cast<std::size_t>(n_planes));
  double sum2[3] = {0.0, 0.0, 0.0};
  for (int j = 0; j < n_planes; ++j) faces[j].inliers.reserve(static_cast<std::size_t>(planes[j].inliers) + 16);
  for (int i = 0; i < n; ++i)
  {
    const int j = n_planes == 1 ? 0 : ws.owner[i];
    if (j < 0) continue;
    const float r = ws.residual(nf[j], df[j], i);
    if (std::abs(r) >= ws.t[i]) continue;
    faces[j].inliers.push_back(ws.organized[i]);
    sum2[j] += static_cast<double>(r) * r;
  }
  for (int j = 0; j < n_planes; ++j)
  {
    PlaneFace& face = faces[j];
    if (face.inliers.size() < static_cast<std::size_t>(config.min_inliers))
    {
      if (j > 0) continue;
      msg << "the dominant plane kept only " << face.inliers.size() << " inliers after the refit";
      return failure(result, FitStatus::kNoPlane, msg.str());
    }
    face.normal = planes[j].n;
    face.offset = planes[j].d - planes[j].n.dot(ws.origin);
    face.centroid = planes[j].centroid + ws.origin;
    if (!std::is_sorted(face.inliers.begin(), face.inliers.end())) std::sort(face.inliers.begin(), face.inliers.end());
    face.inlier_ratio = static_cast<double>(face.inliers.size()) / n;
    face.rms = std::sqrt(sum2[j] / face.inliers.size());
    result.faces.push_back(std::move(face));
  }
  return result;
}

}  // namespace core
}  // namespace substation_perception
