/// \file
/// \brief castPixelRays: one ray per pixel centre, nearest hit kept in a depth buffer.
///
/// Testing every pixel against every solid would cost 300k x N intersections. Instead each solid's
/// bounding box is projected to a pixel rectangle (clipped at a near plane) and only rays inside it are
/// considered:
///  - a box is convex, so a ray enters it through one of its (at most three) faces that look at the
///    camera. For one face and one image row, "the ray through (u, v) hits the face" is a set of linear
///    inequalities in u, so the exact run of pixels is solved per row and each of its pixels costs one
///    division (depth = distance of the face plane / ray component). Same answer as a slab test per pixel.
///  - a cylinder is tested per pixel (side quadratic and caps), skipping pixels already nearer.
///  - the floor is the plane z_map = floor_height, intersected analytically per pixel.
#include "visibility.h"

#include "raycast.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace visibility
{
namespace
{
constexpr double kNearPlane = 0.01;  // solid parts nearer than 1 cm to the camera plane are not drawn
constexpr double kSpanSlack = 1e-7;  // pixels; pixel centres exactly on a face edge belong to the face

/// A solid as seen in this frame: its camera-frame geometry and the pixel rectangle it can cover.
struct SolidInFrame
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  int index = 0;
  Eigen::Vector3d origin;  // camera centre in the object frame
  Eigen::Vector3d half;    // half extents of the bounding box in the object frame
  // The object-frame ray through pixel (u, v), scaled to unit depth, is d0 + u * du + v * dv.
  Eigen::Vector3d d0, du, dv;
  double z_min = 0.0;                    // nearest depth any point of the bounding box can have
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;  // inclusive pixel rectangle
};

/// Pixel rectangle covering the projection of the box |p| <= half (pose T_cam_obj), clipped to the near plane.
void projectBounds(const Eigen::Isometry3d& T_cam_obj, const CameraIntrinsics& K, SolidInFrame* f)
{
  Eigen::Vector3d corners[8];
  double z_min = std::numeric_limits<double>::infinity();
  double z_max = -z_min;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3d local((c & 1) ? f->half.x() : -f->half.x(), (c & 2) ? f->half.y() : -f->half.y(),
                                (c & 4) ? f->half.z() : -f->half.z());
    corners[c] = T_cam_obj * local;
    z_min = std::min(z_min, corners[c].z());
    z_max = std::max(z_max, corners[c].z());
  }
  if (z_max < kNearPlane) return;  // wholly behind the camera: the rectangle stays empty
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo, v_lo = u_lo, v_hi = -u_lo;
  auto add = [&](const Eigen::Vector3d& p)
  {
    const Eigen::Vector2d px = K.project(p);
    u_lo = std::min(u_lo, px.x());
    u_hi = std::max(u_hi, px.x());
    v_lo = std::min(v_lo, px.y());
    v_hi = std::max(v_hi, px.y());
  };
  for (int c = 0; c < 8; ++c)
  {
    if (corners[c].z() >= kNearPlane) add(corners[c]);
    // Edges join corners that differ in one bit; where an edge crosses the near plane, add the crossing.
    for (int bit = 1; bit < 8; bit <<= 1)
    {
      const int other = c ^ bit;
      if (other < c) continue;
      const double za = corners[c].z(), zb = corners[other].z();
      if ((za < kNearPlane) != (zb < kNearPlane))
        add(corners[c] + (kNearPlane - za) / (zb - za) * (corners[other] - corners[c]));
    }
  }
  // Pixel centres sit at integer coordinates; one pixel of margin absorbs rounding.
  f->u0 = std::max(0, static_cast<int>(std::floor(std::max(u_lo, -1e6))) - 1);
  f->u1 = std::min(K.width - 1, static_cast<int>(std::ceil(std::min(u_hi, 1e6))) + 1);
  f->v0 = std::max(0, static_cast<int>(std::floor(std::max(v_lo, -1e6))) - 1);
  f->v1 = std::min(K.height - 1, static_cast<int>(std::ceil(std::min(v_hi, 1e6))) + 1);
  f->z_min = std::max(z_min, 0.0);
}

