// Shared by the fuzz targets that run the chain: the project's catalog, loaded once (not per input).
#pragma once

#include "substation_perception/io/catalog.h"

#include <string>

namespace fuzz
{
inline const substation_perception::core::Catalog& projectCatalog()
{
  static const substation_perception::core::Catalog c =
      substation_perception::core::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
  return c;
}
}  // namespace fuzz
