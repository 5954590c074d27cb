/// \file
/// \brief SceneRenderer: nearest hit per pixel (visibility.cpp), then shading, labels and depth noise.
#include "substation_perception/sim/renderer.h"

#include "random.h"
#include "raycast.h"
#include "substation_perception/common/config_error.h"
#include "visibility.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr std::uint64_t kNoiseStream = 0x6e6f697365ULL;  // "noise"
constexpr float kAmbient = 0.3f;
constexpr float kDiffuse = 0.7f;
const Eigen::Vector3d kSunInMap = Eigen::Vector3d(0.3, -0.4, 0.866).normalized();  // overhead light, from the front
const Eigen::Vector3f kBackground(0.05f, 0.06f, 0.08f);  // linear RGB of pixels that see nothing

/// Linear [0, 1] -> sRGB byte, tabulated because pow() per pixel and channel would dominate shading.
class SrgbTable
{
public:
  SrgbTable()
  {
    for (int i = 0; i < kSize; ++i)
    {
      const double c = static_cast<double>(i) / (kSize - 1);
      const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
      table_[i] = static_cast<std::uint8_t>(std::lround(255.0 * std::min(1.0, std::max(0.0, s))));
    }
  }
  std::uint8_t operator()(float linear) const
  {
    const int i = static_cast<int>(linear * (kSize - 1) + 0.5f);
    return table_[std::min(kSize - 1, std::max(0, i))];
  }

private:
  static constexpr int kSize = 4096;
  std::uint8_t table_[kSize];
};

const SrgbTable& srgbTable()
{
  static const SrgbTable table;
  return table;
}

constexpr int kRampLevels = 256;

std::uint32_t packRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b)
{
  return (static_cast<std::uint32_t>(r) << 16) | (static_cast<std::uint32_t>(g) << 8) | b;
}

/// What shading needs of one solid in this frame, in the camera frame and in float.
struct SurfaceInFrame
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  const std::uint32_t* ramp = nullptr;  // packed colours, kRampLevels of lambert
  std::uint16_t label = 0;
  bool is_box = true;         // true for the floor too: its normal is per face, not per point
  Eigen::Vector3f normal[6];  // box: outward normal of each face code; floor: normal[0]
  float sun[6];               // max(0, normal . sun) per face
  Eigen::Matrix3f R_cam_obj;  // cylinder: normals are computed at the hit point
  Eigen::Matrix3f R_obj_cam;
  Eigen::Vector3f origin;  // camera centre in the object frame
};

/// p in [0, 1] as a threshold on 24 random bits: a draw "happens" when the bits are below it.
std::uint64_t probabilityThreshold(double p)
{
  return static_cast<std::uint64_t>(std::llround(std::min(1.0, std::max(0.0, p)) * 16777216.0));
}

using SurfaceList = std::vector<SurfaceInFrame, Eigen::aligned_allocator<SurfaceInFrame>>;

/// Shading data of the floor (entry 0, so that entry hit + 1 serves every hit) and of each solid, in the camera
/// frame; color_ramp holds kRampLevels colours per object, the floor's last.
SurfaceList surfacesInFrame(const Scene& scene, const std::uint32_t* color_ramp, const Eigen::Isometry3d& T_map_cam,
                            const Eigen::Isometry3d& T_cam_map, const Eigen::Vector3d& sun)
{
  SurfaceList surfaces(scene.objects.size() + 1);
  for (std::size_t k = 0; k < scene.objects.size(); ++k)
  {
    const SceneObject& o = scene.objects[k];
    SurfaceInFrame& s = surfaces[k + 1];
    s.ramp = &color_ramp[k * kRampLevels];
    s.label = o.instance_id;
    s.is_box = o.shape == ShapeType::kBox;
    const Eigen::Isometry3d T_cam_obj = T_cam_map * o.T_map_object;
    s.R_cam_obj = T_cam_obj.linear().cast<float>();
    s.R_obj_cam = s.R_cam_obj.transpose();
    s.origin = (T_cam_obj.inverse().translation()).cast<float>();
    for (int face = 0; face < 6; ++face)
    {
      const Eigen::Vector3d n = T_cam_obj.linear() * raycast::boxFaceNormal(face);
      s.normal[face] = n.cast<float>();
      s.sun[face] = static_cast<float>(std::max(0.0, n.dot(sun)));
    }
  }
  SurfaceInFrame& floor = surfaces.front();
  floor.ramp = &color_ramp[scene.objects.size() * kRampLevels];
  const bool above_floor = T_map_cam.translation().z() >= scene.floor_height;
  const Eigen::Vector3d floor_normal = T_cam_map.linear() * Eigen::Vector3d(0.0, 0.0, above_floor ? 1.0 : -1.0);
  floor.normal[0] = floor_normal.cast<float>();
  floor.sun[0] = static_cast<float>(std::max(0.0, floor_normal.dot(sun)));
  return surfaces;
}