/// Narrows [lo, hi] to the u where alpha + beta * u <= 0.
inline void clip(double alpha, double beta, double* lo, double* hi)
{
  if (beta > 0.0)
    *hi = std::min(*hi, -alpha / beta);
  else if (beta < 0.0)
    *lo = std::max(*lo, -alpha / beta);
  else if (alpha > 0.0)
    *hi = -std::numeric_limits<double>::infinity();
}

void drawBox(const SolidInFrame& f, int width, const HitBuffers& out)
{
  // Locals, not out.*: the byte stores to faces may alias anything and would force reloads per pixel.
  float* const depth = out.depth;
  std::int32_t* const object = out.object;
  std::uint8_t* const faces = out.face;
  const std::int32_t index = f.index;
  const Eigen::Vector3d& o = f.origin;
  const Eigen::Vector3d& h = f.half;
  for (int a = 0; a < 3; ++a)
  {
    if (std::abs(o[a]) <= h[a]) continue;  // the camera is between these two faces: neither looks at it
    // Face x_a = H on the camera's side. With s = sign(H - o_a), the ray d hits the plane at depth
    // t = |H - o_a| / D, D = s * d_a > 0, and lies on the face where |o_b * D + dist * d_b| <= h_b * D.
    const double H = o[a] > 0.0 ? h[a] : -h[a];
    const double s = o[a] > 0.0 ? -1.0 : 1.0;
    const double dist = std::abs(H - o[a]);
    const int b = (a + 1) % 3;
    const int c = (a + 2) % 3;
    const std::uint8_t face = static_cast<std::uint8_t>(2 * a + (H > 0.0 ? 1 : 0));
    const double D_u = s * f.du[a];
    for (int v = f.v0; v <= f.v1; ++v)
    {
      const Eigen::Vector3d r = f.d0 + v * f.dv;  // ray at u = 0
      const double D_0 = s * r[a];
      double lo = f.u0 - kSpanSlack;
      double hi = f.u1 + kSpanSlack;
      clip(-D_0, -D_u, &lo, &hi);  // D >= 0 (D == 0 gives an infinite depth, which never wins)
      clip((o[b] - h[b]) * D_0 + dist * r[b], (o[b] - h[b]) * D_u + dist * f.du[b], &lo, &hi);
      clip(-((o[b] + h[b]) * D_0 + dist * r[b]), -((o[b] + h[b]) * D_u + dist * f.du[b]), &lo, &hi);
      clip((o[c] - h[c]) * D_0 + dist * r[c], (o[c] - h[c]) * D_u + dist * f.du[c], &lo, &hi);
      clip(-((o[c] + h[c]) * D_0 + dist * r[c]), -((o[c] + h[c]) * D_u + dist * f.du[c]), &lo, &hi);
      if (!(lo <= hi)) continue;
      const int u_start = std::max(f.u0, static_cast<int>(std::ceil(lo - kSpanSlack)));
      const int u_end = std::min(f.u1, static_cast<int>(std::floor(hi + kSpanSlack)));
      // Float from here: a division per pixel is the whole cost of the run, and float's is the cheaper one.
      std::size_t i = static_cast<std::size_t>(v) * width + u_start;
      const float dist_f = static_cast<float>(dist);
      const float D_0f = static_cast<float>(D_0);
      const float D_uf = static_cast<float>(D_u);
      for (int u = u_start; u <= u_end; ++u, ++i)
      {
        const float z = dist_f / (D_0f + static_cast<float>(u) * D_uf);
        if (z < depth[i])
        {
          depth[i] = z;
          object[i] = index;
          faces[i] = face;
        }
      }
    }
  }
}

void drawCylinder(const SolidInFrame& f, int width, const HitBuffers& out)
{
  float* const depth = out.depth;
  std::int32_t* const object = out.object;
  std::uint8_t* const faces = out.face;
  const std::int32_t index = f.index;
  const Eigen::Vector3d origin = f.origin;
  const Eigen::Vector3d du = f.du;
  const double radius = f.half.x();
  const double half_height = f.half.z();
  const float z_min = static_cast<float>(f.z_min);
  for (int v = f.v0; v <= f.v1; ++v)
  {
    Eigen::Vector3d d = f.d0 + v * f.dv + f.u0 * f.du;
    std::size_t i = static_cast<std::size_t>(v) * width + f.u0;
    for (int u = f.u0; u <= f.u1; ++u, ++i, d += du)
    {
      if (depth[i] <= z_min) continue;  // something nearer than any point of this solid is already there
      int face = 0;
      const double t = raycast::intersectCylinder(origin, d, radius, half_height, &face);
      if (t < depth[i])
      {
        depth[i] = static_cast<float>(t);
        object[i] = index;
        faces[i] = static_cast<std::uint8_t>(face);
      }
    }
  }
}

