#include "depth_segmenter_impl.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace substation_perception
{
namespace core
{
InstanceMasks DepthSegmenter::Impl::label(const CloudView& cloud, std::vector<Face>& faces, DepthSegmenterStats& stats)
{
  const DepthGrid& g = finder.grid();
  InstanceMasks out = InstanceMasks::empty(cloud.width, cloud.height);
  // Instances: the groups, with their faces' sizes matched against the catalog.
  struct Instance
  {
    std::vector<MeasuredFace> faces;
    int cells = 0;
    double range = 0.0;
    ClassMatch match;
    bool outline = false;  ///< some face shows enough of its own outline (Face::outline_cells)
    std::uint16_t id = 0;
  };
  std::vector<Instance> instances(faces.size());
  // Faces seen at a grazing angle are slivers whose sides say little: a face with under a sixth of the cells of
  // its instance's largest one is labelled with it but not measured against the catalog.
  std::vector<int> largest(faces.size(), 0);
  for (const Face& f : faces)
    if (f.group >= 0)
      largest[static_cast<std::size_t>(f.group)] =
          std::max(largest[static_cast<std::size_t>(f.group)],
                   static_cast<int>(regions[static_cast<std::size_t>(f.region)].cells.size()));
  for (const Face& f : faces)
  {
    if (f.group < 0) continue;
    const int cells = static_cast<int>(regions[static_cast<std::size_t>(f.region)].cells.size());
    if (6 * cells >= largest[static_cast<std::size_t>(f.group)])
      instances[static_cast<std::size_t>(f.group)].faces.push_back(f.size);
    instances[static_cast<std::size_t>(f.group)].range = regions[static_cast<std::size_t>(f.region)].mean_range;
    instances[static_cast<std::size_t>(f.group)].cells += cells;
    if (f.outline_cells >= config.min_outline_cells) instances[static_cast<std::size_t>(f.group)].outline = true;
  }
  std::vector<int> order;
  for (std::size_t i = 0; i < instances.size(); ++i)
  {
    Instance& inst = instances[i];
    if (inst.faces.empty()) continue;
    inst.match = matchCatalogClass(inst.faces, catalog, config.class_tolerance, config.min_face_coverage);
    if (inst.cells * g.cell_px * g.cell_px < config.min_instance_pixels) continue;
    // An unknown instance must at least look like an object: slivers along edges and patches of curved surfaces
    // are not worth a detection, nor is what matches no class and shows no outline of its own (a strip of wall).
    if (!inst.match.known() &&
        (!config.publish_unknown || !inst.outline || inst.cells * g.cell_px * g.cell_px < config.min_unknown_pixels))
      continue;
    // Cut by the image border, under something nearer or at a concave edge all round, it shows no outline of its
    // own: as often a piece of wall between boxes and the floor as a box, and its sides are lower bounds.
    if (!inst.outline) inst.match = ClassMatch();
    order.push_back(static_cast<int>(i));
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b)
            { return instances[static_cast<std::size_t>(a)].cells > instances[static_cast<std::size_t>(b)].cells; });
  if (order.size() > 65535) order.resize(65535);
  for (std::size_t k = 0; k < order.size(); ++k)
  {
    Instance& inst = instances[static_cast<std::size_t>(order[k])];
    inst.id = static_cast<std::uint16_t>(k + 1);
    Detection2D d;
    d.id = inst.id;
    d.class_name = inst.match.class_name;
    d.score = inst.match.score;
    out.detections.push_back(d);
    if (!inst.match.known()) ++stats.unknown;
  }
  stats.instances = static_cast<int>(out.detections.size());

  // Cell -> id, then each pixel takes its cell's id where its own depth is on that cell's surface.
  std::vector<std::uint16_t> cell_id(static_cast<std::size_t>(g.size()), 0);
  for (const Face& f : faces)
  {
    if (f.group < 0) continue;
    const std::uint16_t id = instances[static_cast<std::size_t>(f.group)].id;
    if (id == 0) continue;
    for (int cell : regions[static_cast<std::size_t>(f.region)].cells) cell_id[static_cast<std::size_t>(cell)] = id;
  }
  const int c = g.cell_px;
  for (int cell = 0; cell < g.size(); ++cell)
  {
    const std::uint16_t id = cell_id[static_cast<std::size_t>(cell)];
    if (id == 0) continue;
    const int u0 = (cell % g.width) * c, v0 = (cell / g.width) * c;
    const float zc = g.points[static_cast<std::size_t>(cell)].z();
    const float jump = static_cast<float>(config.depth_jump_rel) * zc;
    for (int v = v0; v < v0 + c; ++v)
    {
      const std::uint8_t* p = cloud.data + static_cast<std::size_t>(v) * cloud.row_step +
                              static_cast<std::size_t>(u0) * cloud.point_step + cloud.z_offset;
      std::uint16_t* labels = out.labels.data() + static_cast<std::size_t>(v) * cloud.width + u0;
      for (int u = 0; u < c; ++u, p += cloud.point_step)
      {
        float z;
        if (cloud.isDepthImage())
          z = cloud.depthFromBytes(p);
        else
          std::memcpy(&z, p, sizeof(float));
        if (z > 0.0f && std::abs(z - zc) < jump) labels[u] = id;
      }
    }
  }
  growIntoRims(cloud, out);
  updateRois(out);
  return out;
}

void DepthSegmenter::Impl::growIntoRims(const CloudView& cloud, InstanceMasks& out)
{
  // The grid's outermost cells stop up to a cell short of an object's outline: labels grow into unlabelled
  // neighbours on the same surface (depth-continuous), one pixel a pass, working only along the labels' edges.
  const int w = cloud.width, h = cloud.height;
  const auto depthAt = [&](int i)
  {
    const std::uint8_t* p = cloud.data + static_cast<std::size_t>(i / w) * cloud.row_step +
                            static_cast<std::size_t>(i % w) * cloud.point_step;
    float z;
    if (cloud.isDepthImage())
      z = cloud.depthFromBytes(p);
    else
      std::memcpy(&z, p + cloud.z_offset, sizeof(float));
    return z > 0.0f ? z : std::numeric_limits<float>::quiet_NaN();
  };
  const float jump = static_cast<float>(config.depth_jump_rel);
  frontier.clear();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
    {
      const int i = v * w + u;
      if (out.labels[static_cast<std::size_t>(i)] == 0) continue;
      if ((u > 0 && out.labels[static_cast<std::size_t>(i - 1)] == 0) ||
          (u + 1 < w && out.labels[static_cast<std::size_t>(i + 1)] == 0) ||
          (v > 0 && out.labels[static_cast<std::size_t>(i - w)] == 0) ||
          (v + 1 < h && out.labels[static_cast<std::size_t>(i + w)] == 0))
        frontier.push_back(i);
    }
  for (int pass = 0; pass < config.rim_growth_px && !frontier.empty(); ++pass)
  {
    next_frontier.clear();
    for (const int i : frontier)
    {
      const int u = i % w, v = i / w;
      const std::uint16_t id = out.labels[static_cast<std::size_t>(i)];
      const float zi = depthAt(i);
      for (const int n : {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1, v + 1 < h ? i + w : -1})
      {
        if (n < 0 || out.labels[static_cast<std::size_t>(n)] != 0) continue;
        const float zn = depthAt(n);
        if (!(std::abs(zn - zi) < jump * zn)) continue;
        out.labels[static_cast<std::size_t>(n)] = id;  // first come: the nearer of two growing labels
        next_frontier.push_back(n);
      }
    }
    frontier.swap(next_frontier);
  }
}

}  // namespace core
}  // namespace substation_perception
