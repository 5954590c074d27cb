#include "substation_perception/io/camera_info_file.h"

#include "substation_perception/common/config_error.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>

namespace substation_perception
{
namespace core
{
namespace
{
std::vector<double> readMatrix(const YAML::Node& node, const std::string& field)
{
  if (!node.IsSequence() || node.size() != 9) throw ConfigError(field, "must be a list of 9 numbers (row-major 3x3)");
  std::vector<double> k(9);
  for (int i = 0; i < 9; ++i)
  {
    try
    {
      k[i] = node[i].as<double>();
    }
    catch (const YAML::Exception&)
    {
      throw ConfigError(field + "[" + std::to_string(i) + "]", "must be a number");
    }
  }
  return k;
}

int readInt(const YAML::Node& root, const char* name, const std::string& where)
{
  if (!root[name]) throw ConfigError(where + ": " + name, "missing");
  try
  {
    return root[name].as<int>();
  }
  catch (const YAML::Exception&)
  {
    throw ConfigError(where + ": " + name, "must be an integer");
  }
}
}  // namespace

CameraIntrinsics parseCameraInfo(const std::string& yaml_text, const std::string& where)
{
  YAML::Node root;
  try
  {
    root = YAML::Load(yaml_text);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(where, std::string("malformed YAML: ") + e.what());
  }
  if (!root.IsMap()) throw ConfigError(where, "expected a camera_info map");

  CameraIntrinsics intr;
  std::vector<double> k;
  if (root["camera_matrix"])  // ROS calibration file (camera_calibration_parsers)
  {
    intr.width = readInt(root, "image_width", where);
    intr.height = readInt(root, "image_height", where);
    k = readMatrix(root["camera_matrix"]["data"], where + ": camera_matrix.data");
  }
  else if (root["K"])  // sensor_msgs/CameraInfo fields
  {
    intr.width = readInt(root, "width", where);
    intr.height = readInt(root, "height", where);
    k = readMatrix(root["K"], where + ": K");
  }
  else
  {
    throw ConfigError(where, "neither camera_matrix nor K found");
  }
  intr.fx = k[0];
  intr.fy = k[4];
  intr.cx = k[2];
  intr.cy = k[5];
  const std::string problem = intr.validate();
  if (!problem.empty()) throw ConfigError(where, problem);
  return intr;
}

CameraIntrinsics loadCameraInfoFile(const std::string& path)
{
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "cannot open camera_info file");
  std::stringstream text;
  text << in.rdbuf();
  return parseCameraInfo(text.str(), path);
}

}  // namespace core
}  // namespace substation_perception
