#include "substation_perception/ros/map/markers.h"

#include "substation_perception/ros/chain/cuboid_markers.h"

#include <sensor_msgs/point_cloud2_iterator.h>

#include <boost/make_shared.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace substation_perception
{
std_msgs::ColorRGBA heightColor(double h)
{
  h = std::min(1.0, std::max(0.0, h));
  const double hue = (1.0 - h) * 4.0;  // 0..4: red, yellow, green, cyan, blue
  const int i = static_cast<int>(std::floor(hue));
  const double f = hue - i;
  std_msgs::ColorRGBA c;
  c.a = 1.0;
  switch (std::min(i, 3))
  {
    case 0:
      c.r = 1;
      c.g = f;
      c.b = 0;
      break;
    case 1:
      c.r = 1 - f;
      c.g = 1;
      c.b = 0;
      break;
    case 2:
      c.r = 0;
      c.g = 1;
      c.b = f;
      break;
    default:
      c.r = 0;
      c.g = 1 - f;
      c.b = 1;
      break;
  }
  return c;
}

visualization_msgs::MarkerArrayPtr makeEnclosureMarkers(const CuboidArray& enclosures,
                                                        const core::EnclosureRegistry& registry, double resolution)
{
  visualization_msgs::MarkerArrayPtr markers = makeCuboidMarkers(enclosures, nullptr, "enclosure");
  for (visualization_msgs::Marker& m : markers->markers)
  {
    if (m.type == visualization_msgs::Marker::CUBE)
    {
      m.scale.x += resolution;
      m.scale.y += resolution;
      m.scale.z += resolution;
      m.color.a = 1.0f;
    }
    else if (m.type == visualization_msgs::Marker::TEXT_VIEW_FACING)
    {
      if (const core::Enclosure* e = registry.find(static_cast<std::uint32_t>(m.id)))
      {
        m.text = e->class_name + " #" + std::to_string(e->id) + " (" + std::to_string(e->times_seen) + "x)";
        m.pose.position.z += 0.5 * e->dimensions.z() + 0.12;
      }
    }
  }
  return markers;
}

HiddenBoxes enclosureBoxesToHide(const core::EnclosureRegistry& registry, double resolution)
{
  HiddenBoxes hidden;
  for (const core::Enclosure& e : registry.enclosures())
    if (e.confirmed && e.dimensions.allFinite())
    {
      HiddenBox h;
      h.box_from_map = e.pose().inverse();
      h.half = 0.5 * e.dimensions.array() + resolution;
      hidden.push_back(h);
    }
  return hidden;
}

visualization_msgs::MarkerArrayPtr makeVoxelMarkers(const std::vector<core::OccupiedVoxel>& voxels, int tree_depth,
                                                    double resolution, const HiddenBoxes& hidden,
                                                    const std_msgs::Header& header)
{
  float zmin = 1e9f, zmax = -1e9f;
  for (const core::OccupiedVoxel& v : voxels)
  {
    zmin = std::min(zmin, v.centre.z());
    zmax = std::max(zmax, v.centre.z());
  }
  visualization_msgs::MarkerArrayPtr out = boost::make_shared<visualization_msgs::MarkerArray>();
  const int depth = std::max(tree_depth, 0);
  out->markers.resize(depth + 1);
  for (int d = 0; d <= depth; ++d)
  {
    visualization_msgs::Marker& m = out->markers[d];
    m.header = header;
    m.ns = "occupied_cells";
    m.id = d;
    m.type = visualization_msgs::Marker::CUBE_LIST;
    const double size = resolution * std::pow(2.0, depth - d);
    m.scale.x = m.scale.y = m.scale.z = size;
    m.pose.orientation.w = 1.0;
    m.color.a = 1.0;
  }
  for (const core::OccupiedVoxel& v : voxels)
  {
    bool inside = false;
    for (const HiddenBox& h : hidden)
      inside = inside || ((h.box_from_map * v.centre.cast<double>()).cwiseAbs().array() <= h.half.array()).all();
    if (inside) continue;
    visualization_msgs::Marker& m = out->markers[std::min(std::max(v.depth, 0), depth)];
    geometry_msgs::Point p;
    p.x = v.centre.x();
    p.y = v.centre.y();
    p.z = v.centre.z();
    m.points.push_back(p);
    m.colors.push_back(heightColor(zmax > zmin ? (v.centre.z() - zmin) / (zmax - zmin) : 0.0));
  }
  for (visualization_msgs::Marker& m : out->markers)
    m.action = m.points.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
  return out;
}

sensor_msgs::PointCloud2Ptr makeVoxelCloud(const std::vector<core::OccupiedVoxel>& voxels,
                                           const std_msgs::Header& header)
{
  sensor_msgs::PointCloud2Ptr pc = boost::make_shared<sensor_msgs::PointCloud2>();
  pc->header = header;
  sensor_msgs::PointCloud2Modifier mod(*pc);
  mod.setPointCloud2FieldsByString(1, "xyz");
  mod.resize(voxels.size());
  sensor_msgs::PointCloud2Iterator<float> x(*pc, "x"), y(*pc, "y"), z(*pc, "z");
  for (const core::OccupiedVoxel& v : voxels)
  {
    *x = v.centre.x();
    *y = v.centre.y();
    *z = v.centre.z();
    ++x;
    ++y;
    ++z;
  }
  return pc;
}

visualization_msgs::MarkerPtr makePathMarker(const nav_msgs::Path& path)
{
  visualization_msgs::MarkerPtr m = boost::make_shared<visualization_msgs::Marker>();
  m->header = path.header;
  m->ns = "inspection_path";
  m->type = visualization_msgs::Marker::LINE_STRIP;
  m->pose.orientation.w = 1.0;
  m->scale.x = 0.02;
  m->color.r = 1.0;
  m->color.g = 0.0;
  m->color.b = 1.0;
  m->color.a = 1.0;
  for (const geometry_msgs::PoseStamped& p : path.poses) m->points.push_back(p.pose.position);
  return m;
}

}  // namespace substation_perception
