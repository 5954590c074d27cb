#include "depth_segmenter_impl.h"

#include "substation_perception/common/config_error.h"

#include <chrono>
#include <cmath>

namespace substation_perception
{
namespace core
{
std::string DepthSegmenterConfig::validate() const
{
  if (cell_px < 1 || cell_px > 4) return "cell_px must be in [1, 4]";
  if (normal_radius_cells[0] < 1 || normal_radius_cells[1] < normal_radius_cells[0] ||
      normal_radius_cells[2] < normal_radius_cells[1] || normal_radius_cells[2] > 16)
    return "normal_radius_cells must be increasing, in [1, 16]";
  if (!(normal_radius_ranges_m[0] > 0.0 && normal_radius_ranges_m[1] > normal_radius_ranges_m[0]))
    return "normal_radius_ranges_m must be increasing and > 0";
  if (!(depth_jump_rel > 0.0 && depth_jump_rel < 1.0)) return "depth_jump_rel must be in (0, 1)";
  if (!(max_normal_angle_deg > 0.0 && max_normal_angle_deg < 45.0)) return "max_normal_angle_deg must be in (0, 45)";
  if (!(plane_distance_m > 0.0) || plane_distance_per_m2 < 0.0) return "plane distances must be > 0 and >= 0";
  if (min_face_cells < 4) return "min_face_cells must be >= 4";
  if (!(max_range_m > 0.0)) return "max_range_m must be > 0";
  if (!(max_rms_ratio > 0.0)) return "max_rms_ratio must be > 0";
  if (!(background_margin >= 1.0)) return "background_margin must be >= 1";
  if (!(orthogonal_tolerance_deg > 0.0 && orthogonal_tolerance_deg < 45.0))
    return "orthogonal_tolerance_deg must be in (0, 45)";
  if (!(class_tolerance > 0.0 && class_tolerance < 1.0)) return "class_tolerance must be in (0, 1)";
  if (!(min_face_coverage >= 0.0 && min_face_coverage <= 1.0)) return "min_face_coverage must be in [0, 1]";
  if (!(side_slack_cells >= 0.0)) return "side_slack_cells must be >= 0";
  if (!(outline_noise_sigmas >= 0.0)) return "outline_noise_sigmas must be >= 0";
  if (!(colour_edge_grey > 0.0) || !(colour_edge_fill > 0.0 && colour_edge_fill <= 1.0))
    return "colour_edge_grey must be > 0 and colour_edge_fill in (0, 1]";
  if (min_outline_cells < 0) return "min_outline_cells must be >= 0";
  if (min_instance_pixels < 1 || min_unknown_pixels < 1)
    return "min_instance_pixels and min_unknown_pixels must be >= 1";
  return std::string();
}

DepthSegmenter::DepthSegmenter(const DepthSegmenterConfig& config, const Catalog& catalog)
{
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("depth_segmenter", problem);
  if (catalog.empty()) throw ConfigError("catalog", "is empty: the depth segmenter names instances by catalog class");
  impl_.reset(new Impl(config, catalog));
}

DepthSegmenter::~DepthSegmenter() = default;

const DepthSegmenterConfig& DepthSegmenter::config() const
{
  return impl_->config;
}

InstanceMasks DepthSegmenter::segment(const CloudView& cloud, DepthSegmenterStats* stats_out, const Eigen::Vector3d& up,
                                      const CloudColour& colour)
{
  const auto start = std::chrono::steady_clock::now();
  DepthSegmenterStats stats;
  Impl& m = *impl_;
  if (!cloud.validate().empty() || cloud.width < 2 * m.config.cell_px || cloud.height < 2 * m.config.cell_px ||
      !m.finder.buildGrid(cloud, colour))
  {
    if (stats_out) *stats_out = stats;
    return InstanceMasks::empty(cloud.width, cloud.height);
  }
  stats.valid_cells = m.finder.grid().valid_cells;
  m.up = up.squaredNorm() > 0.0 ? Eigen::Vector3d(up.normalized()) : Eigen::Vector3d::Zero();
  const auto since = [&start]()
  { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(); };
  stats.grid_ms = since();
  m.finder.growRegions(m.regions, m.region_of);
  m.finder.extendToPlanes(m.regions, m.region_of, m.config.normal_radius_cells[2] + 2);
  m.absorbSeams(stats);
  stats.regions_ms = since() - stats.grid_ms;
  stats.regions = static_cast<int>(m.regions.size());

  std::vector<Face> faces, background;
  const std::size_t grown = m.regions.size();
  for (std::size_t r = 0; r < m.regions.size(); ++r)
  {
    PlanarRegion& region = m.regions[r];
    if (region.cells.empty()) continue;  // a seam, given back to its neighbours
    if (region.curved)
    {
      ++stats.curved;
      continue;
    }
    if (r < grown) m.finder.fitPlane(region);
    if (region.mean_range > m.config.max_range_m)
    {
      ++stats.too_far;
      continue;
    }
    if (region.rms > m.config.max_rms_ratio * m.finder.planeTolerance(region.mean_range))
    {
      ++stats.curved;
      continue;
    }
    Face f = m.measure(static_cast<int>(r));
    // A plane that is no catalog face may be a row of flush panels: cut along colour seams, else catalog widths.
    // The first panel keeps index r and is measured again; the others were appended and come later.
    if (r < grown && !matchCatalogClass({f.size}, m.catalog, m.config.class_tolerance).known())
    {
      const bool by_colour = m.splitByColour(f);
      const bool by_width = !by_colour && m.splitRow(f);
      stats.colour_splits += by_colour ? 1 : 0;
      stats.rows_split += by_width ? 1 : 0;
      if (by_colour || by_width) f = m.measure(static_cast<int>(r));
    }
    (f.background ? background : faces).push_back(f);
  }

  // Pieces of a background plane (the floor between boxes, a wall behind a post) are background too.
  std::vector<Face> kept;
  for (const Face& f : faces)
  {
    const PlanarRegion& a = m.regions[static_cast<std::size_t>(f.region)];
    bool on_background = false;
    for (const Face& b : background)
    {
      const PlanarRegion& p = m.regions[static_cast<std::size_t>(b.region)];
      if (b.area() < 3.0 * m.max_face_area) continue;  // only planes far larger than any box, never a row of panels
      if (std::abs(a.normal.dot(p.normal)) > std::cos(5.0 * M_PI / 180.0) &&
          std::abs(p.normal.dot(a.centroid - p.centroid)) < m.finder.planeTolerance(a.mean_range) + 0.02)
        on_background = true;
    }
    if (!on_background) kept.push_back(f);
  }
  stats.background_planes = static_cast<int>(background.size() + faces.size() - kept.size());
  stats.faces = static_cast<int>(kept.size());
  m.groupFaces(kept);
  if (m.up.squaredNorm() > 0.0) stats.floor = m.dropFloor(kept, m.up);
  stats.faces_ms = since() - stats.grid_ms - stats.regions_ms;
  InstanceMasks out = m.label(cloud, kept, stats);
  stats.ms = since();
  stats.labels_ms = stats.ms - stats.grid_ms - stats.regions_ms - stats.faces_ms;
  if (stats_out) *stats_out = stats;
  return out;
}

}  // namespace core
}  // namespace substation_perception
