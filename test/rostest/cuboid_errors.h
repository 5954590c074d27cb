// Shared by the rostest nodes that check fitted cuboids against the simulated camera's ground truth.
#pragma once

#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/common/conversions.h"

#include <substation_perception/CuboidArray.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

/// \brief Translation (m) and rotation (deg, the least over the box's symmetries) errors of the whole (not partial)
/// fits against the truth of the same stamp and id; the class must be the truth's. Returns how many fit messages had
/// a truth message.
inline int wholeFitErrors(const std::vector<boost::shared_ptr<const substation_perception::CuboidArray>>& fits,
                          const std::map<double, boost::shared_ptr<const substation_perception::CuboidArray>>& truth,
                          std::vector<double>* trans, std::vector<double>* rot)
{
  namespace sp = substation_perception;
  int matched = 0;
  for (const auto& fit : fits)
  {
    const auto it = truth.find(fit->header.stamp.toSec());
    if (it == truth.end()) continue;
    ++matched;
    EXPECT_EQ(fit->header.frame_id, it->second->header.frame_id);
    for (const sp::Cuboid& c : fit->cuboids)
      for (const sp::Cuboid& t : it->second->cuboids)
      {
        if (t.id != c.id || c.partial) continue;
        EXPECT_EQ(c.class_name, t.class_name);
        const Eigen::Isometry3d a = sp::fromPoseMsg(c.pose.pose), b = sp::fromPoseMsg(t.pose.pose);
        double best = M_PI;
        for (const auto& s :
             sp::core::boxSymmetries(Eigen::Vector3d(t.dimensions.x, t.dimensions.y, t.dimensions.z), 0.01))
          best = std::min(best, Eigen::AngleAxisd(b.linear().transpose() * a.linear() * s).angle());
        trans->push_back((a.translation() - b.translation()).norm());
        rot->push_back(best * 180.0 / M_PI);
      }
  }
  std::sort(trans->begin(), trans->end());
  std::sort(rot->begin(), rot->end());
  return matched;
}
