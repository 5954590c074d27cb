// libFuzzer target: camera_info YAML files (calibration files, scene folders' camera_info.yaml).
#include "substation_perception/io/camera_info_file.h"

#include "fuzz_input.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  try
  {
    (void)substation_perception::core::parseCameraInfo(std::string(reinterpret_cast<const char*>(data), size));
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
