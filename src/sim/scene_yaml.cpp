/// \file
/// \brief The scene YAML reader: every field checked, every error a ConfigError naming the field exactly
/// (e.g. "enclosures[2].class", "camera.path[0].position"). The format is in doc/simulated_camera.md.
#include "scene_yaml.h"

#include "substation_perception/common/config_error.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr double kDegToRad = M_PI / 180.0;

std::string child(const std::string& path, const std::string& key)
{
  return path.empty() ? key : path + "." + key;
}
std::string item(const std::string& path, std::size_t index)
{
  return path + "[" + std::to_string(index) + "]";
}

/// Rejects keys the format does not know, so a typo ("postion") is an error instead of a silent default.
void checkKeys(const YAML::Node& node, const std::string& path, std::initializer_list<const char*> allowed)
{
  for (const auto& entry : node)
  {
    const std::string key = entry.first.as<std::string>();
    if (std::find_if(allowed.begin(), allowed.end(), [&key](const char* a) { return key == a; }) == allowed.end())
      throw ConfigError(child(path, key), "unknown key");
  }
}

void requireMap(const YAML::Node& node, const std::string& path)
{
  if (!node.IsMap()) throw ConfigError(path, "must be a map");
}

double toNumber(const YAML::Node& node, const std::string& path)
{
  double value = 0.0;
  if (!node.IsScalar()) throw ConfigError(path, "must be a number");
  try
  {
    value = node.as<double>();
  }
  catch (const YAML::Exception&)
  {
    throw ConfigError(path, "must be a number, got '" + node.Scalar() + "'");
  }
  if (!std::isfinite(value)) throw ConfigError(path, "must be finite");
  return value;
}

double requiredNumber(const YAML::Node& parent, const std::string& key, const std::string& path)
{
  const YAML::Node node = parent[key];
  if (!node) throw ConfigError(child(path, key), "missing");
  return toNumber(node, child(path, key));
}

double optionalNumber(const YAML::Node& parent, const std::string& key, const std::string& path, double fallback)
{
  const YAML::Node node = parent[key];
  return node ? toNumber(node, child(path, key)) : fallback;
}

double positiveNumber(const YAML::Node& parent, const std::string& key, const std::string& path)
{
  const double value = requiredNumber(parent, key, path);
  if (value <= 0.0) throw ConfigError(child(path, key), "must be positive");
  return value;
}

bool optionalBool(const YAML::Node& parent, const std::string& key, const std::string& path, bool fallback)
{
  const YAML::Node node = parent[key];
  if (!node) return fallback;
  try
  {
    if (node.IsScalar()) return node.as<bool>();
  }
  catch (const YAML::Exception&)
  {
  }
  throw ConfigError(child(path, key), "must be true or false");
}

std::string optionalString(const YAML::Node& parent, const std::string& key, const std::string& path,
                           const std::string& fallback)
{
  const YAML::Node node = parent[key];
  if (!node) return fallback;
  if (!node.IsScalar() || node.Scalar().empty()) throw ConfigError(child(path, key), "must be a non-empty string");
  return node.Scalar();
}

/// A list of numbers whose length is one of `sizes`.
std::vector<double> numberList(const YAML::Node& node, const std::string& path,
                               std::initializer_list<std::size_t> sizes, const char* expected)
{
  if (!node.IsSequence() || std::find(sizes.begin(), sizes.end(), node.size()) == sizes.end())
    throw ConfigError(path, std::string("must be a list ") + expected);
  std::vector<double> values;
  for (std::size_t i = 0; i < node.size(); ++i) values.push_back(toNumber(node[i], item(path, i)));
  return values;
}

std::vector<double> requiredList(const YAML::Node& parent, const std::string& key, const std::string& path,
                                 std::initializer_list<std::size_t> sizes, const char* expected)
{
  const YAML::Node node = parent[key];
  if (!node) throw ConfigError(child(path, key), "missing");
  return numberList(node, child(path, key), sizes, expected);
}

