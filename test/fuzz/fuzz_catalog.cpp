// libFuzzer target: the catalog YAML (~catalog_file of MaskCrop, CuboidPose, FitCuboidsServer, EnclosureMap).
// A bad file must give a ConfigError naming the problem, never a crash.
#include "substation_perception/io/catalog.h"

#include "fuzz_input.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  try
  {
    const substation_perception::core::Catalog c =
        substation_perception::core::Catalog::parse(std::string(reinterpret_cast<const char*>(data), size));
    (void)c.classes().size();
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
