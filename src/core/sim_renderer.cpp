/// \file
/// \brief SceneRenderer: nearest hit per pixel (sim_visibility.cpp), then shading, labels and depth noise.
#include "substation_perception/core/sim_renderer.h"

#include "substation_perception/core/config_error.h"
#include "sim_random.h"
#include "sim_raycast.h"
#include "sim_visibility.h"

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
  bool is_box = true;
  Eigen::Vector3f normal[6];  // box: outward normal of each face code; floor: normal[0]
  float sun[6];               // max(0, normal . sun) per face
  Eigen::Matrix3f R_cam_obj;  // cylinder: normals are computed at the hit point
  Eigen::Matrix3f R_obj_cam;
  Eigen::Vector3f origin;     // camera centre in the object frame
};

/// p in [0, 1] as a threshold on 24 random bits: a draw "happens" when the bits are below it.
std::uint64_t probabilityThreshold(double p)
{
  return static_cast<std::uint64_t>(std::llround(std::min(1.0, std::max(0.0, p)) * 16777216.0));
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
  for (int u = 0; u < W; ++u) ray_x_[static_cast<std::size_t>(u)] = static_cast<float>((u - intrinsics_.cx) / intrinsics_.fx);
  for (int v = 0; v < H; ++v) ray_y_[static_cast<std::size_t>(v)] = static_cast<float>((v - intrinsics_.cy) / intrinsics_.fy);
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
  const Eigen::Vector3d local_normal =
      o.shape == ShapeType::kBox ? raycast::boxFaceNormal(best_face)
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

  // Shading data per solid (index = object index) and for the floor (last entry).
  const Eigen::Isometry3d T_cam_map = T_map_cam.inverse();
  const Eigen::Vector3d sun = T_cam_map.linear() * kSunInMap;
  std::vector<SurfaceInFrame, Eigen::aligned_allocator<SurfaceInFrame>> surfaces(scene_.objects.size() + 1);
  for (std::size_t k = 0; k < scene_.objects.size(); ++k)
  {
    const SceneObject& o = scene_.objects[k];
    SurfaceInFrame& s = surfaces[k];
    s.ramp = &color_ramp_[k * kRampLevels];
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
  SurfaceInFrame& floor = surfaces.back();
  floor.ramp = &color_ramp_[scene_.objects.size() * kRampLevels];
  const bool above_floor = T_map_cam.translation().z() >= scene_.floor_height;
  const Eigen::Vector3d floor_normal = T_cam_map.linear() * Eigen::Vector3d(0.0, 0.0, above_floor ? 1.0 : -1.0);
  floor.normal[0] = floor_normal.cast<float>();
  floor.sun[0] = static_cast<float>(std::max(0.0, floor_normal.dot(sun)));
  const Eigen::Vector3f sun_f = sun.cast<float>();

  const SrgbTable& srgb = srgbTable();
  const sim_random::NormalTable& normal_table = sim_random::NormalTable::instance();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float cos_max_incidence = static_cast<float>(std::cos(noise_.max_incidence_deg * M_PI / 180.0));
  const std::uint64_t key = sim_random::frameKey(seed_, frame_index, kNoiseStream);
  const float min_z = static_cast<float>(noise_.min_range_m);
  const float max_z = static_cast<float>(noise_.max_range_m);
  const float edge_jump = static_cast<float>(noise_.edge_jump_m);
  const float sigma_per_z2 = static_cast<float>(noise_.disparity_sigma_px / (K.fx * noise_.baseline_m));
  // One 64-bit hash per pixel feeds every draw: bits 0-15 the normal, 16-39 dropout, 40-63 flying pixel.
  const std::uint64_t dropout_below = probabilityThreshold(noise_.dropout_probability);
  const std::uint64_t flying_below = probabilityThreshold(noise_.flying_pixel_probability);
  const bool flying = flying_below > 0;
  const float kNoDepth = std::numeric_limits<float>::infinity();
  const std::uint32_t background = packRgb(srgb(kBackground.x()), srgb(kBackground.y()), srgb(kBackground.z()));
  const float level_scale = 0.5f * (kRampLevels - 1);

  for (int v = 0; v < H; ++v)
  {
    const float ry = ray_y_[static_cast<std::size_t>(v)];
    for (int u = 0; u < W; ++u)
    {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const std::int32_t hit = hit_object_[i];
      std::uint32_t color = background;
      std::uint16_t label = 0;
      float z = nan;
      const Eigen::Vector3f ray(ray_x_[static_cast<std::size_t>(u)], ry, 1.0f);
      if (hit != visibility::kHitNone)
      {
        const float z_true = depth_[i];
        const SurfaceInFrame& s = hit >= 0 ? surfaces[static_cast<std::size_t>(hit)] : floor;
        const int face = hit_face_[i];
        Eigen::Vector3f normal;
        float sun_light;
        if (hit < 0 || s.is_box)
        {
          normal = s.normal[face];
          sun_light = s.sun[face];
        }
        else
        {
          const Eigen::Vector3f local = s.origin + z_true * (s.R_obj_cam * ray);
          normal = s.R_cam_obj * raycast::cylinderNormal(local.cast<double>(), face).cast<float>();
          sun_light = std::max(0.0f, normal.dot(sun_f));
        }
        label = s.label;
        const float cos_incidence = std::abs(normal.dot(ray)) * ray_inv_norm_[i];
        // Lambert: half head-light (the viewing angle), half the fixed sun; both in [0, 1].
        color = s.ramp[static_cast<int>(level_scale * (cos_incidence + sun_light) + 0.5f)];

        bool valid = z_true >= min_z && z_true <= max_z && cos_incidence >= cos_max_incidence;
        z = z_true;
        if (valid && noise_.enabled)
        {
          const std::uint64_t bits = sim_random::mix64(key ^ (i * 0xD1B54A32D192ED03ULL));
          valid = ((bits >> 16) & 0xFFFFFFu) >= dropout_below;
          if (flying && valid)
          {
            // The 4-neighbour across the largest depth jump; an edge when the jump exceeds edge_jump_m.
            // Written without branches on the data: the random decision below is taken on edges only,
            // where a mispredicted branch costs little.
            float jump = 0.0f;
            float other = z_true;
            const std::size_t neighbours[4] = {u > 0 ? i - 1 : i, u + 1 < W ? i + 1 : i, v > 0 ? i - W : i,
                                               v + 1 < H ? i + W : i};
            for (const std::size_t j : neighbours)
            {
              const float zj = depth_[j];
              const float dz = zj < kNoDepth ? std::abs(zj - z_true) : 0.0f;  // no jump to a pixel that sees nothing
              other = dz > jump ? zj : other;
              jump = std::max(jump, dz);
            }
            if (jump > edge_jump && (bits >> 40) < flying_below)
            {
              const float w = static_cast<float>(sim_random::mix64(bits) >> 40) * (1.0f / 16777216.0f);
              z = z_true + w * (other - z_true);
            }
          }
          if (valid) z += sigma_per_z2 * z * z * normal_table(bits);
        }
        if (!valid) z = nan;
      }
      if (out.points != nullptr)
      {
        float* p = out.points + 4 * i;
        p[0] = z * ray.x();
        p[1] = z * ray.y();
        p[2] = z;
        std::memcpy(p + 3, &color, sizeof(float));  // PCL's packed rgb: the colour's bits in a float
      }
      if (out.rgb != nullptr)
      {
        std::uint8_t* c = out.rgb + 3 * i;
        c[0] = static_cast<std::uint8_t>(color >> 16);
        c[1] = static_cast<std::uint8_t>(color >> 8);
        c[2] = static_cast<std::uint8_t>(color);
      }
      if (out.labels != nullptr) out.labels[i] = label;
    }
  }
}

std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> SceneRenderer::groundTruth(
    const Eigen::Isometry3d& T_map_cam, const std::uint16_t* labels) const
{
  const CameraIntrinsics& K = intrinsics_;
  const Eigen::Isometry3d T_cam_map = T_map_cam.inverse();
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> truth;
  std::vector<int> slot_of_id;
  for (const SceneObject& o : scene_.objects)
  {
    if (o.instance_id == 0) continue;
    GroundTruthBox box;
    box.instance_id = o.instance_id;
    box.class_name = o.class_name;
    box.dimensions = o.dimensions;
    box.T_map_box = o.T_map_object;
    box.T_cam_box = T_cam_map * o.T_map_object;
    const Eigen::Vector3d half = 0.5 * o.dimensions;
    for (int c = 0; c < 8 && !box.cut_by_border; ++c)
    {
      const Eigen::Vector3d p = box.T_cam_box * Eigen::Vector3d((c & 1) ? half.x() : -half.x(),
                                                                (c & 2) ? half.y() : -half.y(),
                                                                (c & 4) ? half.z() : -half.z());
      if (p.z() <= 0.0)
      {
        box.cut_by_border = true;  // behind the camera plane: the projection is unbounded
        break;
      }
      const Eigen::Vector2d px = K.project(p);
      // The image covers [-0.5, W - 0.5] x [-0.5, H - 0.5]: pixel centres are at integer coordinates.
      box.cut_by_border = px.x() < -0.5 || px.x() > K.width - 0.5 || px.y() < -0.5 || px.y() > K.height - 0.5;
    }
    if (slot_of_id.size() <= o.instance_id) slot_of_id.resize(o.instance_id + 1u, -1);
    slot_of_id[o.instance_id] = static_cast<int>(truth.size());
    truth.push_back(box);
  }
  if (labels == nullptr) return truth;
  std::vector<int> u_min(truth.size(), K.width), u_max(truth.size(), -1), v_min(truth.size(), K.height),
      v_max(truth.size(), -1);
  for (int v = 0; v < K.height; ++v)
  {
    const std::uint16_t* row = labels + static_cast<std::size_t>(v) * K.width;
    for (int u = 0; u < K.width; ++u)
    {
      const std::uint16_t id = row[u];
      if (id == 0 || id >= slot_of_id.size() || slot_of_id[id] < 0) continue;
      const std::size_t s = static_cast<std::size_t>(slot_of_id[id]);
      ++truth[s].visible_pixels;
      u_min[s] = std::min(u_min[s], u);
      u_max[s] = std::max(u_max[s], u);
      v_min[s] = std::min(v_min[s], v);
      v_max[s] = std::max(v_max[s], v);
    }
  }
  for (std::size_t s = 0; s < truth.size(); ++s)
  {
    if (truth[s].visible_pixels == 0) continue;
    truth[s].roi_x = u_min[s];
    truth[s].roi_y = v_min[s];
    truth[s].roi_width = u_max[s] - u_min[s] + 1;
    truth[s].roi_height = v_max[s] - v_min[s] + 1;
  }
  return truth;
}

}  // namespace core
}  // namespace substation_perception
