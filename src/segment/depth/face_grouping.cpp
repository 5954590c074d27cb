#include "depth_segmenter_impl.h"

#include <cmath>
#include <map>
#include <numeric>

namespace substation_perception
{
namespace core
{
std::vector<int> DepthSegmenter::Impl::countTouching(const std::vector<int>& node_of_region, std::size_t n) const
{
  // Cell pairs that join two nodes (depth-continuous 4-neighbours in different regions), per pair of nodes.
  const DepthGrid& g = finder.grid();
  std::vector<int> touching(n * n, 0);
  for (int v = 0; v < g.height; ++v)
    for (int u = 0; u < g.width; ++u)
    {
      const int a = v * g.width + u;
      const int ra = region_of[static_cast<std::size_t>(a)];
      if (ra < 0) continue;
      const int na = node_of_region[static_cast<std::size_t>(ra)];
      if (na < 0) continue;
      for (int b : {u + 1 < g.width ? a + 1 : -1, v + 1 < g.height ? a + g.width : -1})
      {
        if (b < 0) continue;
        const int rb = region_of[static_cast<std::size_t>(b)];
        if (rb < 0 || rb == ra) continue;
        const int nb = node_of_region[static_cast<std::size_t>(rb)];
        if (nb < 0 || nb == na || !finder.depthContinuous(a, b)) continue;
        ++touching[static_cast<std::size_t>(na) * n + static_cast<std::size_t>(nb)];
        ++touching[static_cast<std::size_t>(nb) * n + static_cast<std::size_t>(na)];
      }
    }
  return touching;
}

void DepthSegmenter::Impl::absorbSeams(DepthSegmenterStats& stats)
{
  // Faces of a box meet at right angles, panels of a row at none. A region meeting a much larger one at an angle
  // in between is the seam the normal window blurred along their edge: its cells go back to the planes around
  // it. Two of a size that meet so are facets of a curved surface (a tank, a pipe): neither is a face.
  const std::size_t n = regions.size();
  std::vector<int> node(n);
  std::iota(node.begin(), node.end(), 0);
  const std::vector<int> touching = countTouching(node, n);
  const double orthogonal_cos = std::sin(config.orthogonal_tolerance_deg * M_PI / 180.0);
  const double parallel_cos = std::cos(config.max_normal_angle_deg * M_PI / 180.0);
  std::vector<char> seam(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
    {
      if (touching[i * n + j] < 3) continue;
      const double c = std::abs(regions[i].normal.dot(regions[j].normal));
      if (c <= orthogonal_cos || c >= parallel_cos) continue;
      const std::size_t ni = regions[i].cells.size(), nj = regions[j].cells.size();
      if (10 * std::min(ni, nj) >= 3 * std::max(ni, nj))
        regions[i].curved = regions[j].curved = true;
      else
        seam[ni < nj ? i : j] = 1;
    }
  const int seams_before = stats.seams;
  for (std::size_t r = 0; r < n; ++r)
  {
    if (!seam[r]) continue;
    for (int cell : regions[r].cells) region_of[static_cast<std::size_t>(cell)] = -1;
    regions[r].cells.clear();
    ++stats.seams;
  }
  if (stats.seams > seams_before) finder.extendToPlanes(regions, region_of, config.normal_radius_cells[2] + 2);
}

void DepthSegmenter::Impl::groupFaces(std::vector<Face>& faces)
{
  const std::size_t n = faces.size();
  std::vector<int> face_of_region(regions.size(), -1);
  for (std::size_t f = 0; f < n; ++f) face_of_region[static_cast<std::size_t>(faces[f].region)] = static_cast<int>(f);
  const std::vector<int> touching = countTouching(face_of_region, n);
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const double max_cos = std::sin(config.orthogonal_tolerance_deg * M_PI / 180.0);
  // Candidate joins, the longest shared edge first; a join is made only when every face of the one group is at
  // right angles to every face of the other (a box shows at most three faces, mutually orthogonal), so two
  // panels of a row are never joined through the floor's edge or a seam.
  struct Join
  {
    std::size_t i, j;
    int touching;
  };
  std::vector<Join> joins;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
    {
      if (touching[i * n + j] < 3) continue;
      const PlanarRegion& a = regions[static_cast<std::size_t>(faces[i].region)];
      const PlanarRegion& b = regions[static_cast<std::size_t>(faces[j].region)];
      if (std::abs(a.normal.dot(b.normal)) > max_cos) continue;
      // Convex: each face's centre lies behind the other's plane (a box seen from outside; a box standing on
      // the floor makes a concave edge with it).
      const double tol = finder.planeTolerance(std::max(a.mean_range, b.mean_range));
      if (a.normal.dot(b.centroid - a.centroid) > tol || b.normal.dot(a.centroid - b.centroid) > tol) continue;
      joins.push_back(Join{i, j, touching[i * n + j]});
    }
  std::sort(joins.begin(), joins.end(), [](const Join& x, const Join& y) { return x.touching > y.touching; });
  for (const Join& join : joins)
  {
    const int gi = findRoot(parent, static_cast<int>(join.i)), gj = findRoot(parent, static_cast<int>(join.j));
    if (gi == gj) continue;
    bool orthogonal = true;
    for (std::size_t p = 0; p < n && orthogonal; ++p)
      for (std::size_t q = 0; q < n && orthogonal; ++q)
        if (findRoot(parent, static_cast<int>(p)) == gi && findRoot(parent, static_cast<int>(q)) == gj)
          orthogonal = std::abs(regions[static_cast<std::size_t>(faces[p].region)].normal.dot(
                           regions[static_cast<std::size_t>(faces[q].region)].normal)) <= max_cos;
    if (orthogonal) parent[static_cast<std::size_t>(gi)] = gj;
  }
  for (std::size_t f = 0; f < n; ++f) faces[f].group = findRoot(parent, static_cast<int>(f));
}

int DepthSegmenter::Impl::dropFloor(std::vector<Face>& faces, const Eigen::Vector3d& up)
{
  const double cos_horizontal = std::cos(config.horizontal_tolerance_deg * M_PI / 180.0);
  std::map<int, int> group_size;
  for (const Face& f : faces)
    if (f.group >= 0) ++group_size[f.group];
  int dropped = 0;
  for (Face& f : faces)
  {
    if (f.group < 0 || group_size[f.group] > 1) continue;
    if (std::abs(regions[static_cast<std::size_t>(f.region)].normal.dot(up)) < cos_horizontal) continue;
    f.group = -1;
    ++dropped;
  }
  return dropped;
}

}  // namespace core
}  // namespace substation_perception