/// The depth noise model of one frame in the form the pixel loop reads it.
struct FrameNoise
{
  bool noisy;
  float cos_max_incidence;
  std::uint64_t key;  // of the frame's per-pixel hashes
  float min_z, max_z, edge_jump, sigma_per_z2;
  std::uint64_t dropout_below, flying_below;  // thresholds on 24 random bits
  bool flying;
};

FrameNoise frameNoise(const DepthNoiseModel& noise, double fx, std::uint64_t seed, std::uint64_t frame_index)
{
  FrameNoise f;
  f.noisy = noise.enabled;
  f.cos_max_incidence = static_cast<float>(std::cos(noise.max_incidence_deg * M_PI / 180.0));
  f.key = sim_random::frameKey(seed, frame_index, kNoiseStream);
  f.min_z = static_cast<float>(noise.min_range_m);
  f.max_z = static_cast<float>(noise.max_range_m);
  f.edge_jump = static_cast<float>(noise.edge_jump_m);
  f.sigma_per_z2 = static_cast<float>(noise.disparity_sigma_px / (fx * noise.baseline_m));
  f.dropout_below = probabilityThreshold(noise.dropout_probability);
  f.flying_below = probabilityThreshold(noise.flying_pixel_probability);
  f.flying = f.flying_below > 0;
  return f;
}

/// The camera-frame normal at a hit of cylinder s (face code face, depth z_true along ray) and its sun light.
inline void cylinderNormal(const SurfaceInFrame& s, int face, float z_true, const Eigen::Vector3f& ray,
                           const Eigen::Vector3f& sun_f, Eigen::Vector3f* normal, float* sun_light)
{
  const Eigen::Vector3f local = s.origin + z_true * (s.R_obj_cam * ray);
  *normal = s.R_cam_obj * raycast::cylinderNormal(local.cast<double>(), face).cast<float>();
  *sun_light = std::max(0.0f, normal->dot(sun_f));
}

/// The depth of a pixel next to another surface, NaN for none: at a depth discontinuity (a 4-neighbour on another
/// surface, more than edge_jump away in depth) it becomes, with the flying-pixel probability, a random mix of its
/// own depth and that neighbour's; where that neighbour gives no return (nothing hit, or a hit outside [min_z,
/// max_z]) the sensor has nothing to mix with and the pixel gives none either (a real camera's NaN edge, not a
/// depth thousands of metres out); else z_true.
inline float flyingPixelDepth(const std::int32_t* hits, const float* depth, std::int32_t hit, float z_true,
                              std::size_t left, std::size_t right, std::size_t up, std::size_t down, std::uint64_t bits,
                              const FrameNoise& noise)
{
  if ((bits >> 40) >= noise.flying_below) return z_true;
  float jump = 0.0f;
  float other = z_true;
  for (const std::size_t j : {left, right, up, down})
  {
    const std::int32_t hit_j = hits[j];
    if (hit_j == hit) continue;
    if (hit_j == visibility::kHitNone || !(depth[j] >= noise.min_z && depth[j] <= noise.max_z))
      return std::numeric_limits<float>::quiet_NaN();
    const float dz = std::abs(depth[j] - z_true);
    if (dz > jump)
    {
      jump = dz;
      other = depth[j];
    }
  }
  if (!(jump > noise.edge_jump)) return z_true;
  const float w = static_cast<float>(sim_random::mix64(bits) >> 40) * (1.0f / 16777216.0f);
  return z_true + w * (other - z_true);
}

