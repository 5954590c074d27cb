// readClassNames: a names file, one name a line, or a YOLO data.yaml with `names:` as a list or a map.
#include "substation_perception/common/config_error.h"
#include "substation_perception/segment/network_segmenter.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>

namespace substation_perception
{
namespace core
{
namespace
{
bool endsWith(const std::string& s, const std::string& tail)
{
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string trimmed(const std::string& s)
{
  const std::size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return std::string();
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

std::vector<std::string> readYamlNames(const std::string& path)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(path, std::string("not a YAML file: ") + e.what());
  }
  const YAML::Node names = root["names"];
  std::vector<std::string> out;
  if (names.IsSequence())
  {
    for (const YAML::Node& n : names) out.push_back(n.as<std::string>());
    return out;
  }
  if (!names.IsMap()) throw ConfigError(path, "no `names:` list or map");
  std::map<int, std::string> by_index;
  for (const auto& kv : names)
  {
    int index = -1;
    try
    {
      index = kv.first.as<int>();
    }
    catch (const YAML::Exception&)
    {
      throw ConfigError(path, "names: key '" + kv.first.as<std::string>() + "' is not a class index");
    }
    by_index[index] = kv.second.as<std::string>();
  }
  for (const auto& kv : by_index)
  {
    if (kv.first != static_cast<int>(out.size()))
      throw ConfigError(path, "names: the indices are not 0.." + std::to_string(by_index.size() - 1));
    out.push_back(kv.second);
  }
  return out;
}
}  // namespace

std::vector<std::string> readClassNames(const std::string& path)
{
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "cannot be read (missing, or no permission)");
  std::vector<std::string> names;
  if (endsWith(path, ".yaml") || endsWith(path, ".yml"))
    names = readYamlNames(path);
  else
    for (std::string line; std::getline(in, line);)
    {
      line = trimmed(line);
      if (!line.empty() && line[0] != '#') names.push_back(line);
    }
  if (names.empty()) throw ConfigError(path, "holds no class name");
  return names;
}

}  // namespace core
}  // namespace substation_perception
