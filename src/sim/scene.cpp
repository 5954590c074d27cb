/// \file
/// \brief The scene's camera path, and parseScene() / loadScene() (the YAML reader is scene_yaml.cpp).
#include "substation_perception/sim/scene.h"

#include "scene_yaml.h"
#include "substation_perception/common/config_error.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr double kDegToRad = M_PI / 180.0;

/// Optical frame (x right, y down, z forward) expressed in the body frame (x forward, y left, z up).
Eigen::Matrix3d bodyToOptical()
{
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

Eigen::Quaterniond bodyOrientation(const CameraKeyframe& k)
{
  // Positive pitch about body y turns the forward axis towards -z, i.e. looks down.
  return Eigen::Quaterniond(Eigen::AngleAxisd(k.yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(k.pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(k.roll_deg * kDegToRad, Eigen::Vector3d::UnitX()));
}
}  // namespace

double CameraPath::duration() const
{
  return keyframes.size() < 2 ? 0.0 : keyframes.back().t - keyframes.front().t;
}

Eigen::Isometry3d CameraPath::poseAt(double t) const
{
  if (keyframes.empty()) return opticalPose(CameraKeyframe());
  if (keyframes.size() == 1) return opticalPose(keyframes.front());
  const double t0 = keyframes.front().t;
  const double length = duration();
  double s = t - t0;
  if (loop)
  {
    s = std::fmod(s, length);
    if (s < 0.0) s += length;
  }
  else
  {
    s = std::min(std::max(s, 0.0), length);
  }
  s += t0;
  std::size_t i = 1;
  while (i + 1 < keyframes.size() && keyframes[i].t < s) ++i;
  const CameraKeyframe& a = keyframes[i - 1];
  const CameraKeyframe& b = keyframes[i];
  const double w = std::min(1.0, std::max(0.0, (s - a.t) / (b.t - a.t)));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = (1.0 - w) * a.position + w * b.position;
  T.linear() = bodyOrientation(a).slerp(w, bodyOrientation(b)).toRotationMatrix() * bodyToOptical();
  return T;
}

Eigen::Isometry3d opticalPose(const CameraKeyframe& keyframe)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = keyframe.position;
  T.linear() = bodyOrientation(keyframe).toRotationMatrix() * bodyToOptical();
  return T;
}

std::vector<const SceneObject*> Scene::enclosures() const
{
  std::vector<const SceneObject*> result;
  for (const SceneObject& o : objects)
    if (o.instance_id > 0 && !o.equipment) result.push_back(&o);
  return result;
}

Scene parseScene(const std::string& yaml_text, const std::string& base_dir)
{
  YAML::Node root;
  try
  {
    root = YAML::Load(yaml_text);
  }
  catch (const YAML::Exception& e)
  {
    std::ostringstream problem;
    problem << "malformed YAML at line " << e.mark.line + 1 << ", column " << e.mark.column + 1 << ": " << e.msg;
    throw ConfigError("", problem.str());
  }
  try
  {
    return sceneFromYaml(root, base_dir);
  }
  catch (const YAML::Exception& e)
  {
    // Anything the checks above did not anticipate still becomes a typed error.
    throw ConfigError("", std::string("invalid scene: ") + e.what());
  }
}

Scene loadScene(const std::string& path)
{
  std::ifstream file(path);
  if (!file.good()) throw ConfigError(path, "cannot open scene file");
  std::stringstream text;
  text << file.rdbuf();
  const std::size_t slash = path.find_last_of('/');
  const std::string base_dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  try
  {
    return parseScene(text.str(), base_dir);
  }
  catch (const ConfigError& e)
  {
    const std::string problem = e.field().empty() ? e.what() : std::string(e.what()).substr(e.field().size() + 2);
    throw ConfigError(e.field().empty() ? path : path + ": " + e.field(), problem);
  }
}

}  // namespace core
}  // namespace substation_perception
