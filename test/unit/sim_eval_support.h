/// \file
/// \brief Test/benchmark support: renders simulated views of catalog boxes (scenes built in code) with
/// helper-1's SceneRenderer and scores the cuboid chain against the ground truth, modulo box symmetries.
/// Shared by test_sim_accuracy.cpp and bench/eval_accuracy.cpp.
#pragma once

#include "substation_perception/core/cuboid_pipeline.h"
#include "substation_perception/core/sim_renderer.h"
#include "substation_perception/core/sim_scene.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
namespace sim_eval
{
/// \brief One simulated view: a box of `class_name` standing at the origin (front face = box -y, looking
/// along map -y), the camera placed at `range` from the box centre, `azimuth_deg` around the vertical
/// from the front normal, `elevation_deg` above the box centre; optional neighbours and occluder.
struct ViewSpec
{
  std::string class_name = "cabinet_large";
  double box_yaw_deg = 0.0;
  double centre_height = 1.3;   ///< box centre above the floor (boxes float: every face can be seen)
  double range = 2.0;
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  double roll_deg = 0.0;
  /// Aim the camera this many degrees off the box centre (to cut the box at the image border).
  double aim_off_yaw_deg = 0.0, aim_off_pitch_deg = 0.0;
  int neighbours = 0;           ///< 0, or 2 boxes of the same class left and right of it
  double gap_m = 0.02;
  bool occluder = false;        ///< a vertical pole between camera and box, off-centre
  SegmentationDegradation degradation;
  std::uint64_t seed = 1;
};

/// \brief How the chain did on the evaluated box (instance 1).
struct ViewResult
{
  bool rendered = false;      ///< the box was in the image with at least min pixels
  bool fitted = false;        ///< the chain returned a pose
  std::string status;
  double range = 0.0;         ///< camera to box centre (m)
  double t_err = 0.0;         ///< |t_est - t_gt| (m)
  double r_err_deg = 0.0;     ///< rotation error modulo the box symmetries
  bool face_ok = false;       ///< the dominant face was matched to the right catalog face
  bool partial = false;       ///< the chain flagged the result partial
  bool cut_by_border = false; ///< ground truth: the box is cut by the image border
  int faces_used = 0;
  int visible_pixels = 0;
  double chain_ms = 0.0;
};

inline Eigen::Isometry3d poseYaw(const Eigen::Vector3d& position, double yaw_deg)
{
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = position;
  return t;
}

/// \brief Camera keyframe at `position` looking at `target` (plus aim offsets and roll).
inline CameraKeyframe lookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target, double roll_deg,
                             double off_yaw_deg, double off_pitch_deg)
{
  const Eigen::Vector3d d = target - position;
  CameraKeyframe k;
  k.position = position;
  k.yaw_deg = std::atan2(d.y(), d.x()) * 180.0 / M_PI + off_yaw_deg;
  k.pitch_deg = std::atan2(-d.z(), std::hypot(d.x(), d.y())) * 180.0 / M_PI + off_pitch_deg;
  k.roll_deg = roll_deg;
  return k;
}

/// \brief Rotation error (deg) between two box rotations, modulo the box's symmetries.
inline double rotationErrorDeg(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth, const Eigen::Vector3d& dims)
{
  double best = 180.0;
  for (const Eigen::Matrix3d& s : boxSymmetries(dims, 1e-9))
  {
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(truth.transpose() * estimate * s));
    best = std::min(best, std::abs(aa.angle()) * 180.0 / M_PI);
  }
  return best;
}

inline int dominantAxis(const Eigen::Vector3d& v)
{
  int k = 0;
  for (int j = 1; j < 3; ++j)
    if (std::abs(v[j]) > std::abs(v[k])) k = j;
  return k;
}