/// Pixel i into the buffers the caller asked for (null: not wanted).
inline void storePixel(float* points, std::uint8_t* rgb, std::uint16_t* labels, std::size_t i, float z,
                       const Eigen::Vector3f& ray, std::uint32_t color, std::uint16_t label)
{
  if (points != nullptr)
  {
    float* p = points + 4 * i;
    p[0] = z * ray.x();
    p[1] = z * ray.y();
    p[2] = z;
    std::memcpy(p + 3, &color, sizeof(float));  // PCL's packed rgb: the colour's bits in a float
  }
  if (rgb != nullptr)
  {
    std::uint8_t* c = rgb + 3 * i;
    c[0] = static_cast<std::uint8_t>(color >> 16);
    c[1] = static_cast<std::uint8_t>(color >> 8);
    c[2] = static_cast<std::uint8_t>(color);
  }
  if (labels != nullptr) labels[i] = label;
}

/// Splits "field: problem" as DepthNoiseModel::validate() words it.
ConfigError noiseError(const std::string& message)
{
  const std::size_t colon = message.find(": ");
  if (colon == std::string::npos) return ConfigError("noise", message);
  return ConfigError("noise." + message.substr(0, colon), message.substr(colon + 2));
}
}  // namespace

std::string DepthNoiseModel::validate() const
{
  auto finite = [](double x) { return std::isfinite(x); };
  if (!finite(baseline_m) || baseline_m <= 0.0) return "baseline_m: must be positive";
  if (!finite(disparity_sigma_px) || disparity_sigma_px < 0.0) return "disparity_sigma_px: must not be negative";
  if (!finite(min_range_m) || min_range_m < 0.0) return "min_range_m: must not be negative";
  if (!finite(max_range_m) || max_range_m <= min_range_m) return "max_range_m: must be greater than min_range_m";
  if (!finite(max_incidence_deg) || max_incidence_deg <= 0.0 || max_incidence_deg > 90.0)
    return "max_incidence_deg: must be in (0, 90]";
  if (!(dropout_probability >= 0.0 && dropout_probability <= 1.0)) return "dropout_probability: must be in [0, 1]";
  if (!(flying_pixel_probability >= 0.0 && flying_pixel_probability <= 1.0))
    return "flying_pixel_probability: must be in [0, 1]";
  if (!finite(edge_jump_m) || edge_jump_m <= 0.0) return "edge_jump_m: must be positive";
  return std::string();
}

SceneRenderer::SceneRenderer(const Scene& scene, const CameraIntrinsics& intrinsics, const DepthNoiseModel& noise,
                             std::uint64_t seed)
  : scene_(scene), intrinsics_(intrinsics), noise_(noise), seed_(seed)
{
  const std::string camera_problem = intrinsics_.validate();
  if (!camera_problem.empty()) throw ConfigError("camera_info", camera_problem);
  const std::string noise_problem = noise_.validate();
  if (!noise_problem.empty()) throw noiseError(noise_problem);
  for (std::size_t i = 0; i < scene_.objects.size(); ++i)
  {
    const SceneObject& o = scene_.objects[i];
    if (!o.dimensions.allFinite() || !(o.dimensions.array() > 0.0).all())
      throw ConfigError("objects[" + std::to_string(i) + "].dimensions", "must be positive and finite");
  }
  const std::size_t n = static_cast<std::size_t>(intrinsics_.width) * intrinsics_.height;
  depth_.resize(n);
  hit_object_.resize(n);
  hit_face_.resize(n);
  const int W = intrinsics_.width;
  const int H = intrinsics_.height;
  ray_x_.resize(static_cast<std::size_t>(W));
  ray_y_.resize(static_cast<std::size_t>(H));
  ray_inv_norm_.resize(n);
  for (int u = 0; u < W; ++u)
    ray_x_[static_cast<std::size_t>(u)] = static_cast<float>((u - intrinsics_.cx) / intrinsics_.fx);
  for (int v = 0; v < H; ++v)
    ray_y_[static_cast<std::size_t>(v)] = static_cast<float>((v - intrinsics_.cy) / intrinsics_.fy);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
    {
      const double x = ray_x_[static_cast<std::size_t>(u)], y = ray_y_[static_cast<std::size_t>(v)];
      ray_inv_norm_[static_cast<std::size_t>(v) * W + u] = static_cast<float>(1.0 / std::sqrt(x * x + y * y + 1.0));
    }
  // Colour = albedo * (ambient + diffuse * lambert), tabulated at kRampLevels lambert levels per surface, so a
  // pixel costs one lookup instead of three multiplies and three sRGB conversions.
  const SrgbTable& srgb = srgbTable();
  color_ramp_.resize((scene_.objects.size() + 1) * kRampLevels);
  for (std::size_t k = 0; k <= scene_.objects.size(); ++k)
  {
    const Eigen::Vector3f albedo = k < scene_.objects.size() ? scene_.objects[k].color : scene_.floor_color;
    for (int level = 0; level < kRampLevels; ++level)
    {
      const float shade = kAmbient + kDiffuse * static_cast<float>(level) / (kRampLevels - 1);
      color_ramp_[k * kRampLevels + static_cast<std::size_t>(level)] =
          packRgb(srgb(albedo.x() * shade), srgb(albedo.y() * shade), srgb(albedo.z() * shade));
    }
  }
  (void)sim_random::NormalTable::instance();  // built here rather than inside the first frame
}

