#include "substation_perception/io/catalog.h"

#include "substation_perception/common/config_error.h"

#include <yaml-cpp/yaml.h>

#include <sys/stat.h>

#include <cmath>

namespace substation_perception
{
namespace core
{
namespace
{
Catalog fromNode(const YAML::Node& root, const std::string& where)
{
  const std::string prefix = where.empty() ? std::string() : where + ": ";
  if (!root || !root.IsMap() || !root["classes"])
    throw ConfigError(prefix + "classes", "missing (expected a map of class names)");
  const YAML::Node classes = root["classes"];
  if (!classes.IsMap()) throw ConfigError(prefix + "classes", "must be a map of class names");
  Catalog catalog;
  for (const auto& entry : classes)
  {
    const std::string name = entry.first.as<std::string>();
    const std::string field = prefix + "classes." + name + ".dimensions";
    const YAML::Node dims = entry.second["dimensions"];
    if (!dims) throw ConfigError(field, "missing");
    if (!dims.IsSequence() || dims.size() != 3) throw ConfigError(field, "must be a list of three numbers [x, y, z]");
    Eigen::Vector3d d;
    for (int i = 0; i < 3; ++i)
    {
      try
      {
        d[i] = dims[i].as<double>();
      }
      catch (const YAML::Exception&)
      {
        throw ConfigError(field, "must be a list of three numbers [x, y, z]");
      }
    }
    if (!(d.array() > 0.0).all() || !d.allFinite()) throw ConfigError(field, "dimensions must be positive and finite");
    catalog.add(name, d);
  }
  return catalog;
}
}  // namespace

Catalog Catalog::load(const std::string& path)
{
  // A folder is not a file: yaml-cpp 0.7 opens it, fails reading and leaks its buffer (scripts/fuzz,
  // fuzz_scene_yaml with `catalog_file: .`).
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw ConfigError(path, "cannot open catalog file: not a regular file");
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::BadFile&)
  {
    throw ConfigError(path, "cannot open catalog file");
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(path, std::string("malformed YAML: ") + e.what());
  }
  return fromNode(root, path);
}

Catalog Catalog::parse(const std::string& yaml_text)
{
  YAML::Node root;
  try
  {
    root = YAML::Load(yaml_text);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError("", std::string("malformed YAML: ") + e.what());
  }
  return fromNode(root, "");
}

void Catalog::add(const std::string& name, const Eigen::Vector3d& dimensions)
{
  if (name.empty()) throw ConfigError("classes", "class name must not be empty");
  if (!(dimensions.array() > 0.0).all() || !dimensions.allFinite())
    throw ConfigError("classes." + name + ".dimensions", "dimensions must be positive and finite");
  classes_[name] = dimensions;
}

const Eigen::Vector3d& Catalog::dimensions(const std::string& name) const
{
  const Eigen::Vector3d* d = find(name);
  if (d == nullptr) throw ConfigError("class", "unknown class '" + name + "'");
  return *d;
}

const Eigen::Vector3d* Catalog::find(const std::string& name) const
{
  const auto it = classes_.find(name);
  return it == classes_.end() ? nullptr : &it->second;
}

}  // namespace core
}  // namespace substation_perception
