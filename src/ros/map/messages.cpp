#include "substation_perception/ros/map/messages.h"

#include "substation_perception/ros/common/conversions.h"

#include <boost/make_shared.hpp>

#include <algorithm>
#include <cmath>

namespace substation_perception
{
Cuboid toCuboidMsg(const core::Enclosure& e)
{
  Cuboid c;
  c.id = static_cast<std::uint16_t>(e.id);
  c.class_name = e.class_name;
  c.score = 1.0f;
  c.pose.pose = toPoseMsg(e.pose());
  std::copy(e.covariance.begin(), e.covariance.end(), c.pose.covariance.begin());
  c.dimensions.x = e.dimensions.x();
  c.dimensions.y = e.dimensions.y();
  c.dimensions.z = e.dimensions.z();
  c.face = e.mostSeenFace();
  c.dimensions_known = true;
  return c;
}

CuboidArrayPtr makeEnclosureArray(const core::EnclosureRegistry& registry, const std_msgs::Header& header)
{
  CuboidArrayPtr out = boost::make_shared<CuboidArray>();
  out->header = header;
  for (const core::Enclosure& e : registry.enclosures())
    if (e.confirmed) out->cuboids.push_back(toCuboidMsg(e));
  return out;
}

std::vector<geometry_msgs::TransformStamped> makeEnclosureFrames(const core::EnclosureRegistry& registry,
                                                                 const std_msgs::Header& header,
                                                                 const std::string& tf_prefix)
{
  std::vector<geometry_msgs::TransformStamped> frames;
  for (const core::Enclosure& e : registry.enclosures())
  {
    if (!e.confirmed) continue;
    geometry_msgs::TransformStamped t;
    t.header = header;
    t.child_frame_id = tf_prefix + std::to_string(e.id);
    t.transform.translation.x = e.position.x();
    t.transform.translation.y = e.position.y();
    t.transform.translation.z = e.position.z();
    t.transform.rotation = toPoseMsg(e.pose()).orientation;
    frames.push_back(t);
  }
  return frames;
}

Enclosure toEnclosureMsg(const core::Enclosure& e)
{
  Enclosure m;
  m.id = e.id;
  m.class_name = e.class_name;
  m.pose.pose = toPoseMsg(e.pose());
  std::copy(e.covariance.begin(), e.covariance.end(), m.pose.covariance.begin());
  m.dimensions.x = e.dimensions.x();
  m.dimensions.y = e.dimensions.y();
  m.dimensions.z = e.dimensions.z();
  m.times_seen = static_cast<std::uint32_t>(e.times_seen);
  m.first_seen = ros::Time(std::max(0.0, e.first_seen));
  m.last_seen = ros::Time(std::max(0.0, e.last_seen));
  m.confirmed = e.confirmed;
  m.most_seen_face = e.mostSeenFace();
  return m;
}

namespace
{
Eigen::Matrix3d rotateBlock(const boost::array<double, 36>& c, int r0, const Eigen::Matrix3d& r)
{
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) m(i, k) = c[(r0 + i) * 6 + r0 + k];
  return r * m * r.transpose();
}
}  // namespace

bool toEnclosureObservation(const Cuboid& c, const Eigen::Isometry3d& T_map_sensor, double stamp,
                            core::EnclosureObservation* o)
{
  const geometry_msgs::Pose& p = c.pose.pose;
  const double qn = std::sqrt(p.orientation.x * p.orientation.x + p.orientation.y * p.orientation.y +
                              p.orientation.z * p.orientation.z + p.orientation.w * p.orientation.w);
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-3 || !std::isfinite(p.position.x) || !std::isfinite(p.position.y) ||
      !std::isfinite(p.position.z))
    return false;
  o->class_name = c.class_name;
  o->dimensions = Eigen::Vector3d(c.dimensions.x, c.dimensions.y, c.dimensions.z);
  const Eigen::Isometry3d T_map_box = T_map_sensor * fromPoseMsg(p);
  o->position = T_map_box.translation();
  o->rotation = T_map_box.linear();
  // Only the position and rotation blocks: the registry fuses them separately.
  const Eigen::Matrix3d r = T_map_sensor.linear();
  const Eigen::Matrix3d pt = rotateBlock(c.pose.covariance, 0, r), rt = rotateBlock(c.pose.covariance, 3, r);
  o->covariance.fill(0.0);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
    {
      o->covariance[i * 6 + k] = pt(i, k);
      o->covariance[(i + 3) * 6 + k + 3] = rt(i, k);
    }
  o->face = c.face;
  o->stamp = stamp;
  return true;
}

bool makeInspectionPath(const core::EnclosureRegistry& registry, std::uint32_t id,
                        const core::InspectionPathRequest& request, const std_msgs::Header& header,
                        nav_msgs::Path* path, std::string* face, std::string* error)
{
  const core::Enclosure* e = registry.find(id);
  if (e == nullptr)
  {
    *error = "no enclosure " + std::to_string(id);
    return false;
  }
  const core::InspectionPath p = core::inspectionPath(*e, request);
  if (!p.ok())
  {
    *error = p.error;
    return false;
  }
  *face = p.face;
  path->header = header;
  path->poses.clear();
  for (const Eigen::Isometry3d& t : p.poses)
  {
    geometry_msgs::PoseStamped s;
    s.header = header;
    s.pose = toPoseMsg(t);
    path->poses.push_back(s);
  }
  return true;
}

}  // namespace substation_perception
