/// \file
/// \brief Test/benchmark support: a chain fit as the registry's observation in the map frame, its covariance rotated
/// with it (what the EnclosureMap nodelet does with a Cuboid message). Shared by test_enclosure_row and
/// bench/eval_map_enclosures.
#pragma once

#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/map/enclosure_registry.h"

#include <Eigen/Geometry>

namespace substation_perception
{
namespace core
{
inline EnclosureObservation fitInMap(const InstanceFit& fit, const Eigen::Isometry3d& T_map_cam, double stamp)
{
  EnclosureObservation o;
  o.class_name = fit.class_name;
  o.dimensions = fit.cuboid.dimensions;
  const Eigen::Isometry3d t = T_map_cam * fit.cuboid.pose();
  o.position = t.translation();
  o.rotation = t.linear();
  const Eigen::Matrix3d r = T_map_cam.linear();
  for (int b = 0; b < 2; ++b)  // the position and rotation blocks
  {
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) m(i, k) = fit.cuboid.covariance[(3 * b + i) * 6 + 3 * b + k];
    m = r * m * r.transpose();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) o.covariance[(3 * b + i) * 6 + 3 * b + k] = m(i, k);
  }
  o.face = fit.cuboid.face;
  o.stamp = stamp;
  return o;
}

}  // namespace core
}  // namespace substation_perception
