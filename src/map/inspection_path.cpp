// The inspection path: a closed loop along the periphery of one face, at a standoff, looking at the face.
#include "substation_perception/map/inspection_path.h"

#include <cmath>

namespace substation_perception
{
namespace core
{
InspectionPath inspectionPath(const Enclosure& enclosure, const InspectionPathRequest& request)
{
  InspectionPath out;
  out.face = request.face.empty() ? enclosure.mostSeenFace() : request.face;
  const int fi = faceIndex(out.face);
  if (fi < 0)
  {
    out.error = "face '" + out.face + "' is not one of +x -x +y -y +z -z";
    return out;
  }
  if (!(request.standoff >= 0.0) || !std::isfinite(request.standoff))
  {
    out.error = "standoff must be >= 0";
    return out;
  }
  if (!(request.step > 0.0) || !std::isfinite(request.step))
  {
    out.error = "step must be > 0";
    return out;
  }
  const int k = fi / 2;
  const double sign = (fi % 2 == 0) ? 1.0 : -1.0;
  // In-plane axes a, b such that (a, b, n) is right-handed: the loop a -> b runs counter-clockwise seen from
  // outside the face.
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  Eigen::Vector3d n = Eigen::Vector3d::Zero(), ea = Eigen::Vector3d::Zero(), eb = Eigen::Vector3d::Zero();
  n[k] = sign;
  ea[a] = 1.0;
  eb[b] = sign;
  const double ha = 0.5 * enclosure.dimensions[a] - request.inset;
  const double hb = 0.5 * enclosure.dimensions[b] - request.inset;
  if (!(ha > 0.0 && hb > 0.0) || !std::isfinite(request.inset))
  {
    out.error = "inset leaves no periphery on face " + out.face;
    return out;
  }
  const double offset = 0.5 * enclosure.dimensions[k] + request.standoff;
  const Eigen::Vector3d corners[4] = {offset * n - ha * ea - hb * eb, offset * n + ha * ea - hb * eb,
                                      offset * n + ha * ea + hb * eb, offset * n - ha * ea + hb * eb};

  // Orientation, the same for every pose of the face: x looks at the face, z as upright as possible.
  const Eigen::Matrix3d& r = enclosure.rotation;
  const Eigen::Vector3d x = -(r * n);
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(up.dot(x)) > 0.9) up = r.col(2).cross(x).norm() > 0.1 ? r.col(2) : r.col(0);
  const Eigen::Vector3d z = (up - up.dot(x) * x).normalized();
  Eigen::Matrix3d orientation;
  orientation.col(0) = x;
  orientation.col(1) = z.cross(x);
  orientation.col(2) = z;

  const auto push = [&](const Eigen::Vector3d& p_box)
  {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation;
    t.translation() = enclosure.position + r * p_box;
    out.poses.push_back(t);
  };
  for (int c = 0; c < 4; ++c)
  {
    const Eigen::Vector3d& p0 = corners[c];
    const Eigen::Vector3d& p1 = corners[(c + 1) % 4];
    const int segments = std::max(1, static_cast<int>(std::ceil((p1 - p0).norm() / request.step - 1e-9)));
    for (int s = 0; s < segments; ++s) push(p0 + (p1 - p0) * (static_cast<double>(s) / segments));
  }
  out.poses.push_back(out.poses.front());  // closed loop
  return out;
}

}  // namespace core
}  // namespace substation_perception