Eigen::Vector3f srgbToLinear(const Eigen::Vector3f& srgb)
{
  Eigen::Vector3f linear;
  for (int i = 0; i < 3; ++i)
    linear[i] = srgb[i] <= 0.04045f ? srgb[i] / 12.92f : std::pow((srgb[i] + 0.055f) / 1.055f, 2.4f);
  return linear;
}

/// YAML colours are sRGB in [0, 1] (what a colour picker shows); the scene stores linear RGB for shading.
Eigen::Vector3f optionalColor(const YAML::Node& parent, const std::string& key, const std::string& path,
                              const Eigen::Vector3f& fallback_srgb)
{
  Eigen::Vector3f srgb = fallback_srgb;
  const YAML::Node node = parent[key];
  if (node)
  {
    const std::vector<double> c = numberList(node, child(path, key), {3}, "[r, g, b] of three numbers in [0, 1]");
    for (int i = 0; i < 3; ++i)
    {
      if (c[i] < 0.0 || c[i] > 1.0) throw ConfigError(item(child(path, key), i), "must be in [0, 1]");
      srgb[i] = static_cast<float>(c[i]);
    }
  }
  return srgbToLinear(srgb);
}

Eigen::Isometry3d poseFromYaw(const Eigen::Vector3d& centre, double yaw_deg)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = centre;
  T.linear() = Eigen::AngleAxisd(yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

/// The shortest rotation taking the z axis onto unit vector `axis` (the axis of a cylinder).
Eigen::Matrix3d rotationFromZ(const Eigen::Vector3d& axis)
{
  const Eigen::Vector3d cross = Eigen::Vector3d::UnitZ().cross(axis);
  const double s = cross.norm();
  if (s < 1e-12)
    return axis.z() > 0.0 ? Eigen::Matrix3d::Identity()
                          : Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  return Eigen::AngleAxisd(std::atan2(s, axis.z()), cross / s).toRotationMatrix();
}

/// Centre of an object from a position [x, y, z] (the centre) or [x, y] (standing on the floor).
Eigen::Vector3d centreFrom(const std::vector<double>& position, double half_height, double floor_height)
{
  const double z = position.size() == 3 ? position[2] : floor_height + half_height;
  return Eigen::Vector3d(position[0], position[1], z);
}

const Eigen::Vector3f kEnclosureColor(0.84f, 0.85f, 0.82f);  // RAL 7035 light grey, the usual cabinet paint
const Eigen::Vector3f kClutterColor(0.55f, 0.55f, 0.58f);
const Eigen::Vector3f kWallColor(0.80f, 0.78f, 0.72f);
const Eigen::Vector3f kFloorColor(0.70f, 0.70f, 0.67f);

class SceneParser
{
public:
  explicit SceneParser(const std::string& base_dir) : base_dir_(base_dir) {}

  Scene parse(const YAML::Node& root)
  {
    if (!root || root.IsNull()) throw ConfigError("", "scene is empty");
    requireMap(root, "");
    checkKeys(
        root, "",
        {"frame_id", "catalog_file", "catalog", "floor", "walls", "enclosures", "clutter", "equipment", "camera"});
    scene_.frame_id = optionalString(root, "frame_id", "", "map");
    parseCatalog(root);
    parseFloor(root["floor"]);
    forEach(root, "walls", [this](const YAML::Node& n, const std::string& p) { parseWall(n, p); });
    forEach(root, "enclosures", [this](const YAML::Node& n, const std::string& p) { parseEnclosure(n, p); });
    forEach(root, "clutter", [this](const YAML::Node& n, const std::string& p) { parseClutter(n, p); });
    forEach(root, "equipment", [this](const YAML::Node& n, const std::string& p) { parseEquipment(n, p); });
    if (!root["camera"]) throw ConfigError("camera", "missing");
    parseCamera(root["camera"], "camera");
    return scene_;
  }

private:
  template <typename F>
  void forEach(const YAML::Node& root, const std::string& key, F f)
  {
    const YAML::Node list = root[key];
    if (!list) return;
    if (!list.IsSequence()) throw ConfigError(key, "must be a list");
    for (std::size_t i = 0; i < list.size(); ++i)
    {
      requireMap(list[i], item(key, i));
      f(list[i], item(key, i));
    }
  }

  void parseCatalog(const YAML::Node& root)
  {
    if (root["catalog_file"])
    {
      const std::string file = optionalString(root, "catalog_file", "", "");
      const std::string path = file[0] == '/' ? file : base_dir_ + "/" + file;
      if (!std::ifstream(path).good()) throw ConfigError("catalog_file", "cannot open catalog file '" + path + "'");
      scene_.catalog = Catalog::load(path);
    }
    if (root["catalog"])
    {
      Catalog inline_catalog;
      try
      {
        inline_catalog = Catalog::parse(YAML::Dump(root["catalog"]));
      }
      catch (const ConfigError& e)
      {
        throw ConfigError(child("catalog", e.field()), std::string(e.what()).substr(e.field().size() + 2));
      }
      // Inline classes add to (and override) those of the catalog file.
      for (const auto& c : inline_catalog.classes()) scene_.catalog.add(c.first, c.second);
    }
  }

  void parseFloor(const YAML::Node& node)
  {
    scene_.floor_color = srgbToLinear(kFloorColor);
    if (!node) return;
    requireMap(node, "floor");
    checkKeys(node, "floor", {"enabled", "height", "color"});
    scene_.has_floor = optionalBool(node, "enabled", "floor", true);
    scene_.floor_height = optionalNumber(node, "height", "floor", 0.0);
    scene_.floor_color = optionalColor(node, "color", "floor", kFloorColor);
  }

  void parseWall(const YAML::Node& node, const std::string& path)
  {
    checkKeys(node, path, {"from", "to", "height", "thickness", "base_z", "color", "name"});
    const std::vector<double> from = requiredList(node, "from", path, {2}, "[x, y]");
    const std::vector<double> to = requiredList(node, "to", path, {2}, "[x, y]");
    const Eigen::Vector2d a(from[0], from[1]), b(to[0], to[1]);
    const double length = (b - a).norm();
    if (length <= 0.0) throw ConfigError(child(path, "to"), "must differ from 'from'");
    const double height = positiveNumber(node, "height", path);
    const double thickness = node["thickness"] ? positiveNumber(node, "thickness", path) : 0.2;
    const double base_z = optionalNumber(node, "base_z", path, scene_.floor_height);
    SceneObject wall;
    wall.class_name = "wall";
    wall.name = uniqueName(optionalString(node, "name", path, "wall_" + std::to_string(++wall_count_)), path);
    wall.dimensions = Eigen::Vector3d(length, thickness, height);
    const Eigen::Vector2d mid = 0.5 * (a + b);
    wall.T_map_object = poseFromYaw(Eigen::Vector3d(mid.x(), mid.y(), base_z + 0.5 * height),
                                    std::atan2(b.y() - a.y(), b.x() - a.x()) / kDegToRad);
    wall.color = optionalColor(node, "color", path, kWallColor);
    scene_.objects.push_back(wall);
  }

  const Eigen::Vector3d& catalogClass(const YAML::Node& node, const std::string& path, std::string* name)
  {
    const YAML::Node cls = node["class"];
    if (!cls) throw ConfigError(child(path, "class"), "missing");
    *name = optionalString(node, "class", path, "");
    const Eigen::Vector3d* dims = scene_.catalog.find(*name);
    if (dims == nullptr)
    {
      std::string known;
      for (const auto& c : scene_.catalog.classes()) known += (known.empty() ? "" : ", ") + c.first;
      throw ConfigError(child(path, "class"),
                        "unknown class '" + *name + "' (catalog has: " + (known.empty() ? "no classes" : known) + ")");
    }
    return *dims;
  }

  void addEnclosure(const std::string& class_name, const Eigen::Vector3d& dims, const Eigen::Isometry3d& pose,
                    const Eigen::Vector3f& color, const std::string& name, const std::string& path)
  {
    if (instance_count_ >= 65535) throw ConfigError(path, "more than 65535 enclosures");
    SceneObject box;
    box.class_name = class_name;
    box.dimensions = dims;
    box.T_map_object = pose;
    box.color = color;
    box.instance_id = static_cast<std::uint16_t>(++instance_count_);
    box.name = uniqueName(name.empty() ? class_name + "_" + std::to_string(box.instance_id) : name, path);
    scene_.objects.push_back(box);
  }

  void parseEnclosure(const YAML::Node& node, const std::string& path)
  {
    if (node["row"])
    {
      checkKeys(node, path, {"row"});
      parseRow(node["row"], child(path, "row"));
      return;
    }
    checkKeys(node, path, {"class", "position", "yaw_deg", "color", "name"});
    std::string class_name;
    const Eigen::Vector3d dims = catalogClass(node, path, &class_name);
    const std::vector<double> position = requiredList(node, "position", path, {2, 3}, "[x, y] or [x, y, z]");
    const Eigen::Isometry3d pose = poseFromYaw(centreFrom(position, 0.5 * dims.z(), scene_.floor_height),
                                               optionalNumber(node, "yaw_deg", path, 0.0));
    addEnclosure(class_name, dims, pose, optionalColor(node, "color", path, kEnclosureColor),
                 optionalString(node, "name", path, ""), path);
  }

  void parseRow(const YAML::Node& node, const std::string& path)
  {
    requireMap(node, path);
    checkKeys(node, path, {"class", "start", "direction_deg", "count", "gap_m", "yaw_deg", "color", "name_prefix"});
    std::string class_name;
    const Eigen::Vector3d dims = catalogClass(node, path, &class_name);
    const std::vector<double> start = requiredList(node, "start", path, {2, 3}, "[x, y] or [x, y, z]");
    const double count_value = requiredNumber(node, "count", path);
    if (count_value < 1.0 || count_value != std::floor(count_value) || count_value > 1000.0)
      throw ConfigError(child(path, "count"), "must be an integer in [1, 1000]");
    const int count = static_cast<int>(count_value);
    std::vector<double> gaps(count > 1 ? count - 1 : 0, 0.02);
    const YAML::Node gap_node = node["gap_m"];
    if (gap_node && gap_node.IsSequence())
    {
      if (gap_node.size() != gaps.size())
        throw ConfigError(child(path, "gap_m"),
                          "a list of gaps must have count - 1 = " + std::to_string(gaps.size()) + " entries");
      for (std::size_t i = 0; i < gaps.size(); ++i) gaps[i] = toNumber(gap_node[i], item(child(path, "gap_m"), i));
    }
    else if (gap_node)
    {
      std::fill(gaps.begin(), gaps.end(), toNumber(gap_node, child(path, "gap_m")));
    }
    for (std::size_t i = 0; i < gaps.size(); ++i)
      if (gaps[i] < 0.0) throw ConfigError(child(path, "gap_m"), "gaps must not be negative");
    const double direction_deg = optionalNumber(node, "direction_deg", path, 0.0);
    const double yaw_deg = optionalNumber(node, "yaw_deg", path, direction_deg);
    const Eigen::Vector3f color = optionalColor(node, "color", path, kEnclosureColor);
    const std::string prefix = optionalString(node, "name_prefix", path, "");
    // Boxes stand side by side: the step is the box's extent along the row plus the gap.
    const double relative = (yaw_deg - direction_deg) * kDegToRad;
    const double extent = std::abs(std::cos(relative)) * dims.x() + std::abs(std::sin(relative)) * dims.y();
    const Eigen::Vector3d direction(std::cos(direction_deg * kDegToRad), std::sin(direction_deg * kDegToRad), 0.0);
    Eigen::Vector3d centre = centreFrom(start, 0.5 * dims.z(), scene_.floor_height);
    for (int i = 0; i < count; ++i)
    {
      if (i > 0) centre += (extent + gaps[i - 1]) * direction;
      addEnclosure(class_name, dims, poseFromYaw(centre, yaw_deg), color,
                   prefix.empty() ? std::string() : prefix + "_" + std::to_string(i + 1), path);
    }
  }

  /// A clutter item: exactly one of a box or a cylinder, unlabelled.
  void parseClutter(const YAML::Node& node, const std::string& path)
  {
    checkKeys(node, path, {"box", "cylinder"});
    SceneObject object;
    object.class_name = "clutter";
    if (node["box"] && !node["cylinder"])
      parseClutterBox(node["box"], child(path, "box"), object);
    else if (node["cylinder"] && !node["box"])
      parseClutterCylinder(node["cylinder"], child(path, "cylinder"), object);
    else
      throw ConfigError(path, "must hold exactly one of 'box' or 'cylinder'");
    scene_.objects.push_back(object);
  }

  void parseClutterBox(const YAML::Node& box, const std::string& p, SceneObject& object)
  {
    requireMap(box, p);
    checkKeys(box, p, {"dimensions", "position", "yaw_deg", "color", "name"});
    const std::vector<double> d = requiredList(box, "dimensions", p, {3}, "[x, y, z]");
    for (int i = 0; i < 3; ++i)
      if (d[i] <= 0.0) throw ConfigError(item(child(p, "dimensions"), i), "must be positive");
    object.dimensions = Eigen::Vector3d(d[0], d[1], d[2]);
    const std::vector<double> position = requiredList(box, "position", p, {2, 3}, "[x, y] or [x, y, z]");
    object.T_map_object =
        poseFromYaw(centreFrom(position, 0.5 * d[2], scene_.floor_height), optionalNumber(box, "yaw_deg", p, 0.0));
    object.color = optionalColor(box, "color", p, kClutterColor);
    object.name = uniqueName(optionalString(box, "name", p, "clutter_" + std::to_string(++clutter_count_)), p);
  }

  void parseClutterCylinder(const YAML::Node& cyl, const std::string& p, SceneObject& object)
  {
    requireMap(cyl, p);
    checkKeys(cyl, p, {"radius", "height", "position", "axis", "color", "name"});
    const double radius = positiveNumber(cyl, "radius", p);
    const double height = positiveNumber(cyl, "height", p);
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    if (cyl["axis"])
    {
      const std::vector<double> a = numberList(cyl["axis"], child(p, "axis"), {3}, "[x, y, z] (a direction)");
      axis = Eigen::Vector3d(a[0], a[1], a[2]);
      if (axis.norm() < 1e-9) throw ConfigError(child(p, "axis"), "must not be zero");
      axis.normalize();
    }
    object.shape = ShapeType::kCylinder;
    object.dimensions = Eigen::Vector3d(2.0 * radius, 2.0 * radius, height);
    // Standing on the floor means the lowest point of the (possibly tilted) cylinder touches it.
    const double half_z =
        0.5 * height * std::abs(axis.z()) + radius * std::sqrt(std::max(0.0, 1.0 - axis.z() * axis.z()));
    const std::vector<double> position = requiredList(cyl, "position", p, {2, 3}, "[x, y] or [x, y, z]");
    object.T_map_object.translation() = centreFrom(position, half_z, scene_.floor_height);
    object.T_map_object.linear() = rotationFromZ(axis);
    object.color = optionalColor(cyl, "color", p, kClutterColor);
    object.name = uniqueName(optionalString(cyl, "name", p, "clutter_" + std::to_string(++clutter_count_)), p);
  }

  /// Equipment for BoxDepth: a box or an upright cylinder with a class name, labelled after the enclosures.
  void parseEquipment(const YAML::Node& node, const std::string& path)
  {
    checkKeys(node, path, {"class", "shape", "dimensions", "radius", "height", "position", "yaw_deg", "color", "name"});
    if (!node["class"]) throw ConfigError(child(path, "class"), "missing");
    SceneObject object;
    object.class_name = optionalString(node, "class", path, "");
    object.equipment = true;
    const std::string shape = optionalString(node, "shape", path, "box");
    double half_z = 0.0;
    if (shape == "box")
    {
      if (node["radius"] || node["height"]) throw ConfigError(path, "a box takes 'dimensions', not radius/height");
      const std::vector<double> d = requiredList(node, "dimensions", path, {3}, "[x, y, z]");
      for (int i = 0; i < 3; ++i)
        if (d[i] <= 0.0) throw ConfigError(item(child(path, "dimensions"), i), "must be positive");
      object.dimensions = Eigen::Vector3d(d[0], d[1], d[2]);
      half_z = 0.5 * d[2];
    }
    else if (shape == "cylinder")
    {
      if (node["dimensions"]) throw ConfigError(child(path, "dimensions"), "a cylinder takes 'radius' and 'height'");
      const double radius = positiveNumber(node, "radius", path);
      const double height = positiveNumber(node, "height", path);
      object.shape = ShapeType::kCylinder;
      object.dimensions = Eigen::Vector3d(2.0 * radius, 2.0 * radius, height);
      half_z = 0.5 * height;
    }
    else
    {
      throw ConfigError(child(path, "shape"), "must be 'box' or 'cylinder', got '" + shape + "'");
    }
    const std::vector<double> position = requiredList(node, "position", path, {2, 3}, "[x, y] or [x, y, z]");
    object.T_map_object =
        poseFromYaw(centreFrom(position, half_z, scene_.floor_height), optionalNumber(node, "yaw_deg", path, 0.0));
    object.color = optionalColor(node, "color", path, kClutterColor);
    if (instance_count_ >= 65535) throw ConfigError(path, "more than 65535 labelled objects");
    object.instance_id = static_cast<std::uint16_t>(++instance_count_);
    const std::string fallback = object.class_name + "_" + std::to_string(object.instance_id);
    object.name = uniqueName(optionalString(node, "name", path, fallback), path);
    scene_.objects.push_back(object);
  }

  void parseCamera(const YAML::Node& node, const std::string& path)
  {
    requireMap(node, path);
    checkKeys(node, path, {"path", "loop"});
    scene_.camera_path.loop = optionalBool(node, "loop", path, true);
    const std::string list_path = child(path, "path");
    const YAML::Node list = node["path"];
    if (!list) throw ConfigError(list_path, "missing");
    if (!list.IsSequence() || list.size() == 0) throw ConfigError(list_path, "must be a non-empty list of keyframes");
    for (std::size_t i = 0; i < list.size(); ++i)
    {
      const std::string p = item(list_path, i);
      requireMap(list[i], p);
      checkKeys(list[i], p, {"t", "position", "yaw_deg", "pitch_deg", "roll_deg"});
      CameraKeyframe k;
      k.t = requiredNumber(list[i], "t", p);
      if (i > 0 && k.t <= scene_.camera_path.keyframes.back().t)
        throw ConfigError(child(p, "t"), "must be greater than the previous keyframe's t");
      const std::vector<double> position = requiredList(list[i], "position", p, {3}, "[x, y, z]");
      k.position = Eigen::Vector3d(position[0], position[1], position[2]);
      k.yaw_deg = optionalNumber(list[i], "yaw_deg", p, 0.0);
      k.pitch_deg = optionalNumber(list[i], "pitch_deg", p, 0.0);
      k.roll_deg = optionalNumber(list[i], "roll_deg", p, 0.0);
      scene_.camera_path.keyframes.push_back(k);
    }
  }

  std::string uniqueName(const std::string& name, const std::string& path)
  {
    if (!names_.insert(name).second) throw ConfigError(path, "duplicate object name '" + name + "'");
    return name;
  }

  std::string base_dir_;
  Scene scene_;
  std::set<std::string> names_;
  int instance_count_ = 0;
  int wall_count_ = 0;
  int clutter_count_ = 0;
};
}  // namespace

Scene sceneFromYaml(const YAML::Node& root, const std::string& base_dir)
{
  return SceneParser(base_dir).parse(root);
}

}  // namespace core
}  // namespace substation_perception
