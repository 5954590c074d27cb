// The enclosure registry: association gates, covariance-weighted fusion, confirmation and expiry.
#include "substation_perception/map/enclosure_registry.h"

#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/common/config_error.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace substation_perception
{
namespace core
{
const std::array<const char*, 6> kFaceNames = {{"+x", "-x", "+y", "-y", "+z", "-z"}};

int faceIndex(const std::string& face)
{
  for (int i = 0; i < 6; ++i)
    if (face == kFaceNames[i]) return i;
  return -1;
}

std::string EnclosureRegistryConfig::validate() const
{
  if (confirm_sightings < 1) return "confirm_sightings: must be >= 1";
  if (!(tentative_timeout_s > 0.0)) return "tentative_timeout: must be > 0";
  if (!(max_centre_distance_rel > 0.0)) return "association/max_centre_distance_rel: must be > 0";
  if (!(min_iou >= 0.0 && min_iou < 1.0)) return "association/min_iou: must be in [0, 1)";
  if (!(max_rotation_deg > 0.0 && max_rotation_deg <= 180.0))
    return "association/max_rotation_deg: must be in (0, 180]";
  if (!(symmetry_tolerance_rel >= 0.0)) return "symmetry_tolerance_rel: must be >= 0";
  if (!(max_rival_overlap >= 0.0 && max_rival_overlap <= 1.0))
    return "association/max_rival_overlap: must be in [0, 1]";
  if (!(min_sigma_m > 0.0) || !(min_sigma_rad > 0.0)) return "min_sigma: must be > 0";
  if (!(replace_evidence_ratio >= 1.0)) return "association/replace_evidence_ratio: must be >= 1";
  return std::string();
}

Eigen::Isometry3d Enclosure::pose() const
{
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = position;
  return t;
}

std::string Enclosure::mostSeenFace() const
{
  int best = 3;  // "-y": the front of a catalog box
  for (int i = 0; i < 6; ++i)
    if (face_counts[i] > face_counts[best]) best = i;
  return kFaceNames[best];
}

/// Intersection over the smaller volume (1 when one box lies inside the other).
double overlapOfSmaller(const Eigen::Isometry3d& a, const Eigen::Vector3d& dims_a, const Eigen::Isometry3d& b,
                        const Eigen::Vector3d& dims_b)
{
  const double iou = boxIoU(a, dims_a, b, dims_b);
  const double va = dims_a.prod(), vb = dims_b.prod();
  const double inter = iou * (va + vb) / (1.0 + iou);
  return inter / std::min(va, vb);
}

double boxIoU(const Eigen::Isometry3d& a, const Eigen::Vector3d& dims_a, const Eigen::Isometry3d& b,
              const Eigen::Vector3d& dims_b, int n)
{
  const Eigen::Isometry3d b_from_a = b.inverse() * a;
  const Eigen::Vector3d half_b = 0.5 * dims_b;
  int inside = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
      {
        // Cell centres of an n^3 grid over box a.
        const Eigen::Vector3d p((i + 0.5) / n - 0.5, (j + 0.5) / n - 0.5, (k + 0.5) / n - 0.5);
        const Eigen::Vector3d q = b_from_a * p.cwiseProduct(dims_a);
        if (std::abs(q.x()) <= half_b.x() && std::abs(q.y()) <= half_b.y() && std::abs(q.z()) <= half_b.z()) ++inside;
      }
  const double va = dims_a.prod(), vb = dims_b.prod();
  const double inter = va * inside / (n * n * n);
  const double uni = va + vb - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

namespace
{
bool finite(const Eigen::Vector3d& v)
{
  return v.allFinite();
}

Eigen::Matrix3d block(const std::array<double, 36>& c, int r0)
{
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) m(r, k) = c[(r0 + r) * 6 + r0 + k];
  return m;
}

void setBlock(std::array<double, 36>* c, int r0, const Eigen::Matrix3d& m)
{
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) (*c)[(r0 + r) * 6 + r0 + k] = m(r, k);
}

/// Symmetric, with eigenvalues at least floor^2: a usable covariance whatever came in.
Eigen::Matrix3d regularised(const Eigen::Matrix3d& m, double floor)
{
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (m + m.transpose()));
  Eigen::Vector3d ev = es.eigenvalues();
  for (int i = 0; i < 3; ++i) ev[i] = std::max(ev[i], floor * floor);
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

Eigen::Vector3d logMap(const Eigen::Matrix3d& r)
{
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d expMap(const Eigen::Vector3d& w)
{
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

/// The equivalent of `rotation` (modulo the box symmetries) closest to `reference`, its symmetry and the angle.
Eigen::Matrix3d closestEquivalent(const Eigen::Matrix3d& rotation, const Eigen::Matrix3d& reference,
                                  const Eigen::Vector3d& dims, double tolerance_rel, Eigen::Matrix3d* symmetry,
                                  double* angle)
{
  double best = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d out = rotation;
  for (const Eigen::Matrix3d& s : boxSymmetries(dims, tolerance_rel))
  {
    const Eigen::Matrix3d r = rotation * s;
    const double a = std::abs(Eigen::AngleAxisd(Eigen::Matrix3d(reference.transpose() * r)).angle());
    if (a < best)
    {
      best = a;
      out = r;
      if (symmetry != nullptr) *symmetry = s;
    }
  }
  if (angle != nullptr) *angle = best;
  return out;
}

/// Adds the sighting of the observation's dominant face (its first) to the enclosure's face counts, in the
/// enclosure's frame: the observation's box frame is mapped by the symmetry used to align it.
void countFace(const std::string& faces, const Eigen::Matrix3d& symmetry, Enclosure* e)
{
  const std::string first = faces.substr(0, faces.find(','));
  const int i = faceIndex(first);
  if (i < 0) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[i / 2] = (i % 2 == 0) ? 1.0 : -1.0;
  const Eigen::Vector3d m = symmetry.transpose() * n;  // R_obs n = (R_obs S) (S^T n)
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(m[k]) > std::abs(m[axis])) axis = k;
  ++e->face_counts[2 * axis + (m[axis] > 0.0 ? 0 : 1)];
}
/// Why an observation cannot be used, empty when it can.
std::string observationProblem(const EnclosureObservation& o)
{
  if (o.class_name.empty()) return "empty class name";
  if (!finite(o.position) || !o.rotation.allFinite()) return "non-finite pose";
  if (!finite(o.dimensions) || o.dimensions.minCoeff() <= 0.0) return "dimensions must be > 0";
  if (!std::all_of(o.covariance.begin(), o.covariance.end(), [](double v) { return std::isfinite(v); }))
    return "non-finite covariance";
  if (!std::isfinite(o.stamp)) return "non-finite stamp";
  if (std::abs(o.rotation.determinant() - 1.0) > 1e-3 ||
      !(o.rotation.transpose() * o.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-3))
    return "rotation is not orthonormal";
  return std::string();
}

using Enclosures = std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>>;

/// The enclosure the observation (rotation r_obs, pose t_obs) is of, null for none. Gate: same class, centre close
/// relative to the smallest side, volumes overlapping, rotation close modulo the symmetries. Among the candidates
/// the nearest centre wins; *symmetry is the symmetry that aligns the observation to it (untouched for none).
Enclosure* associate(Enclosures* enclosures, const EnclosureObservation& o, const Eigen::Matrix3d& r_obs,
                     const Eigen::Isometry3d& t_obs, const EnclosureRegistryConfig& config, Eigen::Matrix3d* symmetry)
{
  Enclosure* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (Enclosure& e : *enclosures)
  {
    if (e.class_name != o.class_name) continue;
    const double d = (e.position - o.position).norm();
    if (d > config.max_centre_distance_rel * std::min(e.dimensions.minCoeff(), o.dimensions.minCoeff())) continue;
    if (d >= best_d) continue;
    Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
    double angle = 0.0;
    closestEquivalent(r_obs, e.rotation, o.dimensions, config.symmetry_tolerance_rel, &s, &angle);
    if (angle * 180.0 / M_PI > config.max_rotation_deg) continue;
    if (boxIoU(t_obs, o.dimensions, e.pose(), e.dimensions) < config.min_iou) continue;
    best = &e;
    best_d = d;
    *symmetry = s;
  }
  return best;
}

/// The first confirmed enclosure that an unassociated observation overlaps by more than max_overlap (of the
/// smaller volume), null for none: the observation then conflicts with it instead of starting a new one.
const Enclosure* confirmedRival(const Enclosures& enclosures, const EnclosureObservation& o,
                                const Eigen::Isometry3d& t_obs, double max_overlap)
{
  for (const Enclosure& e : enclosures)
    if (e.confirmed && (e.position - o.position).norm() < 0.5 * (e.dimensions.norm() + o.dimensions.norm()) &&
        overlapOfSmaller(t_obs, o.dimensions, e.pose(), e.dimensions) > max_overlap)
      return &e;
  return nullptr;
}

/// A tentative enclosure (confirmed at once when one sighting suffices) from its first observation; p_obs and
/// r_cov_obs are the observation's regularised position and rotation covariances.
Enclosure newEnclosure(std::uint32_t id, const EnclosureObservation& o, const Eigen::Matrix3d& r_obs,
                       const Eigen::Matrix3d& p_obs, const Eigen::Matrix3d& r_cov_obs,
                       const EnclosureRegistryConfig& config)
{
  Enclosure e;
  e.id = id;
  e.class_name = o.class_name;
  e.dimensions = o.dimensions;
  e.position = o.position;
  // Of the equivalent frames the one whose z axis points most up and x most along map +x: the same
  // canonical choice as the chain's, in map.
  CuboidPoseConfig canon;
  canon.up = Eigen::Vector3d::UnitZ();
  canon.right = Eigen::Vector3d::UnitX();
  canon.symmetry_tolerance_rel = config.symmetry_tolerance_rel;
  e.rotation = canonicalRotation(r_obs, o.dimensions, canon);
  setBlock(&e.covariance, 0, p_obs);
  setBlock(&e.covariance, 3, r_cov_obs);
  e.times_seen = 1;
  e.first_seen = e.last_seen = o.stamp;
  e.confirmed = config.confirm_sightings <= 1;
  countFace(o.face, r_obs.transpose() * e.rotation, &e);
  return e;
}

/// Fuses the observation's position and rotation (r_aligned: aligned to the enclosure by its symmetry) into the
/// enclosure's, with their covariances; p_obs and r_cov_obs as in newEnclosure.
void fuse(const EnclosureObservation& o, const Eigen::Matrix3d& r_aligned, const Eigen::Matrix3d& p_obs,
          const Eigen::Matrix3d& r_cov_obs, const EnclosureRegistryConfig& config, Enclosure* enclosure)
{
  Enclosure& e = *enclosure;
  // Position: information-form fusion x = (P1^-1 + P2^-1)^-1 (P1^-1 x1 + P2^-1 x2).
  const Eigen::Matrix3d p_e = regularised(block(e.covariance, 0), config.min_sigma_m);
  const Eigen::Matrix3d i_e = p_e.inverse(), i_o = p_obs.inverse();
  const Eigen::Matrix3d p_new = (i_e + i_o).inverse();
  e.position = p_new * (i_e * e.position + i_o * o.position);
  // Rotation: the same on the tangent space about the fixed map axes (the covariance's convention):
  // R_obs = exp(w) R_e, the update is the information-weighted share of w.
  const Eigen::Matrix3d q_e = regularised(block(e.covariance, 3), config.min_sigma_rad);
  const Eigen::Matrix3d j_e = q_e.inverse(), j_o = r_cov_obs.inverse();
  const Eigen::Matrix3d q_new = (j_e + j_o).inverse();
  const Eigen::Vector3d w = logMap(r_aligned * e.rotation.transpose());
  e.rotation = expMap(q_new * j_o * w) * e.rotation;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(e.rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
  e.rotation = svd.matrixU() * svd.matrixV().transpose();  // stays orthonormal over thousands of updates
  setBlock(&e.covariance, 0, regularised(p_new, config.min_sigma_m));
  setBlock(&e.covariance, 3, regularised(q_new, config.min_sigma_rad));
}

/// How much an enclosure's rotation is known: the sum of its inverse rotation variances (1/rad^2).
double rotationInformation(const Enclosure& e, double min_sigma_rad)
{
  return regularised(block(e.covariance, 3), min_sigma_rad).inverse().trace();
}

/// Removes the tentative enclosures that the newly confirmed winner overlaps by more than max_overlap.
void dropTentativeRivals(const Enclosure& winner, double max_overlap, Enclosures* enclosures)
{
  enclosures->erase(std::remove_if(enclosures->begin(), enclosures->end(),
                                   [&](const Enclosure& r)
                                   {
                                     return !r.confirmed && r.id != winner.id &&
                                            overlapOfSmaller(r.pose(), r.dimensions, winner.pose(), winner.dimensions) >
                                                max_overlap;
                                   }),
                    enclosures->end());
}
}  // namespace

EnclosureRegistry::EnclosureRegistry(const EnclosureRegistryConfig& config) : config_(config)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("enclosure_registry", problem);
}

ObserveResult EnclosureRegistry::observe(const EnclosureObservation& o)
{
  ObserveResult result;
  result.problem = observationProblem(o);
  if (!result.problem.empty()) return result;
  result.accepted = true;

  const Eigen::Matrix3d r_obs = Eigen::Quaterniond(o.rotation).normalized().toRotationMatrix();
  Eigen::Isometry3d t_obs = Eigen::Isometry3d::Identity();
  t_obs.linear() = r_obs;
  t_obs.translation() = o.position;
  Eigen::Matrix3d best_symmetry = Eigen::Matrix3d::Identity();
  Enclosure* best = associate(&enclosures_, o, r_obs, t_obs, config_, &best_symmetry);

  const Eigen::Matrix3d p_obs = regularised(block(o.covariance, 0), config_.min_sigma_m);
  const Eigen::Matrix3d r_cov_obs = regularised(block(o.covariance, 3), config_.min_sigma_rad);
  if (best == nullptr)
  {
    const Enclosure* rival = confirmedRival(enclosures_, o, t_obs, config_.max_rival_overlap);
    if (rival != nullptr)
    {
      result.conflicting = true;
      result.id = rival->id;
      challenge(o, r_obs, t_obs, p_obs, r_cov_obs, *rival, &result);
      return result;
    }
    const Enclosure e = newEnclosure(next_id_++, o, r_obs, p_obs, r_cov_obs, config_);
    result.id = e.id;
    result.created = true;
    result.newly_confirmed = e.confirmed;
    enclosures_.push_back(e);
    return result;
  }

  Enclosure& e = *best;
  fuse(o, r_obs * best_symmetry, p_obs, r_cov_obs, config_, &e);
  ++e.times_seen;
  e.first_seen = std::min(e.first_seen, o.stamp);
  e.last_seen = std::max(e.last_seen, o.stamp);
  countFace(o.face, r_obs.transpose() * e.rotation, &e);
  result.id = e.id;
  if (!e.confirmed && e.times_seen >= config_.confirm_sightings)
  {
    e.confirmed = true;
    result.newly_confirmed = true;
    const Enclosure winner = e;  // erasing below invalidates the reference
    dropTentativeRivals(winner, config_.max_rival_overlap, &enclosures_);
  }
  return result;
}

void EnclosureRegistry::challenge(const EnclosureObservation& o, const Eigen::Matrix3d& r_obs,
                                  const Eigen::Isometry3d& t_obs, const Eigen::Matrix3d& p_obs,
                                  const Eigen::Matrix3d& r_cov_obs, const Enclosure& rival, ObserveResult* result)
{
  Enclosures mine;  // the challengers of this rival (at challengers_[at[k]]), to associate among
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < challengers_.size(); ++k)
    if (challengers_[k].id == rival.id)
    {
      mine.push_back(challengers_[k]);
      at.push_back(k);
    }
  Eigen::Matrix3d symmetry = Eigen::Matrix3d::Identity();
  const Enclosure* match = associate(&mine, o, r_obs, t_obs, config_, &symmetry);
  Enclosure* c = match != nullptr ? &challengers_[at[static_cast<std::size_t>(match - mine.data())]] : nullptr;
  if (c == nullptr)
  {
    challengers_.push_back(newEnclosure(rival.id, o, r_obs, p_obs, r_cov_obs, config_));
    challengers_.back().confirmed = false;
    c = &challengers_.back();
  }
  else
  {
    fuse(o, r_obs * symmetry, p_obs, r_cov_obs, config_, c);
    ++c->times_seen;
    c->last_seen = std::max(c->last_seen, o.stamp);
    countFace(o.face, r_obs.transpose() * c->rotation, c);
  }
  if (c->times_seen < config_.confirm_sightings ||
      rotationInformation(*c, config_.min_sigma_rad) <
          config_.replace_evidence_ratio * rotationInformation(rival, config_.min_sigma_rad))
    return;
  // The challenger takes the rival's place under its id (what subscribers know it by); the rest of this rival's
  // challengers go with the old pose.
  Enclosure winner = *c;
  winner.confirmed = true;
  winner.first_seen = std::min(winner.first_seen, rival.first_seen);
  challengers_.erase(
      std::remove_if(challengers_.begin(), challengers_.end(), [&](const Enclosure& x) { return x.id == rival.id; }),
      challengers_.end());
  for (Enclosure& e : enclosures_)
    if (e.id == winner.id) e = winner;
  result->conflicting = false;
  result->replaced = true;
}

int EnclosureRegistry::expire(double now)
{
  // Last seen more than a second after now: the clock jumped back (a bag looping, a simulation restarted). Those
  // ages restart now; else a tentative box would wait for the clock to pass its old stamp again.
  const auto restart = [now](Enclosure& e)
  {
    if (e.last_seen > now + 1.0) e.last_seen = now;
  };
  std::for_each(challengers_.begin(), challengers_.end(), restart);
  std::for_each(enclosures_.begin(), enclosures_.end(), restart);
  challengers_.erase(std::remove_if(challengers_.begin(), challengers_.end(),
                                    [&](const Enclosure& c)
                                    { return now - c.last_seen > config_.tentative_timeout_s || !find(c.id); }),
                     challengers_.end());
  const auto old = enclosures_.size();
  enclosures_.erase(std::remove_if(enclosures_.begin(), enclosures_.end(),
                                   [&](const Enclosure& e)
                                   { return !e.confirmed && now - e.last_seen > config_.tentative_timeout_s; }),
                    enclosures_.end());
  return static_cast<int>(old - enclosures_.size());
}

int EnclosureRegistry::clearBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max)
{
  const auto old = enclosures_.size();
  enclosures_.erase(std::remove_if(enclosures_.begin(), enclosures_.end(),
                                   [&](const Enclosure& e) {
                                     return (e.position.array() >= min.array()).all() &&
                                            (e.position.array() <= max.array()).all();
                                   }),
                    enclosures_.end());
  return static_cast<int>(old - enclosures_.size());
}

void EnclosureRegistry::clear()
{
  enclosures_.clear();
  challengers_.clear();
}

const Enclosure* EnclosureRegistry::find(std::uint32_t id) const
{
  for (const Enclosure& e : enclosures_)
    if (e.id == id) return &e;
  return nullptr;
}

void EnclosureRegistry::assign(const std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>>& enclosures,
                               std::uint32_t next_id)
{
  enclosures_ = enclosures;
  challengers_.clear();
  next_id_ = std::max<std::uint32_t>(next_id, 1);
  for (const Enclosure& e : enclosures_) next_id_ = std::max(next_id_, e.id + 1);
}

}  // namespace core
}  // namespace substation_perception
