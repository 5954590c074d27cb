#include "substation_perception/chain/cuboid_pose.h"

#include "substation_perception/common/config_error.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace substation_perception
{
namespace core
{
std::string CuboidPoseConfig::validate() const
{
  if (!(up.norm() > 0.5) || !up.allFinite()) return "up: must be a non-zero direction";
  if (!(right.norm() > 0.5) || !right.allFinite()) return "right: must be a non-zero direction";
  if (std::abs(up.normalized().dot(right.normalized())) > 0.99) return "right: must not be parallel to up";
  if (!(symmetry_tolerance_rel >= 0.0 && symmetry_tolerance_rel < 0.5))
    return "symmetry_tolerance_rel: must be in [0, 0.5)";
  if (!(partial_tolerance_rel > 0.0 && partial_tolerance_rel < 1.0)) return "partial_tolerance_rel: must be in (0, 1)";
  if (!(max_multi_face_mismatch_rel > 0.0)) return "max_multi_face_mismatch_rel: must be positive";
  if (!(edge_sigma_px >= 0.0 && edge_sigma_px < 100.0)) return "edge_sigma_px: must be in [0, 100)";
  if (!(plane_offset_sigma_rel >= 0.0 && plane_offset_sigma_rel < 10.0))
    return "plane_offset_sigma_rel: must be in [0, 10)";
  if (!(upright_tolerance_deg > 0.0 && upright_tolerance_deg <= 45.0))
    return "upright_tolerance_deg: must be in (0, 45]";
  if (!(up_sigma_deg >= 0.0 && up_sigma_deg < 45.0)) return "up_sigma_deg: must be in [0, 45)";
  if (!(catalog_sigma_m >= 0.0) || !(min_sigma_m > 0.0) || !(min_sigma_rad > 0.0))
    return "catalog_sigma_m / min_sigma_m / min_sigma_rad: must be positive";
  return std::string();
}

std::vector<Eigen::Matrix3d> boxSymmetries(const Eigen::Vector3d& dimensions, double tolerance_rel)
{
  std::vector<Eigen::Matrix3d> out;
  int perm[3] = {0, 1, 2};
  const double scale = dimensions.maxCoeff();
  do
  {
    bool same = true;
    for (int j = 0; j < 3; ++j) same = same && std::abs(dimensions[perm[j]] - dimensions[j]) <= tolerance_rel * scale;
    if (!same) continue;
    for (int signs = 0; signs < 8; ++signs)
    {
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      for (int j = 0; j < 3; ++j) s(perm[j], j) = (signs >> j) & 1 ? -1.0 : 1.0;
      if (s.determinant() > 0.0) out.push_back(s);
    }
  } while (std::next_permutation(perm, perm + 3));
  return out;
}

Eigen::Matrix3d canonicalRotation(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& dimensions,
                                  const CuboidPoseConfig& config, const Eigen::Matrix3d* reference)
{
  const Eigen::Vector3d up = config.up.normalized();
  const Eigen::Vector3d along = (config.right.normalized() + up).normalized();
  Eigen::Matrix3d best = rotation;
  double best1 = -std::numeric_limits<double>::infinity(), best2 = best1;
  for (const Eigen::Matrix3d& s : boxSymmetries(dimensions, config.symmetry_tolerance_rel))
  {
    const Eigen::Matrix3d r = rotation * s;
    double s1, s2;
    if (reference != nullptr)
    {
      s1 = (reference->transpose() * r).trace();
      s2 = 0.0;
    }
    else
    {
      // Equivalents sharing the z axis give bit-identical s1 (same column of `rotation`), so the
      // tie test is exact and x decides among them.
      s1 = r.col(2).dot(up);
      s2 = r.col(0).dot(along);
    }
    if (s1 > best1 + 1e-12 || (std::abs(s1 - best1) <= 1e-12 && s2 > best2))
    {
      best1 = s1;
      best2 = s2;
      best = r;
    }
  }
  return best;
}

namespace
{
/// One face's extent along one axis of the fit frame (an axis in the face's plane).
struct Extent
{
  double lo = 0.0, hi = 0.0;
  bool lo_cut = false, hi_cut = false;
  int lo_support = 0, hi_support = 0;
  double length() const { return hi - lo; }
  bool cut() const { return lo_cut || hi_cut; }
};

Extent extentAlong(const FaceRectangle& face, const Eigen::Vector3d& axis)
{
  Extent e;
  e.lo = std::numeric_limits<double>::infinity();
  e.hi = -e.lo;
  for (const Eigen::Vector3d& c : face.corners)
  {
    e.lo = std::min(e.lo, c.dot(axis));
    e.hi = std::max(e.hi, c.dot(axis));
  }
  const Eigen::Vector3d outward[4] = {face.axis_u, -face.axis_u, face.axis_v, -face.axis_v};
  int k_hi = 0, k_lo = 0;
  for (int k = 1; k < 4; ++k)
  {
    if (outward[k].dot(axis) > outward[k_hi].dot(axis)) k_hi = k;
    if (outward[k].dot(axis) < outward[k_lo].dot(axis)) k_lo = k;
  }
  e.hi_cut = face.side_cut[k_hi];
  e.lo_cut = face.side_cut[k_lo];
  e.hi_support = face.side_support[k_hi];
  e.lo_support = face.side_support[k_lo];
  return e;
}

/// Extent of face f along frame axis m. Where another face g has m as its normal, f meets g at a fold
/// and the fold is exactly g's plane (frame axis m points out of the box through g): the far side of f
/// along m is that plane, not f's rectangle side (real box edges are rounded over a few millimetres).
Extent foldedExtent(const std::vector<const FaceRectangle*>& faces, const Eigen::Matrix3d& frame,
                    const int* normal_axis, int f, int m)
{
  Extent e = extentAlong(*faces[f], frame.col(m));
  for (std::size_t g = 0; g < faces.size(); ++g)
  {
    if (static_cast<int>(g) == f || normal_axis[g] != m) continue;
    e.hi = faces[g]->center.dot(frame.col(m));
    e.hi_cut = false;
    e.hi_support = std::max(e.hi_support, faces[g]->n_inliers);
  }
  return e;
}

Eigen::Matrix3d nearestOrthogonal(const Eigen::Matrix3d& m)
{
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

std::string faceName(const Eigen::Vector3d& normal_in_box)
{
  int k = 0;
  for (int j = 1; j < 3; ++j)
    if (std::abs(normal_in_box[j]) > std::abs(normal_in_box[k])) k = j;
  std::string name(normal_in_box[k] >= 0.0 ? "+" : "-");
  name += "xyz"[k];
  return name;
}

/// Variance of one edge position: scatter of its supporting pixels around the line, pixel quantisation, and the
/// edge's systematic offset (edge_sigma_px), which no number of supporting pixels averages away.
double edgeVariance(const FaceRectangle& f, int support, const CuboidPoseConfig& config)
{
  const double bias = config.edge_sigma_px * f.pixel_size_m;
  return f.edge_rms * f.edge_rms / std::max(1, support) + f.pixel_size_m * f.pixel_size_m / 12.0 + bias * bias;
}

/// Variance of a face plane's offset along its normal: the mean of its inliers, and its systematic offset.
double planeOffsetVariance(const FaceRectangle& f, const CuboidPoseConfig& config)
{
  const double bias = config.plane_offset_sigma_rel * f.plane_rms;
  return f.plane_rms * f.plane_rms / std::max(1, f.n_inliers) + bias * bias;
}

void fillCovariance(const Eigen::Matrix3d& frame, const Eigen::Vector3d& var_t, const Eigen::Vector3d& var_r,
                    const CuboidPoseConfig& config, std::array<double, 36>& cov)
{
  const Eigen::Matrix3d ct =
      frame * (var_t.array() + config.min_sigma_m * config.min_sigma_m).matrix().asDiagonal() * frame.transpose();
  const Eigen::Matrix3d cr =
      frame * (var_r.array() + config.min_sigma_rad * config.min_sigma_rad).matrix().asDiagonal() * frame.transpose();
  cov.fill(0.0);
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      cov[i * 6 + j] = ct(i, j);
      cov[(i + 3) * 6 + j + 3] = cr(i, j);
    }
  }
}

/// Rotation variance about frame axis m from face f (spin about its normal from its edges, or tilt
/// about an in-plane axis from the plane fit): slope variance of a line fit, 12 sigma^2 / (n L^2).
double rotationVariance(const FaceRectangle& f, const Eigen::Matrix3d& frame, int normal_axis, int m,
                        const CuboidPoseConfig& config)
{
  if (m == normal_axis)
  {
    double info = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      if (a == normal_axis) continue;
      // The sides parallel to frame axis a are the lo / hi sides along the third axis b.
      const int b = 3 - normal_axis - a;
      const Extent along_a = extentAlong(f, frame.col(a)), along_b = extentAlong(f, frame.col(b));
      const double l = std::max(1e-3, along_a.length());
      const int n = along_b.lo_support + along_b.hi_support;
      // The two ends' systematic offsets turn the side by up to 2 biases over its length.
      const double bias = config.edge_sigma_px * f.pixel_size_m;
      const double var = 12.0 * f.edge_rms * f.edge_rms / (l * l * std::max(1, n)) +
                         f.pixel_size_m * f.pixel_size_m / (l * l) + 2.0 * bias * bias / (l * l);
      info += 1.0 / var;
    }
    return 1.0 / info;
  }
  const int b = 3 - normal_axis - m;
  const double l = std::max(1e-3, extentAlong(f, frame.col(b)).length());
  const double bias = config.plane_offset_sigma_rel * f.plane_rms;  // differing at the two ends: a tilt
  return 12.0 * f.plane_rms * f.plane_rms / (std::max(1, f.n_inliers) * l * l) + 2.0 * bias * bias / (l * l);
}

/// How telling a bound is: a face plane, then an end seen (edge, fold), then a side that may go on.
int boundRank(Bound b)
{
  switch (b)
  {
    case Bound::kFace:
      return 4;
    case Bound::kEdge:
    case Bound::kFold:
      return 3;
    case Bound::kOccluded:
      return 2;
    case Bound::kBorder:
      return 1;
    case Bound::kUnseen:
      break;
  }
  return 0;
}

/// The faces' planes and sides as bounds of the box along its six directions (out.rotation must be final).
void boundBox(const std::vector<const FaceRectangle*>& faces, CuboidEstimate& out)
{
  out.box_bounds.fill(Bound::kUnseen);
  const auto put = [&out](const Eigen::Vector3d& direction_in_cam, Bound b)
  {
    const Eigen::Vector3d d = out.rotation.transpose() * direction_in_cam;
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (std::abs(d[j]) > std::abs(d[k])) k = j;
    Bound& slot = out.box_bounds[2 * k + (d[k] >= 0.0 ? 0 : 1)];
    if (boundRank(b) > boundRank(slot)) slot = b;
  };
  for (const FaceRectangle* f : faces)
  {
    put(f->normal, Bound::kFace);
    const Eigen::Vector3d outward[4] = {f->axis_u, -f->axis_u, f->axis_v, -f->axis_v};
    for (int k = 0; k < 4; ++k) put(outward[k], f->side_bound[k]);
  }
}

CuboidEstimate faceOnly(const FaceRectangle& f, const CuboidPoseConfig& config)
{
  CuboidEstimate out;
  out.known_class = false;
  out.faces_used = 1;
  out.face = "measured";
  // Face frame: x = longer side, z = normal (towards the camera); x signed into the half-plane of right + up.
  const Eigen::Vector3d along = (config.right.normalized() + config.up.normalized()).normalized();
  const Eigen::Vector3d x = f.axis_u.dot(along) >= 0.0 ? f.axis_u : Eigen::Vector3d(-f.axis_u);
  out.rotation.col(0) = x;
  out.rotation.col(1) = f.normal.cross(x);
  out.rotation.col(2) = f.normal;
  out.position = f.center;
  out.dimensions = Eigen::Vector3d(f.extents.x(), f.extents.y(), 0.0);
  out.partial = f.side_cut[0] || f.side_cut[1] || f.side_cut[2] || f.side_cut[3];
  out.fill_ratio = f.fill_ratio;
  out.rms_residual = f.plane_rms;
  out.n_inliers = f.n_inliers;
  Eigen::Vector3d var_t, var_r;
  for (int m = 0; m < 2; ++m)
  {
    const Extent e = extentAlong(f, out.rotation.col(m));
    var_t[m] = 0.25 * (edgeVariance(f, e.lo_support, config) + edgeVariance(f, e.hi_support, config));
    var_r[m] = rotationVariance(f, out.rotation, 2, m, config);
  }
  var_t[2] = planeOffsetVariance(f, config);
  var_r[2] = rotationVariance(f, out.rotation, 2, 2, config);
  fillCovariance(out.rotation, var_t, var_r, config, out.covariance);
  boundBox({&f}, out);
  return out;
}

/// One face assignment: frame axis m <-> box axis perm[m], scored by its worst relative side mismatch.
struct Candidate
{
  int perm[3] = {0, 1, 2};
  double score = std::numeric_limits<double>::infinity();
  double mismatch_rel = 0.0;
  double mismatch_abs = 0.0;
};

/// Every assignment tried (the permutations in std::next_permutation order), the best, and the next best's score.
struct Assignment
{
  std::array<Candidate, 6> all;
  int n = 0;
  Candidate best;
  double second = std::numeric_limits<double>::infinity();
};

/// The best face assignment; z_axis >= 0: only those that put the box's z (height) on that frame axis.
Assignment bestAssignment(const std::vector<const FaceRectangle*>& faces, const Eigen::Matrix3d& frame,
                          const int* normal_axis, const Eigen::Vector3d& dims, int z_axis)
{
  Assignment best;
  int perm[3] = {0, 1, 2};
  do
  {
    if (z_axis >= 0 && perm[z_axis] != 2) continue;
    double worst = 0.0, worst_abs = 0.0, slack = 0.0;
    int n_slack = 0;
    for (std::size_t f = 0; f < faces.size(); ++f)
    {
      for (int m = 0; m < 3; ++m)
      {
        if (m == normal_axis[f]) continue;
        const Extent e = foldedExtent(faces, frame, normal_axis, static_cast<int>(f), m);
        const double d = dims[perm[m]], l = e.length();
        // A cut side is only a lower bound on the true side.
        const double err = e.cut() ? std::max(0.0, l - d) : std::abs(l - d);
        worst = std::max(worst, err / d);
        worst_abs = std::max(worst_abs, err);
        if (e.cut())
        {
          slack += std::max(0.0, d - l) / d;
          ++n_slack;
        }
      }
    }
    // A cut side fits every catalog side at least as long, so a partial face can be consistent with several
    // faces. Among assignments that explain every side about equally well (within 2 %), prefer the larger
    // catalog face: an enclosure is mostly seen, and cut by the image border, on its big front.
    const double score = worst - 0.02 * (n_slack > 0 ? slack / n_slack : 0.0);
    Candidate& c = best.all[best.n++];
    std::copy(perm, perm + 3, c.perm);
    c.score = score;
    c.mismatch_rel = worst;
    c.mismatch_abs = worst_abs;
    if (score < best.best.score - 1e-12)
    {
      best.second = best.best.score;
      best.best = c;
    }
    else
    {
      best.second = std::min(best.second, score);
    }
  } while (std::next_permutation(perm, perm + 3));
  return best;
}

/// Fit frame: the dominant face's own axes, or the orthogonalised normals of several faces (two orthogonal
/// planes fix the whole rotation, far better than the edges of a face seen at a slant). normal_axis[f]: the
/// frame axis along face f's normal.
Eigen::Matrix3d fitFrame(const std::vector<const FaceRectangle*>& faces, int (&normal_axis)[3])
{
  const int nf = static_cast<int>(faces.size());
  const FaceRectangle& main = *faces[0];
  Eigen::Matrix3d frame;
  if (nf == 1)
  {
    frame << main.axis_u, main.axis_v, main.normal;
  }
  else
  {
    Eigen::Matrix3d m;
    m.col(0) = faces[0]->normal;
    m.col(1) = faces[1]->normal;
    m.col(2) = nf == 3 ? faces[2]->normal : Eigen::Vector3d(faces[0]->normal.cross(faces[1]->normal).normalized());
    frame = nearestOrthogonal(m);
    for (int f = 0; f < nf; ++f) normal_axis[f] = f;
  }
  return frame;
}

/// Box centre along frame axis m (catalog length d): behind a face's plane by half the depth, or from the
/// real edges, whichever face gives the smallest variance (into best_var). Sets `partial` when a face
/// shows less than the catalog length along m.
double centreAlong(const std::vector<const FaceRectangle*>& faces, const Eigen::Matrix3d& frame, const int* normal_axis,
                   int m, double d, const CuboidPoseConfig& config, bool& partial, double& best_var)
{
  const int nf = static_cast<int>(faces.size());
  best_var = std::numeric_limits<double>::infinity();
  double coord = 0.0;
  for (int f = 0; f < nf; ++f)
  {
    const FaceRectangle& face = *faces[f];
    if (m == normal_axis[f])
    {
      const double var = planeOffsetVariance(face, config);
      if (var < best_var)
      {
        best_var = var;
        coord = face.center.dot(frame.col(m)) - 0.5 * d;
      }
      continue;
    }
    const Extent e = foldedExtent(faces, frame, normal_axis, f, m);
    const double var_lo = edgeVariance(face, e.lo_support, config), var_hi = edgeVariance(face, e.hi_support, config);
    double c, var;
    if (!e.lo_cut && !e.hi_cut)
    {
      c = 0.5 * (e.lo + e.hi);
      var = 0.25 * (var_lo + var_hi);
    }
    else if (!e.lo_cut)
    {
      c = e.lo + 0.5 * d;  // anchored at the real edge, the catalog length beyond it
      var = var_lo + 0.25 * config.catalog_sigma_m * config.catalog_sigma_m;
    }
    else if (!e.hi_cut)
    {
      c = e.hi - 0.5 * d;
      var = var_hi + 0.25 * config.catalog_sigma_m * config.catalog_sigma_m;
    }
    else
    {
      c = 0.5 * (e.lo + e.hi);  // no real edge: the unseen part may lie on either side
      const double unseen = std::max(0.0, d - e.length());
      var = 0.25 * (var_lo + var_hi) + unseen * unseen / 12.0;
    }
    if (e.length() < (1.0 - config.partial_tolerance_rel) * d) partial = true;
    if (var < best_var)
    {
      best_var = var;
      coord = c;
    }
  }
  return coord;
}

/// Column m: the box-frame direction of fit frame axis m under assignment perm, signed so that the box frame is
/// right-handed (frame * axesInBox^T is then the box's rotation in the camera frame, up to its symmetries).
Eigen::Matrix3d axesInBox(const Eigen::Matrix3d& frame, const int* perm)
{
  Eigen::Matrix3d axes = Eigen::Matrix3d::Zero();
  for (int m = 0; m < 3; ++m) axes(perm[m], m) = 1.0;
  if ((frame * axes.transpose()).determinant() < 0.0) axes.col(2) *= -1.0;
  return axes;
}

/// Key points of every face, camera <-> model: the face centre (anchored at centre_coord) and the four axis
/// end points at the catalog half-lengths; one umeyama for all. The axes are the fit frame's: the single
/// face's own rectangle axes, or for a corner view the orthogonalised normals (two planes of thousands of
/// points fix the rotation much better than the edges of a face seen at a slant).
Eigen::Matrix4d keyPointPose(const std::vector<const FaceRectangle*>& faces, const Eigen::Matrix3d& frame,
                             const int* normal_axis, const int* perm, const Eigen::Vector3d& dims,
                             const Eigen::Vector3d& centre_coord)
{
  const int nf = static_cast<int>(faces.size());
  const Eigen::Matrix3d axes_in_box = axesInBox(frame, perm);
  Eigen::Matrix<double, 3, Eigen::Dynamic> model(3, 5 * nf), camera(3, 5 * nf);
  for (int f = 0; f < nf; ++f)
  {
    const FaceRectangle& face = *faces[f];
    const int nm = normal_axis[f];
    Eigen::Vector3d coord = centre_coord;
    coord[nm] = face.center.dot(frame.col(nm));
    const Eigen::Vector3d cam_centre = frame * coord;
    const Eigen::Vector3d model_centre = 0.5 * dims[perm[nm]] * axes_in_box.col(nm);
    int col = 5 * f;
    camera.col(col) = cam_centre;
    model.col(col++) = model_centre;
    for (int m = 0; m < 3; ++m)
    {
      if (m == nm) continue;
      const double half = 0.5 * dims[perm[m]];
      for (int s = -1; s <= 1; s += 2)
      {
        camera.col(col) = cam_centre + s * half * frame.col(m);
        model.col(col++) = model_centre + s * half * axes_in_box.col(m);
      }
    }
  }
  return Eigen::umeyama(model, camera, false);
}

/// The faces' names in the box frame, their inlier count, RMS plane residual and the main face's fill.
void summariseFaces(const std::vector<const FaceRectangle*>& faces, CuboidEstimate& out)
{
  std::string names;
  double sum_rms2 = 0.0;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
  {
    names += (f > 0 ? "," : "") + faceName(out.rotation.transpose() * faces[f]->normal);
    sum_rms2 += faces[f]->plane_rms * faces[f]->plane_rms * faces[f]->n_inliers;
    out.n_inliers += faces[f]->n_inliers;
  }
  out.face = names;
  out.rms_residual = std::sqrt(sum_rms2 / std::max(1, out.n_inliers));
  out.fill_ratio = faces[0]->fill_ratio;
}

/// The fit frame's axis nearest up, and how far from it (deg).
int uprightAxis(const Eigen::Matrix3d& frame, const CuboidPoseConfig& config, double* off_deg)
{
  const Eigen::Vector3d up = config.up.normalized();
  int best = 0;
  for (int m = 1; m < 3; ++m)
    if (std::abs(frame.col(m).dot(up)) > std::abs(frame.col(best).dot(up))) best = m;
  *off_deg = std::acos(std::min(1.0, std::abs(frame.col(best).dot(up)))) * 180.0 / M_PI;
  return best;
}

/// The rotation nearest `rotation` whose z axis lies along +-up (the yaw kept), and the rotation covariance: the
/// yaw's variance from `cr`, up_sigma about the horizontal axes.
void turnUpright(const CuboidPoseConfig& config, Eigen::Matrix3d& rotation, std::array<double, 36>& cov)
{
  const Eigen::Vector3d up = config.up.normalized();
  const Eigen::Vector3d z = rotation.col(2).dot(up) >= 0.0 ? up : Eigen::Vector3d(-up);
  const Eigen::Vector3d x = (rotation.col(0) - rotation.col(0).dot(z) * z).normalized();
  rotation.col(0) = x;
  rotation.col(1) = z.cross(x);
  rotation.col(2) = z;
  Eigen::Matrix3d cr;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cr(i, j) = cov[(i + 3) * 6 + j + 3];
  const double var_yaw = up.dot(cr * up), sigma = config.up_sigma_deg * M_PI / 180.0 + config.min_sigma_rad;
  cr = var_yaw * up * up.transpose() + sigma * sigma * (Eigen::Matrix3d::Identity() - up * up.transpose());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cov[(i + 3) * 6 + j + 3] = cr(i, j);
}

CuboidEstimate fitKnown(const std::vector<const FaceRectangle*>& faces, const Eigen::Vector3d& dims,
                        const CuboidPoseConfig& config, const Eigen::Matrix3d* reference, bool reference_decided,
                        Assignment& assignment)
{
  const int nf = static_cast<int>(faces.size());
  int normal_axis[3] = {2, 0, 0};
  const Eigen::Matrix3d frame = fitFrame(faces, normal_axis);
  int z_axis = -1;
  CuboidEstimate out;
  if (config.upright)
  {
    // An upright box shows faces whose sides or normal are along up; a face far from that is a plane fitted
    // across two faces (small boxes' grazing tops) or a tilted box: no pose rather than a wrong one.
    double off_deg = 0.0;
    z_axis = uprightAxis(frame, config, &off_deg);
    if (off_deg > config.upright_tolerance_deg)
    {
      std::ostringstream msg;
      msg.precision(3);
      msg << "the face's nearest axis is " << off_deg << " deg from up (upright tolerance "
          << config.upright_tolerance_deg << ")";
      out.status = FitStatus::kNotUpright;
      out.message = msg.str();
      return out;
    }
  }
  assignment = bestAssignment(faces, frame, normal_axis, dims, z_axis);
  // The margin to the next face / orientation against the sides' noise (two edges of edge_sigma_px each, at least
  // half a pixel even with the covariance's term off, on the shortest catalog side): under it, the sides do not
  // tell the two apart.
  const double noise_rel =
      std::sqrt(2.0) * std::max(config.edge_sigma_px, 0.5) * faces[0]->pixel_size_m / dims.minCoeff();
  const double margin = std::isfinite(assignment.second) ? assignment.second - assignment.best.score : 0.0;
  out.decided = std::isfinite(assignment.second) && margin >= noise_rel;
  if (!out.decided && reference != nullptr && reference_decided)
  {
    // Among the assignments the sides cannot tell apart (within the noise, and the 2 % preference for the larger
    // face cut sides get), the one nearest the track's decided rotation, if it is near (a box does not turn by 45
    // deg between frames; farther, the track is not this box's).
    const std::vector<Eigen::Matrix3d> symmetries = boxSymmetries(dims, config.symmetry_tolerance_rel);
    double nearest = 45.0 * M_PI / 180.0;
    const Candidate* chosen = nullptr;
    for (int i = 0; i < assignment.n; ++i)
    {
      const Candidate& c = assignment.all[i];
      if (!(c.score <= assignment.best.score + noise_rel + 0.02)) continue;
      const Eigen::Matrix3d rotation = frame * axesInBox(frame, c.perm).transpose();
      for (const Eigen::Matrix3d& sym : symmetries)
      {
        const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(reference->transpose() * rotation * sym)).angle();
        if (angle < nearest)
        {
          nearest = angle;
          chosen = &c;
        }
      }
    }
    if (chosen != nullptr)
    {
      out.face_from_track = !std::equal(chosen->perm, chosen->perm + 3, assignment.best.perm);
      assignment.best = *chosen;
      out.decided = true;  // as the track was
    }
  }
  const int* perm = assignment.best.perm;

  out.known_class = true;
  out.faces_used = nf;
  out.dimensions = dims;
  out.dimension_mismatch = assignment.best.mismatch_abs;

  // Box centre along each frame axis, with its translation and rotation variances.
  Eigen::Vector3d centre_coord, var_t, var_r;
  for (int m = 0; m < 3; ++m)
  {
    double best_var;
    centre_coord[m] = centreAlong(faces, frame, normal_axis, m, dims[perm[m]], config, out.partial, best_var);
    var_t[m] = best_var;
    double best_rot = std::numeric_limits<double>::infinity();
    for (int f = 0; f < nf; ++f)
      best_rot = std::min(best_rot, rotationVariance(*faces[f], frame, normal_axis[f], m, config));
    var_r[m] = best_rot;
  }

  const Eigen::Matrix4d t = keyPointPose(faces, frame, normal_axis, perm, dims, centre_coord);
  out.rotation = canonicalRotation(t.topLeftCorner<3, 3>(), dims, config, reference);
  out.position = t.topRightCorner<3, 1>();
  if (!out.position.allFinite() || !out.rotation.allFinite())
  {
    out.status = FitStatus::kDegenerate;
    out.message = "umeyama gave a non-finite pose";
    return out;
  }
  fillCovariance(frame, var_t, var_r, config, out.covariance);
  if (z_axis >= 0) turnUpright(config, out.rotation, out.covariance);
  out.face_margin = margin;
  out.ambiguous = !out.partial && !out.decided;
  summariseFaces(faces, out);
  boundBox(faces, out);
  return out;
}
}  // namespace