RayHit SceneRenderer::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const
{
  RayHit best;
  best.range = std::numeric_limits<double>::infinity();
  int best_face = 0;
  for (std::size_t i = 0; i < scene_.objects.size(); ++i)
  {
    const SceneObject& o = scene_.objects[i];
    const Eigen::Matrix3d R_obj_map = o.T_map_object.linear().transpose();
    const Eigen::Vector3d local_origin = R_obj_map * (origin - o.T_map_object.translation());
    const Eigen::Vector3d local_dir = R_obj_map * dir;
    const Eigen::Vector3d half = 0.5 * o.dimensions;
    int face = 0;
    const double t = o.shape == ShapeType::kBox
                         ? raycast::intersectBox(local_origin, local_dir, half, &face)
                         : raycast::intersectCylinder(local_origin, local_dir, half.x(), half.z(), &face);
    if (t < best.range)
    {
      best.range = t;
      best.object_index = static_cast<int>(i);
      best_face = face;
    }
  }
  if (scene_.has_floor && dir.z() != 0.0)
  {
    const double t = (scene_.floor_height - origin.z()) / dir.z();
    if (t > 0.0 && t < best.range)
    {
      best.range = t;
      best.object_index = -1;
    }
  }
  if (!std::isfinite(best.range)) return RayHit();
  best.hit = true;
  best.point = origin + best.range * dir;
  if (best.object_index < 0)
  {
    best.normal = Eigen::Vector3d(0.0, 0.0, origin.z() >= scene_.floor_height ? 1.0 : -1.0);
    return best;
  }
  const SceneObject& o = scene_.objects[static_cast<std::size_t>(best.object_index)];
  const Eigen::Vector3d local_normal = o.shape == ShapeType::kBox
                                           ? raycast::boxFaceNormal(best_face)
                                           : raycast::cylinderNormal(o.T_map_object.inverse() * best.point, best_face);
  best.normal = o.T_map_object.linear() * local_normal;
  best.label = o.instance_id;
  return best;
}

