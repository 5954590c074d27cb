/// \file
/// \brief The typed error the core throws for bad configuration (scene, catalog, parameters).
#pragma once

#include <stdexcept>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief A configuration value is missing or wrong; field() names it (e.g. "enclosures[2].class").
class ConfigError : public std::runtime_error
{
public:
  ConfigError(const std::string& field, const std::string& problem)
    : std::runtime_error(field.empty() ? problem : field + ": " + problem), field_(field)
  {
  }
  const std::string& field() const { return field_; }

private:
  std::string field_;
};

}  // namespace core
}  // namespace substation_perception
