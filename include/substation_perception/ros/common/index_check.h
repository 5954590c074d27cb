/// \file
/// \brief Checks that organized indices received from an upstream stage fit the frame (cloud or depth image) they
/// refer to.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
/// \brief "" when every index addresses a point of the cloud, else the problem.
inline std::string checkIndices(const std::vector<std::uint32_t>& indices, std::uint32_t width, std::uint32_t height)
{
  const std::uint64_t size = static_cast<std::uint64_t>(width) * height;
  for (const std::uint32_t i : indices)
    if (i >= size) return "index " + std::to_string(i) + " is outside the " + std::to_string(size) + "-point cloud";
  return std::string();
}

/// \brief "" when the upstream result was made for a frame of this size, else the problem.
inline std::string checkCloudSize(std::uint32_t width, std::uint32_t height, std::uint32_t frame_width,
                                  std::uint32_t frame_height)
{
  if (width == frame_width && height == frame_height) return std::string();
  return "made for a " + std::to_string(width) + "x" + std::to_string(height) + " cloud, got " +
         std::to_string(frame_width) + "x" + std::to_string(frame_height);
}

}  // namespace substation_perception
