#include "planar_regions.h"

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace substation_perception
{
namespace core
{
namespace
{
inline float readFloat(const std::uint8_t* p)
{
  float f;
  std::memcpy(&f, p, sizeof(float));
  return f;
}
}  // namespace

bool PlanarRegionFinder::buildGrid(const CloudView& cloud, const CloudColour& colour)
{
  const int c = config_.cell_px;
  DepthGrid& g = grid_;
  g.cell_px = c;
  g.width = cloud.width / c;
  g.height = cloud.height / c;
  g.points.assign(static_cast<std::size_t>(g.size()), Eigen::Vector3f::Zero());
  g.valid.assign(static_cast<std::size_t>(g.size()), 0);
  g.valid_cells = 0;
  if (colour.data != nullptr) grey_.assign(static_cast<std::size_t>(g.size()), 0.0f);
  const float jump = static_cast<float>(config_.depth_jump_rel);
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
    {
      // The block's points on its nearest surface: a block that straddles a depth edge takes the near side, so a
      // gap of one or two pixels between two panels still separates them.
      float bx[16], by[16], bz[16];
      int n = 0;
      float z_min = 1e30f;
      if (colour.data != nullptr)  // the block's mean grey, read in the same pass
      {
        float grey = 0.0f;
        for (int v = j * c; v < j * c + c; ++v)
        {
          const std::uint8_t* q = colour.data + static_cast<std::size_t>(v) * colour.row_step +
                                  static_cast<std::size_t>(i * c) * colour.pixel_step;
          for (int u = 0; u < c; ++u, q += colour.pixel_step) grey += colour.greyAt(q);
        }
        grey_[static_cast<std::size_t>(j * g.width + i)] = grey / static_cast<float>(c * c);
      }
      for (int v = j * c; v < j * c + c; ++v)
      {
        const std::uint8_t* p = cloud.data + static_cast<std::size_t>(v) * cloud.row_step +
                                static_cast<std::size_t>(i * c) * cloud.point_step;
        for (int u = 0; u < c; ++u, p += cloud.point_step)
        {
          const bool depth_image = cloud.isDepthImage();
          const float z = depth_image ? cloud.depthFromBytes(p) : readFloat(p + cloud.z_offset);
          if (!(z > 0.0f) || !(z < 1e6f)) continue;  // NaN, inf, and the 0,0,0 of drivers that mark no return so
          const Eigen::Vector3f q = depth_image ? cloud.unproject(i * c + u, v, z) : Eigen::Vector3f::Zero();
          const float x = depth_image ? q.x() : readFloat(p + cloud.x_offset);
          const float y = depth_image ? q.y() : readFloat(p + cloud.y_offset);
          if (!(std::abs(x) < 1e6f) || !(std::abs(y) < 1e6f)) continue;
          bx[n] = x;
          by[n] = y;
          bz[n] = z;
          ++n;
          z_min = std::min(z_min, z);
        }
      }
      if (n == 0) continue;
      float sx = 0.0f, sy = 0.0f, sz = 0.0f;
      int m = 0;
      const float limit = z_min * (1.0f + jump);
      for (int k = 0; k < n; ++k)
        if (bz[k] < limit)
        {
          sx += bx[k];
          sy += by[k];
          sz += bz[k];
          ++m;
        }
      const Eigen::Vector3f sum(sx, sy, sz);
      const int idx = j * g.width + i;
      g.points[static_cast<std::size_t>(idx)] = sum / static_cast<float>(m);
      g.valid[static_cast<std::size_t>(idx)] = 1;
      ++g.valid_cells;
    }
  if (g.valid_cells == 0) return false;

  // Focal length from the data: along a row, x/z steps by cell_px / f from one cell to the next.
  focal_samples_.clear();
  for (int j = g.height / 4; j < g.height && focal_samples_.size() < 400; j += std::max(1, g.height / 8))
    for (int i = 0; i + 1 < g.width && focal_samples_.size() < 400; i += 3)
    {
      const int a = j * g.width + i;
      if (!g.valid[static_cast<std::size_t>(a)] || !g.valid[static_cast<std::size_t>(a + 1)] ||
          !depthContinuous(a, a + 1))
        continue;
      const Eigen::Vector3f& p = g.points[static_cast<std::size_t>(a)];
      const Eigen::Vector3f& q = g.points[static_cast<std::size_t>(a + 1)];
      const double step = q.x() / q.z() - p.x() / p.z();
      if (step > 1e-6) focal_samples_.push_back(c / step);
    }
  g.focal_px = 0.0;
  if (!focal_samples_.empty())
  {
    std::nth_element(focal_samples_.begin(), focal_samples_.begin() + static_cast<long>(focal_samples_.size() / 2),
                     focal_samples_.end());
    g.focal_px = focal_samples_[focal_samples_.size() / 2];
  }
  computeNormals();
  computeColourEdges(colour.data != nullptr);
  return true;
}

void PlanarRegionFinder::computeColourEdges(bool has_colour)
{
  DepthGrid& g = grid_;
  g.colour_edge.clear();
  if (!has_colour) return;
  // An edge where a cell's grey (the mean of its block, from buildGrid) differs across it by the threshold.
  const float threshold = static_cast<float>(config_.colour_edge_grey);
  g.colour_edge.assign(static_cast<std::size_t>(g.size()), 0);
  for (int j = 1; j + 1 < g.height; ++j)
    for (int i = 1; i + 1 < g.width; ++i)
    {
      const int a = j * g.width + i;
      const float du = std::abs(grey_[static_cast<std::size_t>(a + 1)] - grey_[static_cast<std::size_t>(a - 1)]);
      const float dv =
          std::abs(grey_[static_cast<std::size_t>(a + g.width)] - grey_[static_cast<std::size_t>(a - g.width)]);
      if (std::max(du, dv) >= threshold) g.colour_edge[static_cast<std::size_t>(a)] = 1;
    }
}

void PlanarRegionFinder::computeNormals()
{
  DepthGrid& g = grid_;
  du_.create(g.height, g.width, CV_32FC4);
  dv_.create(g.height, g.width, CV_32FC4);
  du_.setTo(cv::Scalar::all(0));
  dv_.setTo(cv::Scalar::all(0));
  // Gradients only between depth-continuous neighbours, so a window never averages across an object's outline.
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
    {
      const int a = j * g.width + i;
      if (!g.valid[static_cast<std::size_t>(a)]) continue;
      const Eigen::Vector3f& p = g.points[static_cast<std::size_t>(a)];
      if (i + 1 < g.width && g.valid[static_cast<std::size_t>(a + 1)] && depthContinuous(a, a + 1))
      {
        const Eigen::Vector3f d = g.points[static_cast<std::size_t>(a + 1)] - p;
        du_.at<cv::Vec4f>(j, i) = cv::Vec4f(d.x(), d.y(), d.z(), 1.0f);
      }
      if (j + 1 < g.height && g.valid[static_cast<std::size_t>(a + g.width)] && depthContinuous(a, a + g.width))
      {
        const Eigen::Vector3f d = g.points[static_cast<std::size_t>(a + g.width)] - p;
        dv_.at<cv::Vec4f>(j, i) = cv::Vec4f(d.x(), d.y(), d.z(), 1.0f);
      }
    }
  const int* radius = config_.normal_radius_cells;
  for (int k = 0; k < 3; ++k)
  {
    const cv::Size window(2 * radius[k] + 1, 2 * radius[k] + 1);
    cv::boxFilter(du_, sum_du_[k], -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    cv::boxFilter(dv_, sum_dv_[k], -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  }
  g.normals.assign(static_cast<std::size_t>(g.size()), Eigen::Vector3f::Zero());
  for (int j = 0; j < g.height; ++j)
    for (int i = 0; i < g.width; ++i)
    {
      const int a = j * g.width + i;
      if (!g.valid[static_cast<std::size_t>(a)]) continue;
      const Eigen::Vector3f& p = g.points[static_cast<std::size_t>(a)];
      const int k = p.z() > config_.normal_radius_ranges_m[1] ? 2 : p.z() > config_.normal_radius_ranges_m[0] ? 1 : 0;
      const float min_weight = 0.4f * static_cast<float>((2 * radius[k] + 1) * (2 * radius[k] + 1));
      const cv::Vec4f su = sum_du_[k].at<cv::Vec4f>(j, i), sv = sum_dv_[k].at<cv::Vec4f>(j, i);
      if (su[3] < min_weight || sv[3] < min_weight) continue;
      Eigen::Vector3f n = Eigen::Vector3f(su[0], su[1], su[2]).cross(Eigen::Vector3f(sv[0], sv[1], sv[2]));
      const float len = n.norm();
      if (!(len > 0.0f)) continue;
      n /= len;
      if (n.dot(p) > 0.0f) n = -n;
      g.normals[static_cast<std::size_t>(a)] = n;
    }
}

void PlanarRegionFinder::growRegions(std::vector<PlanarRegion>& regions, std::vector<int>& region_of)
{
  const DepthGrid& g = grid_;
  regions.clear();
  region_of.assign(static_cast<std::size_t>(g.size()), -1);
  std::vector<int>& visited_by = visited_by_;
  visited_by.assign(static_cast<std::size_t>(g.size()), -1);
  const float cos_max = static_cast<float>(std::cos(config_.max_normal_angle_deg * M_PI / 180.0));
  const int offsets[4] = {1, -1, g.width, -g.width};
  int attempt = 0;
  for (int seed = 0; seed < g.size(); ++seed)
  {
    if (!g.hasNormal(seed) || visited_by[static_cast<std::size_t>(seed)] >= 0 ||
        region_of[static_cast<std::size_t>(seed)] >= 0)
      continue;
    // Seeds only where the surface is smooth (not on the blurred rim between two faces).
    const int su = seed % g.width;
    if (su + 1 >= g.width || seed + g.width >= g.size() || !g.hasNormal(seed + 1) || !g.hasNormal(seed + g.width) ||
        g.normals[static_cast<std::size_t>(seed)].dot(g.normals[static_cast<std::size_t>(seed + 1)]) < cos_max ||
        g.normals[static_cast<std::size_t>(seed)].dot(g.normals[static_cast<std::size_t>(seed + g.width)]) < cos_max)
      continue;
    // Grow against the region's running mean normal and plane, not the last cell's, so a region cannot creep
    // around a curved surface or a rounded edge.
    ++attempt;
    queue_.clear();
    queue_.push_back(seed);
    visited_by[static_cast<std::size_t>(seed)] = attempt;
    Eigen::Vector3f normal_sum = g.normals[static_cast<std::size_t>(seed)];
    Eigen::Vector3f point_sum = g.points[static_cast<std::size_t>(seed)];
    for (std::size_t head = 0; head < queue_.size(); ++head)
    {
      const int a = queue_[head];
      const int au = a % g.width;
      const Eigen::Vector3f mean_normal = normal_sum.normalized();
      const Eigen::Vector3f centroid = point_sum / static_cast<float>(queue_.size());
      for (int k = 0; k < 4; ++k)
      {
        const int b = a + offsets[k];
        if (b < 0 || b >= g.size() || (k == 0 && au + 1 >= g.width) || (k == 1 && au == 0)) continue;
        if (visited_by[static_cast<std::size_t>(b)] == attempt || region_of[static_cast<std::size_t>(b)] >= 0 ||
            !g.hasNormal(b) || !depthContinuous(a, b))
          continue;
        const Eigen::Vector3f& nb = g.normals[static_cast<std::size_t>(b)];
        const Eigen::Vector3f& pb = g.points[static_cast<std::size_t>(b)];
        if (nb.dot(mean_normal) < cos_max || nb.dot(g.normals[static_cast<std::size_t>(a)]) < cos_max) continue;
        const double tol = planeTolerance(pb.z());
        if (std::abs(mean_normal.dot(pb - g.points[static_cast<std::size_t>(a)])) > tol) continue;
        if (queue_.size() > 30 && std::abs(mean_normal.dot(pb - centroid)) > 2.0 * tol) continue;
        visited_by[static_cast<std::size_t>(b)] = attempt;
        queue_.push_back(b);
        normal_sum += nb;
        point_sum += pb;
      }
    }
    if (static_cast<int>(queue_.size()) < config_.min_face_cells) continue;
    PlanarRegion r;
    r.cells = queue_;
    for (int cell : r.cells) region_of[static_cast<std::size_t>(cell)] = static_cast<int>(regions.size());
    fitPlane(r);
    regions.push_back(std::move(r));
  }
}

void PlanarRegionFinder::extendToPlanes(std::vector<PlanarRegion>& regions, std::vector<int>& region_of, int steps)
{
  const DepthGrid& g = grid_;
  const int offsets[4] = {1, -1, g.width, -g.width};
  // Start from the rims: region cells with a valid neighbour that no region has.
  std::vector<int>& frontier = frontier_;
  std::vector<int>& next = next_frontier_;
  frontier.clear();
  for (std::size_t r = 0; r < regions.size(); ++r)
    for (int cell : regions[r].cells)
    {
      const int u = cell % g.width;
      for (int k = 0; k < 4; ++k)
      {
        const int b = cell + offsets[k];
        if (b < 0 || b >= g.size() || (k == 0 && u + 1 >= g.width) || (k == 1 && u == 0)) continue;
        if (g.valid[static_cast<std::size_t>(b)] && region_of[static_cast<std::size_t>(b)] < 0)
        {
          frontier.push_back(cell);
          break;
        }
      }
    }
  for (int step = 0; step < steps && !frontier.empty(); ++step)
  {
    next.clear();
    for (int a : frontier)
    {
      const int ra = region_of[static_cast<std::size_t>(a)];
      const PlanarRegion& region = regions[static_cast<std::size_t>(ra)];
      const int au = a % g.width;
      for (int k = 0; k < 4; ++k)
      {
        const int b = a + offsets[k];
        if (b < 0 || b >= g.size() || (k == 0 && au + 1 >= g.width) || (k == 1 && au == 0)) continue;
        if (!g.valid[static_cast<std::size_t>(b)] || region_of[static_cast<std::size_t>(b)] >= 0 ||
            !depthContinuous(a, b))
          continue;
        const Eigen::Vector3d pb = g.points[static_cast<std::size_t>(b)].cast<double>();
        if (std::abs(region.normal.dot(pb - region.centroid)) > planeTolerance(pb.z())) continue;
        // Past a box's edge the neighbouring face stays within the tolerance of this plane for a few cells; its
        // normals (blurred, but nearer its own) keep those cells for it (else small side faces measure short).
        if (g.hasNormal(b) && g.normals[static_cast<std::size_t>(b)].cast<double>().dot(region.normal) < 0.7071)
          continue;
        region_of[static_cast<std::size_t>(b)] = ra;
        regions[static_cast<std::size_t>(ra)].cells.push_back(b);
        next.push_back(b);
      }
    }
    frontier.swap(next);
  }
}

void PlanarRegionFinder::fitPlane(PlanarRegion& r) const
{
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int cell : r.cells) sum += grid_.points[static_cast<std::size_t>(cell)].cast<double>();
  r.centroid = sum / static_cast<double>(r.cells.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int cell : r.cells)
  {
    const Eigen::Vector3d d = grid_.points[static_cast<std::size_t>(cell)].cast<double>() - r.centroid;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(r.cells.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  r.normal = eig.eigenvectors().col(0);
  if (r.normal.dot(r.centroid) > 0.0) r.normal = -r.normal;
  r.axis_long = eig.eigenvectors().col(2);
  r.axis_short = r.normal.cross(r.axis_long);
  r.rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  r.mean_range = r.centroid.z();
}

}  // namespace core
}  // namespace substation_perception