CuboidEstimate estimateCuboid(const std::vector<FaceRectangle>& faces, const Eigen::Vector3d* dimensions,
                              const CuboidPoseConfig& config, const Eigen::Matrix3d* reference, bool reference_decided)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("cuboid_pose", problem);
  std::vector<const FaceRectangle*> usable;
  for (const FaceRectangle& f : faces)
    if (f.ok() && usable.size() < 3) usable.push_back(&f);
  if (usable.empty() || &faces.front() != usable.front())
  {
    CuboidEstimate out;
    out.status = FitStatus::kDegenerate;
    out.message = faces.empty() ? "no face rectangle" : "the dominant face has no rectangle: " + faces.front().message;
    return out;
  }
  if (dimensions == nullptr) return faceOnly(*usable.front(), config);
  if (!(dimensions->array() > 0.0).all() || !dimensions->allFinite())
  {
    CuboidEstimate out;
    out.status = FitStatus::kInvalidInput;
    out.message = "catalog dimensions must be positive";
    return out;
  }
  Assignment assignment;
  CuboidEstimate out = fitKnown(usable, *dimensions, config, reference, reference_decided, assignment);
  if (usable.size() > 1 && assignment.best.mismatch_rel > config.max_multi_face_mismatch_rel)
  {
    // The extra planes do not fit this box together with the dominant face (a neighbour, clutter):
    // fall back to the dominant face alone.
    usable.resize(1);
    out = fitKnown(usable, *dimensions, config, reference, reference_decided, assignment);
  }
  return out;
}

}  // namespace core
}  // namespace substation_perception