void drawFloor(const Scene& scene, const CameraIntrinsics& K, const Eigen::Isometry3d& T_map_cam, const HitBuffers& out)
{
  // A point at depth z on the unit-depth ray r has map height cam_z + z * (R_map_cam.row(2) . r).
  const Eigen::Vector3d rz = T_map_cam.linear().row(2).transpose();
  const double height_above = T_map_cam.translation().z() - scene.floor_height;
  float* const depth = out.depth;
  std::int32_t* const object = out.object;
  std::uint8_t* const faces = out.face;
  const float du = static_cast<float>(rz.x() / K.fx);
  const float minus_height = static_cast<float>(-height_above);
  for (int v = 0; v < K.height; ++v)
  {
    const double row_0 = rz.y() * (v - K.cy) / K.fy + rz.z() - K.cx * rz.x() / K.fx;
    // The floor is seen where the depth -height_above / (row_0 + u * du) is positive: solve for the run of u.
    double lo = 0.0, hi = K.width - 1.0;
    const double side = height_above > 0.0 ? 1.0 : -1.0;  // need side * (row_0 + u * du) < 0
    clip(side * row_0, side * rz.x() / K.fx, &lo, &hi);
    if (!(lo <= hi)) continue;
    const int u_start = std::max(0, static_cast<int>(std::floor(lo)));
    const int u_end = std::min(K.width - 1, static_cast<int>(std::ceil(hi)));
    const float den_0 = static_cast<float>(row_0);
    std::size_t i = static_cast<std::size_t>(v) * K.width + u_start;
    for (int u = u_start; u <= u_end; ++u, ++i)
    {
      const float z = minus_height / (den_0 + static_cast<float>(u) * du);
      if (z > 0.0f && z < depth[i])
      {
        depth[i] = z;
        object[i] = kHitFloor;
        faces[i] = 0;
      }
    }
  }
}
}  // namespace

void castPixelRays(const Scene& scene, const CameraIntrinsics& K, const Eigen::Isometry3d& T_map_cam,
                   const HitBuffers& out)
{
  const std::size_t n = static_cast<std::size_t>(K.width) * K.height;
  std::fill(out.depth, out.depth + n, std::numeric_limits<float>::infinity());
  std::fill(out.object, out.object + n, kHitNone);

  const Eigen::Isometry3d T_cam_map = T_map_cam.inverse();
  std::vector<SolidInFrame, Eigen::aligned_allocator<SolidInFrame>> solids;
  solids.reserve(scene.objects.size());
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
  {
    const SceneObject& o = scene.objects[i];
    SolidInFrame f;
    f.index = static_cast<int>(i);
    f.half = 0.5 * o.dimensions;  // a cylinder's [2r, 2r, height] gives its bounding box too
    const Eigen::Isometry3d T_cam_obj = T_cam_map * o.T_map_object;
    const Eigen::Matrix3d R_obj_cam = T_cam_obj.linear().transpose();
    f.origin = -(R_obj_cam * T_cam_obj.translation());
    f.du = R_obj_cam.col(0) / K.fx;
    f.dv = R_obj_cam.col(1) / K.fy;
    f.d0 = R_obj_cam.col(2) - K.cx * f.du - K.cy * f.dv;
    projectBounds(T_cam_obj, K, &f);
    if (f.u0 <= f.u1 && f.v0 <= f.v1) solids.push_back(f);
  }
  // Nearest first, so that the cylinders' per-pixel test is skipped where something nearer was drawn.
  std::sort(solids.begin(), solids.end(),
            [](const SolidInFrame& a, const SolidInFrame& b) { return a.z_min < b.z_min; });
  for (const SolidInFrame& f : solids)
  {
    if (scene.objects[static_cast<std::size_t>(f.index)].shape == ShapeType::kBox)
      drawBox(f, K.width, out);
    else
      drawCylinder(f, K.width, out);
  }
  if (scene.has_floor) drawFloor(scene, K, T_map_cam, out);
}

}  // namespace visibility
}  // namespace core
}  // namespace substation_perception
