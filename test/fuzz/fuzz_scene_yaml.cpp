// libFuzzer target: the simulated camera's scene YAML (~scene_file), relative paths from config/scenes as the
// seeds'. Bad files give a ConfigError.
#include "substation_perception/sim/scene.h"

#include "fuzz_input.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  try
  {
    const substation_perception::core::Scene s = substation_perception::core::parseScene(
        std::string(reinterpret_cast<const char*>(data), size), std::string(SP_SOURCE_DIR) + "/config/scenes");
    (void)s.camera_path.duration();
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
