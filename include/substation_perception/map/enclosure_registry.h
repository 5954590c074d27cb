/// \file
/// \brief The lasting registry of enclosures: cuboid observations in the map frame are associated with known
/// enclosures (same class, overlapping volume, close pose modulo the box symmetries) or start tentative ones;
/// poses fuse by their covariances; an enclosure is confirmed after N sightings, tentative ones expire.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Parameters of the registry (nodelet: ~confirm_sightings, ~association/*, ~tentative_timeout).
struct EnclosureRegistryConfig
{
  int confirm_sightings = 5;         ///< sightings before an enclosure is confirmed (kept for good)
  double tentative_timeout_s = 3.0;  ///< a tentative enclosure not seen for this long is dropped
  /// Association gates. Adjacent cabinets a few cm apart have centres one box width apart and overlap
  /// nothing, so a gate on the centre distance relative to the smallest box side and on the volume
  /// overlap keeps them apart while the jitter of one box (mm-cm) passes easily.
  double max_centre_distance_rel = 0.35;  ///< centre distance / smallest side of the class
  double min_iou = 0.25;                  ///< volume intersection over union of the two boxes
  double max_rotation_deg = 25.0;         ///< after choosing the closest symmetric equivalent
  double symmetry_tolerance_rel = 0.01;   ///< sides within this relative difference count as equal
  /// Two boxes cannot share space: an observation that fails the gates of a confirmed enclosure yet overlaps it
  /// by more than this share of the smaller volume is an inconsistent sighting of it (e.g. a face matched to the
  /// wrong catalog face) and starts nothing. On confirmation, tentative rivals overlapping as much are dropped.
  double max_rival_overlap = 0.1;
  /// ...unless such sightings agree among themselves: they build a challenger (kept apart, never published), and once
  /// it has confirm_sightings and this many times the confirmed enclosure's rotation information (the sum of the
  /// inverse rotation variances), it takes the enclosure's place under its id: a small box fused with a wrong face
  /// from far away is corrected when it is seen near (far sightings are tens of times less certain).
  double replace_evidence_ratio = 4.0;
  /// Covariance floors: the fused sigma never goes below these (the chain's covariance ignores the error of
  /// the camera pose; the floor keeps the fusion able to follow a small correction).
  double min_sigma_m = 0.001;
  double min_sigma_rad = 0.001;

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
};

/// \brief One cuboid observation, already in the map frame.
struct EnclosureObservation
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  std::string class_name;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  /// Row-major 6x6 (x y z rx ry rz) in the map frame, rotation about the fixed map axes.
  std::array<double, 36> covariance;
  std::string face;  ///< visible faces in the box frame as the chain reports them ("-y" or "-y,+x")
  double stamp = 0.0;

  EnclosureObservation() { covariance.fill(0.0); }
};

/// \brief An enclosure of the registry (pose: T_map_box).
struct Enclosure
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  std::uint32_t id = 0;
  std::string class_name;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  std::array<double, 36> covariance;
  int times_seen = 0;
  double first_seen = 0.0;
  double last_seen = 0.0;
  bool confirmed = false;
  /// Sightings of each face, indexed as kFaceNames ("+x", "-x", "+y", "-y", "+z", "-z").
  std::array<int, 6> face_counts;

  Enclosure()
  {
    covariance.fill(0.0);
    face_counts.fill(0);
  }
  Eigen::Isometry3d pose() const;
  /// \brief The face seen most often ("-y" when never seen).
  std::string mostSeenFace() const;
};

/// The six faces by outward normal in the box frame, in face_counts order.
extern const std::array<const char*, 6> kFaceNames;
/// \brief Index into kFaceNames of "+x" ... "-z", or -1.
int faceIndex(const std::string& face);

/// \brief Outcome of one observation.
struct ObserveResult
{
  bool accepted = false;
  std::string problem;   ///< why it was rejected (NaN pose, bad dimensions...)
  std::uint32_t id = 0;  ///< the enclosure it updated or created
  bool created = false;
  bool newly_confirmed = false;
  bool conflicting = false;  ///< overlapped a confirmed enclosure without passing its gates: not fused into it
  bool replaced = false;     ///< its challenger took the place of the confirmed enclosure `id`
};

/// \brief Fraction-free volume overlap of two oriented boxes (sampled on a grid of n^3 points of the first),
/// as intersection / union. Exact for identical boxes; within a few percent otherwise.
double boxIoU(const Eigen::Isometry3d& a, const Eigen::Vector3d& dims_a, const Eigen::Isometry3d& b,
              const Eigen::Vector3d& dims_b, int n = 8);

/// \brief The registry. Not thread-safe: the nodelet guards it with its mutex.
class EnclosureRegistry
{
public:
  /// \brief Throws ConfigError when the config is invalid.
  explicit EnclosureRegistry(const EnclosureRegistryConfig& config = EnclosureRegistryConfig());

  /// \brief Associates and fuses one observation. Rejects non-finite values and non-positive dimensions
  /// without touching the registry.
  ObserveResult observe(const EnclosureObservation& observation);
  /// \brief Drops tentative enclosures not seen since now - tentative_timeout_s; returns how many.
  int expire(double now);
  /// \brief Removes the enclosures whose centre lies inside the axis-aligned box; returns how many.
  int clearBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max);
  void clear();

  const std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>>& enclosures() const { return enclosures_; }
  const Enclosure* find(std::uint32_t id) const;
  std::uint32_t nextId() const { return next_id_; }
  const EnclosureRegistryConfig& config() const { return config_; }

  /// \brief Replaces the content (used by loading); ids are kept, next_id is at least max id + 1.
  void assign(const std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>>& enclosures, std::uint32_t next_id);

  /// \brief Challengers of confirmed enclosures being built (see replace_evidence_ratio); not in enclosures().
  std::size_t challengers() const { return challengers_.size(); }

private:
  EnclosureRegistryConfig config_;
  std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>> enclosures_;
  /// A sighting that conflicts with the confirmed `rival`: fused into (or starting) a challenger of it, which
  /// takes the rival's place once its evidence is strong enough (result->replaced).
  void challenge(const EnclosureObservation& o, const Eigen::Matrix3d& r_obs, const Eigen::Isometry3d& t_obs,
                 const Eigen::Matrix3d& p_obs, const Eigen::Matrix3d& r_cov_obs, const Enclosure& rival,
                 ObserveResult* result);
  /// Challengers; each one's `id` is the confirmed enclosure it challenges.
  std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>> challengers_;
  std::uint32_t next_id_ = 1;
};

}  // namespace core
}  // namespace substation_perception
