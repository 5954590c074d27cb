#include "substation_perception/ros/chain/cuboid_markers.h"

#include <boost/make_shared.hpp>

namespace substation_perception
{
std_msgs::ColorRGBA classColor(const std::string& class_name, float alpha)
{
  // A fixed palette indexed by a hash of the name: distinct, stable across runs and machines.
  static const float palette[][3] = {{0.12f, 0.47f, 0.71f}, {1.0f, 0.50f, 0.05f},  {0.17f, 0.63f, 0.17f},
                                     {0.58f, 0.40f, 0.74f}, {0.55f, 0.34f, 0.29f}, {0.89f, 0.47f, 0.76f},
                                     {0.74f, 0.74f, 0.13f}, {0.09f, 0.75f, 0.81f}};
  std::uint32_t h = 2166136261u;  // FNV-1a: std::hash may differ between standard libraries
  for (const char c : class_name) h = (h ^ static_cast<std::uint8_t>(c)) * 16777619u;
  const float* rgb = palette[h % (sizeof(palette) / sizeof(palette[0]))];
  std_msgs::ColorRGBA color;
  color.r = rgb[0];
  color.g = rgb[1];
  color.b = rgb[2];
  color.a = alpha;
  return color;
}

std_msgs::ColorRGBA sideColor(std::uint8_t bound)
{
  std_msgs::ColorRGBA color;
  color.a = 1.0f;
  color.r = 1.0f;
  if (bound == FaceRectangle::BOUND_OCCLUDED)
    color.g = 0.5f;
  else if (bound == FaceRectangle::BOUND_BORDER)
    color.g = 0.1f;
  else
    color.g = 0.9f;  // edge, fold (and a message without side_bound)
  return color;
}

visualization_msgs::MarkerArrayPtr makeCuboidMarkers(const CuboidArray& cuboids, const RectangleArray* rectangles,
                                                     const std::string& ns)
{
  visualization_msgs::MarkerArrayPtr out = boost::make_shared<visualization_msgs::MarkerArray>();
  visualization_msgs::Marker clear;
  clear.header = cuboids.header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  out->markers.push_back(clear);

  for (const Cuboid& c : cuboids.cuboids)
  {
    visualization_msgs::Marker box;
    box.header = cuboids.header;
    box.ns = ns + "/boxes";
    box.id = c.id;
    box.type = visualization_msgs::Marker::CUBE;
    box.pose = c.pose.pose;
    box.scale = c.dimensions;
    if (box.scale.z <= 0.0) box.scale.z = 0.01;  // unknown class: the measured face only
    box.color = classColor(c.class_name, c.partial ? 0.35f : 0.6f);
    out->markers.push_back(box);

    visualization_msgs::Marker text = box;
    text.ns = ns + "/labels";
    text.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    text.text = c.class_name + " " + std::to_string(c.id) + (c.partial ? " (partial)" : "") +
                (c.ambiguous ? " (face?)" : "") + (c.face_from_track ? " (tracked face)" : "");
    text.scale.x = text.scale.y = 0.0;
    text.scale.z = 0.1;
    text.color.r = text.color.g = text.color.b = text.color.a = 1.0f;
    out->markers.push_back(text);
  }

  if (rectangles == nullptr) return out;
  int next_id = 0;
  for (const ObjectRectangles& obj : rectangles->objects)
  {
    for (const FaceRectangle& r : obj.rectangles)
    {
      if (!r.status.empty()) continue;
      // The four sides, each in the colour of what lies beyond it: where the box really ends (a true edge or a
      // fold) yellow, occluded orange, cut by the image border red.
      visualization_msgs::Marker outline;
      outline.header = rectangles->header;
      outline.ns = ns + "/faces";
      outline.id = next_id++;
      outline.type = visualization_msgs::Marker::LINE_LIST;
      outline.pose.orientation.w = 1.0;
      outline.scale.x = 0.01;
      outline.color.r = outline.color.g = outline.color.b = outline.color.a = 1.0f;
      static const int side_corners[4][2] = {{0, 3}, {1, 2}, {0, 1}, {2, 3}};  // +u, -u, +v, -v
      for (int k = 0; k < 4; ++k)
      {
        const std_msgs::ColorRGBA color = sideColor(r.side_bound[k]);
        for (const int corner : side_corners[k])
        {
          outline.points.push_back(r.corners[corner]);
          outline.colors.push_back(color);
        }
      }
      out->markers.push_back(outline);

      visualization_msgs::Marker keys = outline;
      keys.ns = ns + "/key_points";
      keys.type = visualization_msgs::Marker::SPHERE_LIST;
      keys.colors.clear();  // the outline's per-side colours; one colour for the key points (rviz wants one a point)
      keys.scale.x = keys.scale.y = keys.scale.z = 0.03;
      keys.color.r = 1.0f;
      keys.color.g = 0.1f;
      keys.color.b = 0.1f;
      keys.points.assign(r.key_points.begin(), r.key_points.end());
      out->markers.push_back(keys);
    }
  }
  return out;
}

}  // namespace substation_perception