void SceneRenderer::render(const Eigen::Isometry3d& T_map_cam, std::uint64_t frame_index, const FrameBuffers& out) const
{
  const CameraIntrinsics& K = intrinsics_;
  const int W = K.width;
  const int H = K.height;
  visibility::castPixelRays(scene_, K, T_map_cam, {depth_.data(), hit_object_.data(), hit_face_.data()});
  const Eigen::Isometry3d T_cam_map = T_map_cam.inverse();
  const Eigen::Vector3d sun = T_cam_map.linear() * kSunInMap;
  const SurfaceList surfaces = surfacesInFrame(scene_, color_ramp_.data(), T_map_cam, T_cam_map, sun);
  const Eigen::Vector3f sun_f = sun.cast<float>();

  const SrgbTable& srgb = srgbTable();
  // Everything the pixel loop reads lives in locals: the loop stores bytes (rgb), which may alias any
  // member, and would otherwise make the compiler reload each member on every pixel.
  const float* const normal_table = sim_random::NormalTable::instance().data();
  const float* const depth = depth_.data();
  const std::int32_t* const hits = hit_object_.data();
  const std::uint8_t* const faces = hit_face_.data();
  const float* const ray_x = ray_x_.data();
  const float* const ray_inv_norm = ray_inv_norm_.data();
  const SurfaceInFrame* const surface = surfaces.data();
  float* const points = out.points;
  std::uint8_t* const rgb = out.rgb;
  std::uint16_t* const labels = out.labels;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const FrameNoise noise = frameNoise(noise_, K.fx, seed_, frame_index);
  const std::uint32_t background = packRgb(srgb(kBackground.x()), srgb(kBackground.y()), srgb(kBackground.z()));
  const float level_scale = 0.5f * (kRampLevels - 1);

  for (int v = 0; v < H; ++v)
  {
    const float ry = ray_y_[static_cast<std::size_t>(v)];
    const std::size_t up_step = v > 0 ? static_cast<std::size_t>(W) : 0;  // the image border is its own neighbour
    const std::size_t down_step = v + 1 < H ? static_cast<std::size_t>(W) : 0;
    std::int32_t left_hit = hits[static_cast<std::size_t>(v) * W];  // the neighbours' surfaces, kept in registers
    for (int u = 0; u < W; ++u)
    {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const std::int32_t hit = hits[i];
      const std::int32_t right_hit = u + 1 < W ? hits[i + 1] : hit;
      std::uint32_t color = background;
      std::uint16_t label = 0;
      float z = nan;
      const Eigen::Vector3f ray(ray_x[u], ry, 1.0f);
      if (hit != visibility::kHitNone)
      {
        const float z_true = depth[i];
        const SurfaceInFrame& s = surface[hit + 1];
        const int face = faces[i];
        Eigen::Vector3f normal;
        float sun_light;
        if (s.is_box)  // planar faces (the floor counts as one)
        {
          normal = s.normal[face];
          sun_light = s.sun[face];
        }
        else
          cylinderNormal(s, face, z_true, ray, sun_f, &normal, &sun_light);
        label = s.label;
        const float cos_incidence = std::abs(normal.dot(ray)) * ray_inv_norm[i];
        // Lambert: half head-light (the viewing angle), half the fixed sun; both in [0, 1].
        color = s.ramp[std::min(kRampLevels - 1, static_cast<int>(level_scale * (cos_incidence + sun_light) + 0.5f))];

        bool valid = z_true >= noise.min_z && z_true <= noise.max_z && cos_incidence >= noise.cos_max_incidence;
        z = z_true;
        if (valid && noise.noisy)
        {
          // One 64-bit hash per pixel feeds every draw: bits 0-15 the normal, 16-39 dropout, 40-63 flying pixel.
          const std::uint64_t bits = sim_random::mix64(noise.key ^ (i * 0xD1B54A32D192ED03ULL));
          valid = ((bits >> 16) & 0xFFFFFFu) >= noise.dropout_below;
          if (noise.flying && valid)
          {
            // Neighbours on the same surface are checked first because that cheap test settles most pixels.
            const std::size_t up = i - up_step, down = i + down_step;
            if ((left_hit != hit) | (right_hit != hit) | (hits[up] != hit) | (hits[down] != hit))
            {
              const std::size_t left = u > 0 ? i - 1 : i, right = u + 1 < W ? i + 1 : i;
              z = flyingPixelDepth(hits, depth, hit, z_true, left, right, up, down, bits, noise);
              valid = !std::isnan(z);
            }
          }
          if (valid) z += noise.sigma_per_z2 * z * z * normal_table[bits & 0xFFFFu];
        }
        if (!valid) z = nan;
      }
      storePixel(points, rgb, labels, i, z, ray, color, label);
      left_hit = hit;
    }
  }
}

}  // namespace core
}  // namespace substation_perception
