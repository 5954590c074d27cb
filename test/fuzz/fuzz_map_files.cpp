// libFuzzer target: what load_map reads, the registry YAML and the octree file it names, as files in a folder
// (fuzz_input.h's packing: the map is "m", so m.yaml and the .bt it names). The first byte 0xB7 feeds the rest to
// the octree reader alone, past the YAML's size and hash check. A bad map gives a ConfigError and leaves the map
// in memory as it was.
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/map_store.h"
#include "substation_perception/map/occupancy_map.h"

#include "fuzz_input.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  namespace core = substation_perception::core;
  try
  {
    if (size > 0 && data[0] == 0xB7)
    {
      (void)core::OccupancyMap::fromBinary(std::string(reinterpret_cast<const char*>(data + 1), size - 1),
                                           core::OccupancyMapConfig());
      return 0;
    }
    const fuzz::TempDir dir;
    fuzz::unpackFiles(data, size, dir);
    core::OccupancyMap map;
    core::EnclosureRegistry registry;
    core::loadMap(dir.path(), "m", &map, &registry);
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
