/// \file
/// \brief rviz markers of cuboids: the box, its label, and (for fits) the face rectangles and key points.
#pragma once

#include <substation_perception/CuboidArray.h>
#include <substation_perception/RectangleArray.h>

#include <visualization_msgs/MarkerArray.h>

#include <string>

namespace substation_perception
{
/// \brief A stable colour per class name (the same class is the same colour in every view).
std_msgs::ColorRGBA classColor(const std::string& class_name, float alpha);

/// \brief The colour of a face side by what lies beyond it (FaceRectangle::BOUND_*): yellow where the box ends (a
/// true edge, a fold), orange where it is occluded, red where the image border cuts it.
std_msgs::ColorRGBA sideColor(std::uint8_t bound);

/// \brief Markers of one frame: starts with DELETEALL for `ns`-prefixed namespaces, so stale boxes vanish.
/// Box (CUBE, class colour; paler when partial), text "class id" (+ "(partial)", "(face?)"), and, when rectangles
/// is given, the face rectangle (LINE_LIST, each side in its sideColor) and the 5 key points (SPHERE_LIST) of each
/// fitted face.
visualization_msgs::MarkerArrayPtr makeCuboidMarkers(const CuboidArray& cuboids, const RectangleArray* rectangles,
                                                     const std::string& ns);

}  // namespace substation_perception
