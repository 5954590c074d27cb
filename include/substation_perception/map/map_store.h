/// \file
/// \brief Persistence of the map: the octree (.bt) and the registry (YAML) in a map directory, written atomically
/// (temporary file, fsync, rename) so that a crash leaves either the previous map or the new one, never a mix.
///
/// Files of a map named N: N.yaml (the registry and the header, the commit point) and N.<generation>.bt (the tree
/// the YAML names, with its size and FNV-1a hash). A save writes the new .bt first, then commits the YAML, then
/// removes older generations: whatever moment a crash hits, N.yaml names a complete tree. See doc/enclosure_map.md.
#pragma once

#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/occupancy_map.h"

#include <functional>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Empty when `name` is a plain map name (letters, digits, '_', '-', '.'; no "..", no '/'), else why not.
std::string checkMapName(const std::string& name);

/// \brief Writes `bytes` to path atomically: path.tmp, fsync, rename, fsync of the directory. `before_rename`
/// (tests) runs after the data is written and before the rename; if it throws, the temporary file is removed and
/// the exception propagates, leaving any previous file untouched. Throws ConfigError on an I/O error.
void writeFileAtomic(const std::string& path, const std::string& bytes,
                     const std::function<void()>& before_rename = std::function<void()>());

struct SavedMapInfo
{
  std::string yaml_path;
  std::string octree_path;
  std::size_t octree_bytes = 0;
  std::size_t enclosures = 0;
};

/// \brief Saves map and registry as `name` in directory (created if missing). Throws ConfigError (bad name,
/// I/O error). before_rename as in writeFileAtomic, applied to the YAML commit.
SavedMapInfo saveMap(const std::string& directory, const std::string& name, const OccupancyMap& map,
                     const EnclosureRegistry& registry, const std::string& map_frame,
                     const std::function<void()>& before_rename = std::function<void()>());

/// \brief True when directory/name.yaml exists.
bool mapExists(const std::string& directory, const std::string& name);

/// \brief Loads `name` into *map and *registry only when everything reads and checks (hash, resolution, fields);
/// otherwise throws ConfigError with the reason and leaves both untouched.
void loadMap(const std::string& directory, const std::string& name, OccupancyMap* map, EnclosureRegistry* registry);

}  // namespace core
}  // namespace substation_perception