/// \brief The scene of a view (box id 1, neighbours 2 and 3) and the camera pose.
inline Scene buildScene(const ViewSpec& spec, const Catalog& catalog, Eigen::Isometry3d& T_map_cam)
{
  Scene scene;
  scene.catalog = catalog;
  scene.has_floor = true;
  const Eigen::Vector3d dims = catalog.dimensions(spec.class_name);
  const Eigen::Vector3d centre(0.0, 0.0, spec.centre_height);
  const auto addBox = [&](const Eigen::Vector3d& at, std::uint16_t id, const Eigen::Vector3f& color) {
    SceneObject o;
    o.name = spec.class_name + "_" + std::to_string(id);
    o.class_name = spec.class_name;
    o.dimensions = dims;
    o.T_map_object = poseYaw(at, spec.box_yaw_deg);
    o.color = color;
    o.instance_id = id;
    scene.objects.push_back(o);
  };
  addBox(centre, 1, Eigen::Vector3f(0.75, 0.75, 0.72));
  const Eigen::Vector3d along = poseYaw(Eigen::Vector3d::Zero(), spec.box_yaw_deg).linear() * Eigen::Vector3d::UnitX();
  if (spec.neighbours > 0)
  {
    addBox(centre + (dims.x() + spec.gap_m) * along, 2, Eigen::Vector3f(0.7, 0.72, 0.7));
    addBox(centre - (dims.x() + spec.gap_m) * along, 3, Eigen::Vector3f(0.72, 0.7, 0.7));
  }
  // The camera: around the front normal (-y of the box) by azimuth, above the centre by elevation.
  const double yaw = (spec.box_yaw_deg - 90.0 + spec.azimuth_deg) * M_PI / 180.0;
  const double el = spec.elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d dir(std::cos(el) * std::cos(yaw), std::cos(el) * std::sin(yaw), std::sin(el));
  const Eigen::Vector3d cam = centre + spec.range * dir;
  if (spec.occluder)
  {
    // A pole 40 % of the way to the camera, offset sideways so it hides part of the face.
    SceneObject pole;
    pole.name = "pole";
    pole.class_name = "clutter";
    pole.shape = ShapeType::kCylinder;
    pole.dimensions = Eigen::Vector3d(0.12, 0.12, 3.0);
    const Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d at = centre + 0.4 * spec.range * dir + 0.3 * dims.x() * side;
    pole.T_map_object = poseYaw(Eigen::Vector3d(at.x(), at.y(), 1.5), 0.0);
    scene.objects.push_back(pole);
  }
  T_map_cam = opticalPose(lookAt(cam, centre, spec.roll_deg, spec.aim_off_yaw_deg, spec.aim_off_pitch_deg));
  return scene;
}

/// \brief Renders a view and fits it; scores instance 1.
inline ViewResult evaluateView(const ViewSpec& spec, const Catalog& catalog, const CuboidPipelineConfig& config,
                               const CameraIntrinsics& camera = CameraIntrinsics(),
                               const DepthNoiseModel& noise = DepthNoiseModel(), int min_pixels = 400)
{
  ViewResult out;
  Eigen::Isometry3d T_map_cam;
  const Scene scene = buildScene(spec, catalog, T_map_cam);
  const SceneRenderer renderer(scene, camera, noise, spec.seed);
  const int n = camera.width * camera.height;
  std::vector<float> points(4 * static_cast<std::size_t>(n));
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(n));
  FrameBuffers buffers;
  buffers.points = points.data();
  buffers.labels = labels.data();
  renderer.render(T_map_cam, spec.seed, buffers);
  const auto truth = renderer.groundTruth(T_map_cam, labels.data());
  const GroundTruthBox* gt = nullptr;
  for (const GroundTruthBox& g : truth)
    if (g.instance_id == 1) gt = &g;
  if (gt == nullptr || gt->visible_pixels < min_pixels) return out;
  out.rendered = true;
  out.visible_pixels = gt->visible_pixels;
  out.cut_by_border = gt->cut_by_border;
  out.range = gt->T_cam_box.translation().norm();
  const std::vector<Detection2D> detections =
      makeSegmentation(labels.data(), camera.width, camera.height, truth, spec.degradation, catalog, spec.seed, spec.seed);

  CloudView cloud;
  cloud.data = reinterpret_cast<const std::uint8_t*>(points.data());
  cloud.width = camera.width;
  cloud.height = camera.height;
  cloud.point_step = 16;
  cloud.row_step = 16 * camera.width;
  LabelView label_view;
  label_view.data = reinterpret_cast<const std::uint8_t*>(labels.data());
  label_view.width = camera.width;
  label_view.height = camera.height;
  label_view.step = 2 * camera.width;
  label_view.bytes_per_pixel = 2;
  const FrameFit frame = fitCuboids(cloud, label_view, detections, catalog, config);
  out.chain_ms = frame.total_ms;
  for (const InstanceFit& fit : frame.instances)
  {
    if (fit.id != 1) continue;
    out.status = toString(fit.status);
    if (!fit.ok()) return out;
    out.fitted = true;
    const Eigen::Matrix3d r_gt = gt->T_cam_box.linear();
    out.t_err = (fit.cuboid.position - gt->T_cam_box.translation()).norm();
    out.r_err_deg = rotationErrorDeg(fit.cuboid.rotation, r_gt, gt->dimensions);
    const Eigen::Vector3d n = fit.rectangles.front().normal;
    out.face_ok = dominantAxis(fit.cuboid.rotation.transpose() * n) == dominantAxis(r_gt.transpose() * n);
    out.partial = fit.cuboid.partial;
    out.faces_used = fit.cuboid.faces_used;
  }
  return out;
}

/// \brief Median of a list (0 for an empty one).
inline double median(std::vector<double> v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace sim_eval
}  // namespace core
}  // namespace substation_perception
