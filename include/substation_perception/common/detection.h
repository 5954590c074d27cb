/// \file
/// \brief A detection as a segmenter reports it: the ROS-free twin of the Detection message, shared by the
/// chain, the distances, scene folders and the simulator.
#pragma once

#include <cstdint>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief The class name of a detection that matches no catalog class (the segmenters' and the simulator's
/// false positives'): the chain gives it a face pose only, the map leaves it out, neither warns about it.
constexpr char kUnknownClass[] = "unknown";

/// \brief A detection as the segmenter reports it (core twin of the Detection message).
struct Detection2D
{
  std::uint16_t id = 0;
  std::string class_name;
  float score = 1.0f;
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;
};

}  // namespace core
}  // namespace substation_perception
