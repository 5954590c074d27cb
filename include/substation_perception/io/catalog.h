/// \file
/// \brief The catalog of known box classes: class name -> nominal dimensions [x, y, z] in metres.
#pragma once

#include <Eigen/Core>

#include <map>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Known box classes. File format: `classes: {<name>: {dimensions: [x, y, z]}}`.
class Catalog
{
public:
  /// \brief Reads a catalog file; throws ConfigError naming the file and field.
  static Catalog load(const std::string& path);
  /// \brief Parses catalog YAML text; throws ConfigError naming the field.
  static Catalog parse(const std::string& yaml_text);

  void add(const std::string& name, const Eigen::Vector3d& dimensions);
  bool contains(const std::string& name) const { return classes_.count(name) != 0; }
  /// \brief Dimensions of a class; throws ConfigError when unknown.
  const Eigen::Vector3d& dimensions(const std::string& name) const;
  /// \brief Pointer to the dimensions, or nullptr when the class is unknown.
  const Eigen::Vector3d* find(const std::string& name) const;
  const std::map<std::string, Eigen::Vector3d>& classes() const { return classes_; }
  bool empty() const { return classes_.empty(); }

private:
  std::map<std::string, Eigen::Vector3d> classes_;
};

}  // namespace core
}  // namespace substation_perception
