/// \file
/// \brief The scene YAML reader behind parseScene() and loadScene() (private to the core).
#pragma once

#include "substation_perception/sim/scene.h"

#include <yaml-cpp/yaml.h>

#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Builds a Scene from a parsed YAML document; base_dir resolves a relative catalog_file.
/// Throws ConfigError naming the bad field (YAML::Exception may escape for malformed nodes).
Scene sceneFromYaml(const YAML::Node& root, const std::string& base_dir);

}  // namespace core
}  // namespace substation_perception
