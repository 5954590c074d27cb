// libFuzzer target: a scene folder as fit_scene and the bag tools read it (cloud.pcd or depth.png, labels.png,
// instances.yaml, camera_info.yaml, color.png, gt.yaml), packed as fuzz_input.h says; what it reads then goes
// through the chain as fit_scene sends it.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/io/scene_folder.h"

#include "fuzz_input.h"

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  try
  {
    const fuzz::TempDir dir;
    fuzz::unpackFiles(data, size, dir);
    namespace core = substation_perception::core;
    static const core::Catalog catalog = core::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
    const core::SceneFolder scene = core::readSceneFolder(dir.path());
    (void)core::fitCuboids(scene.cloud(), scene.labelView(), scene.instances, catalog, core::CuboidPipelineConfig());
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
