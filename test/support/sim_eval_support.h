/// \file
/// \brief Test/benchmark support: renders simulated views of catalog boxes (scenes built in code) with
/// helper-1's SceneRenderer and scores the cuboid chain against the ground truth, modulo box symmetries.
/// Shared by test_sim_accuracy.cpp and bench/eval_accuracy.cpp.
#pragma once

#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/chain/cuboid_tracks.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"
#include "substation_perception/sim/segmentation.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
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
  double centre_height = 1.3;  ///< box centre above the floor (boxes float: every face can be seen)
  double range = 2.0;
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  double roll_deg = 0.0;
  /// Aim the camera this many degrees off the box centre (to cut the box at the image border).
  double aim_off_yaw_deg = 0.0, aim_off_pitch_deg = 0.0;
  int neighbours = 0;  ///< 0, or 2 boxes of the same class left and right of it
  double gap_m = 0.02;
  bool occluder = false;  ///< a vertical pole between camera and box, off-centre
  /// > 0: instead of the pole, a vertical panel halfway to the camera that hides about this share of the face's
  /// width from one side (hard categories; the share actually hidden is measured, ViewResult::hidden_share).
  double hide_share = 0.0;
  int hide_side = 1;  ///< +1: the panel comes in from the camera's right, -1 from its left
  SegmentationDegradation degradation;
  std::uint64_t seed = 1;
};

/// \brief How the chain did on one ground-truth box of a frame.
struct ViewResult
{
  bool rendered = false;  ///< the box was in the image with at least min pixels
  bool fitted = false;    ///< the chain returned a pose
  std::uint16_t id = 0;
  std::string class_name;
  std::string status;
  double range = 0.0;          ///< camera to box centre (m)
  double t_err = 0.0;          ///< |t_est - t_gt| (m)
  double r_err_deg = 0.0;      ///< rotation error modulo the box symmetries
  bool face_ok = false;        ///< the dominant face was matched to the right catalog face
  bool partial = false;        ///< the chain flagged the result partial
  bool ambiguous = false;      ///< the chain flagged its face ambiguous
  bool cut_by_border = false;  ///< ground truth: the box is cut by the image border
  int faces_used = 0;
  int visible_pixels = 0;
  double chain_ms = 0.0;      ///< the whole frame's fitCuboids call
  double hidden_share = 0.0;  ///< occluded share of the box's pixels (views with an occluder)
  /// Mahalanobis distances of the position and rotation errors under the reported covariance (camera frame;
  /// rotation error as the rotation vector of R_est S R_gt^T, S the closest box symmetry).
  double t_mahalanobis = 0.0, r_mahalanobis = 0.0;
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
inline double rotationErrorDeg(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth,
                               const Eigen::Vector3d& dims)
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
  const auto addBox = [&](const Eigen::Vector3d& at, std::uint16_t id, const Eigen::Vector3f& color)
  {
    SceneObject o;
    o.name = spec.class_name + "_" + std::to_string(id);
    o.class_name = spec.class_name;
    o.dimensions = dims;
    o.T_map_object = poseYaw(at, spec.box_yaw_deg);
    o.color = color;
    o.instance_id = id;
    scene.objects.push_back(o);
  };
  addBox(centre, 1, Eigen::Vector3f(0.75f, 0.75f, 0.72f));
  const Eigen::Vector3d along = poseYaw(Eigen::Vector3d::Zero(), spec.box_yaw_deg).linear() * Eigen::Vector3d::UnitX();
  if (spec.neighbours > 0)
  {
    addBox(centre + (dims.x() + spec.gap_m) * along, 2, Eigen::Vector3f(0.7f, 0.72f, 0.7f));
    addBox(centre - (dims.x() + spec.gap_m) * along, 3, Eigen::Vector3f(0.72f, 0.7f, 0.7f));
  }
  // The camera: around the front normal (-y of the box) by azimuth, above the centre by elevation.
  const double yaw = (spec.box_yaw_deg - 90.0 + spec.azimuth_deg) * M_PI / 180.0;
  const double el = spec.elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d dir(std::cos(el) * std::cos(yaw), std::cos(el) * std::sin(yaw), std::sin(el));
  const Eigen::Vector3d cam = centre + spec.range * dir;
  if (spec.occluder)
  {
    // A vertical pole 40 % of the way to the camera, offset sideways so it hides part of the face.
    SceneObject pole;
    pole.name = "pole";
    pole.class_name = "clutter";
    pole.shape = ShapeType::kCylinder;
    pole.dimensions = Eigen::Vector3d(0.12, 0.12, 4.0);
    const Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d at = centre + 0.4 * spec.range * dir + 0.25 * dims.x() * side;
    pole.T_map_object = poseYaw(Eigen::Vector3d(at.x(), at.y(), 2.0), 0.0);
    scene.objects.push_back(pole);
  }
  if (spec.hide_share > 0.0)
  {
    // A panel halfway to the camera looks twice its width: half the box's visible width, shifted so that it
    // covers hide_share of it from one side. Its inner edge is where the box goes on behind it.
    const Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ()).normalized();  // the camera's left
    const double a = 0.5;                                                           // of the way to the camera
    const double visible_w = std::abs(dims.x() * std::cos((spec.azimuth_deg) * M_PI / 180.0)) +
                             std::abs(dims.y() * std::sin((spec.azimuth_deg) * M_PI / 180.0));
    const double w = visible_w * (1.0 - a);
    const double offset = (1.0 - spec.hide_share) * visible_w * (1.0 - a);
    SceneObject panel;
    panel.name = "panel";
    panel.class_name = "clutter";
    panel.dimensions = Eigen::Vector3d(w, 0.03, 4.0);
    const Eigen::Vector3d at = centre + a * spec.range * dir - spec.hide_side * offset * side;
    panel.T_map_object =
        poseYaw(Eigen::Vector3d(at.x(), at.y(), 2.0), std::atan2(dir.y(), dir.x()) * 180.0 / M_PI + 90.0);
    scene.objects.push_back(panel);
  }
  T_map_cam = opticalPose(lookAt(cam, centre, spec.roll_deg, spec.aim_off_yaw_deg, spec.aim_off_pitch_deg));
  return scene;
}

/// \brief Scores a frame's fit against every ground-truth box with at least min_pixels pixels (fits are matched
/// to boxes by instance id).
inline std::vector<ViewResult> scoreFit(
    const FrameFit& fit, const std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>>& truth,
    int min_pixels)
{
  std::vector<ViewResult> out;
  for (const GroundTruthBox& gt : truth)
  {
    if (gt.visible_pixels < min_pixels) continue;
    ViewResult r;
    r.rendered = true;
    r.id = gt.instance_id;
    r.class_name = gt.class_name;
    r.visible_pixels = gt.visible_pixels;
    r.cut_by_border = gt.cut_by_border;
    r.range = gt.T_cam_box.translation().norm();
    r.chain_ms = fit.total_ms;
    r.status = "not_detected";
    for (const InstanceFit& f : fit.instances)
    {
      if (f.id != gt.instance_id) continue;
      r.status = toString(f.status);
      if (!f.ok()) break;
      r.fitted = true;
      const Eigen::Matrix3d r_gt = gt.T_cam_box.linear();
      const Eigen::Vector3d dt = f.cuboid.position - gt.T_cam_box.translation();
      r.t_err = dt.norm();
      r.r_err_deg = rotationErrorDeg(f.cuboid.rotation, r_gt, gt.dimensions);
      Eigen::Matrix3d ct, cr;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
        {
          ct(i, j) = f.cuboid.covariance[i * 6 + j];
          cr(i, j) = f.cuboid.covariance[(i + 3) * 6 + j + 3];
        }
      r.t_mahalanobis = std::sqrt(dt.dot(ct.ldlt().solve(dt)));
      r.r_mahalanobis = 1e9;
      for (const Eigen::Matrix3d& sym : boxSymmetries(gt.dimensions, 1e-9))
      {
        const Eigen::AngleAxisd aa(Eigen::Matrix3d(f.cuboid.rotation * sym * r_gt.transpose()));
        const Eigen::Vector3d dr = aa.angle() * aa.axis();
        r.r_mahalanobis = std::min(r.r_mahalanobis, std::sqrt(dr.dot(cr.ldlt().solve(dr))));
      }
      const Eigen::Vector3d normal = f.rectangles.front().normal;
      r.face_ok = dominantAxis(f.cuboid.rotation.transpose() * normal) == dominantAxis(r_gt.transpose() * normal);
      r.partial = f.cuboid.partial;
      r.ambiguous = f.cuboid.ambiguous;
      r.faces_used = f.cuboid.faces_used;
    }
    out.push_back(r);
  }
  return out;
}

/// \brief One frame rendered and fitted by the chain (the simulator's segmentation, degraded as asked), with its
/// ground truth.
inline FrameFit renderAndFit(const SceneRenderer& renderer, const Eigen::Isometry3d& T_map_cam, std::uint64_t frame,
                             const SegmentationDegradation& degradation, const Catalog& catalog,
                             const CuboidPipelineConfig& config,
                             std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>>& truth)
{
  const CameraIntrinsics& camera = renderer.intrinsics();
  const int n = camera.width * camera.height;
  std::vector<float> points(4 * static_cast<std::size_t>(n));
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(n));
  FrameBuffers buffers;
  buffers.points = points.data();
  buffers.labels = labels.data();
  renderer.render(T_map_cam, frame, buffers);
  truth = renderer.groundTruth(T_map_cam, labels.data());
  const std::vector<Detection2D> detections =
      makeSegmentation(labels.data(), camera.width, camera.height, truth, degradation, catalog, frame, frame);
  return fitCuboids(CloudView::packedXyz(points.data(), camera.width, camera.height),
                    LabelView::mono16(labels.data(), camera.width, camera.height), detections, catalog, config);
}

/// \brief Fits one rendered frame and scores every ground-truth box with at least min_pixels pixels.
inline std::vector<ViewResult> scoreFrame(const SceneRenderer& renderer, const Eigen::Isometry3d& T_map_cam,
                                          std::uint64_t frame, const SegmentationDegradation& degradation,
                                          const Catalog& catalog, const CuboidPipelineConfig& config,
                                          int min_pixels = 400)
{
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> truth;
  const FrameFit fit = renderAndFit(renderer, T_map_cam, frame, degradation, catalog, config, truth);
  return scoreFit(fit, truth, min_pixels);
}

/// \brief A view rendered and fitted: the frame's fit, its ground truth, the camera pose and the config used (up
/// from the camera pose, as tf gives it, when upright).
struct FittedView
{
  FrameFit fit;
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> truth;
  Eigen::Isometry3d T_map_cam = Eigen::Isometry3d::Identity();
  CuboidPipelineConfig config;
};

inline FittedView fitView(const ViewSpec& spec, const Catalog& catalog, const CuboidPipelineConfig& config,
                          const CameraIntrinsics& camera, const DepthNoiseModel& noise)
{
  FittedView out;
  const Scene scene = buildScene(spec, catalog, out.T_map_cam);
  const SceneRenderer renderer(scene, camera, noise, spec.seed);
  out.config = config;
  if (out.config.cuboid_pose.upright)
    out.config.cuboid_pose.up = out.T_map_cam.linear().transpose() * Eigen::Vector3d::UnitZ();  // tf's up
  out.fit = renderAndFit(renderer, out.T_map_cam, spec.seed, spec.degradation, catalog, out.config, out.truth);
  return out;
}

/// \brief Box 1's result of a fitted view (rendered = false when it has too few pixels), with the share of its
/// pixels that the view's occluder hides (from a render without it).
inline ViewResult resultOf(const FittedView& view, const ViewSpec& spec, const Catalog& catalog,
                           const CameraIntrinsics& camera, const DepthNoiseModel& noise, int min_pixels)
{
  for (ViewResult r : scoreFit(view.fit, view.truth, min_pixels))
  {
    if (r.id != 1) continue;
    if (spec.occluder || spec.hide_share > 0.0)
    {
      ViewSpec clear = spec;
      clear.occluder = false;
      clear.hide_share = 0.0;
      Eigen::Isometry3d T;
      const SceneRenderer unoccluded(buildScene(clear, catalog, T), camera, noise, spec.seed);
      std::vector<std::uint16_t> labels(static_cast<std::size_t>(camera.width) * camera.height);
      FrameBuffers buffers;
      buffers.labels = labels.data();
      unoccluded.render(T, spec.seed, buffers);
      const int all = static_cast<int>(std::count(labels.begin(), labels.end(), std::uint16_t{1}));
      r.hidden_share = all > 0 ? 1.0 - static_cast<double>(r.visible_pixels) / all : 0.0;
    }
    return r;
  }
  return ViewResult();
}

/// \brief Renders a view and fits it; scores box 1 (rendered = false when it has too few pixels).
inline ViewResult evaluateView(const ViewSpec& spec, const Catalog& catalog, const CuboidPipelineConfig& config,
                               const CameraIntrinsics& camera = CameraIntrinsics(),
                               const DepthNoiseModel& noise = DepthNoiseModel(), int min_pixels = 400)
{
  return resultOf(fitView(spec, catalog, config, camera, noise), spec, catalog, camera, noise, min_pixels);
}

/// \brief The same view after an earlier frame of the same box (`before`: the robot's previous view of it): box 1's
/// cuboid there, turned into this view's camera frame as tf would turn it, is what CuboidPose's track gives this
/// frame (the reference, decided as that fit was); this frame's rectangles are then posed with it, as the CuboidPose
/// nodelet does. The result is this frame's, scored as evaluateView's (hidden_share included).
inline ViewResult evaluateAfter(const ViewSpec& before, const ViewSpec& spec, const Catalog& catalog,
                                const CuboidPipelineConfig& config, const CameraIntrinsics& camera = CameraIntrinsics(),
                                const DepthNoiseModel& noise = DepthNoiseModel(), int min_pixels = 400)
{
  FittedView earlier = fitView(before, catalog, config, camera, noise);
  FittedView now = fitView(spec, catalog, config, camera, noise);
  CuboidTracks tracks;  // in the map frame, as with ~up_frame
  for (FittedView* v : {&earlier, &now})
    for (InstanceFit& f : v->fit.instances)
    {
      if (f.id != 1 || !f.ok()) continue;
      const Eigen::Matrix3d R_cam_map = v->T_map_cam.linear().transpose();
      f.cuboid = tracks.estimate(f.id, f.class_name, v == &earlier ? 0.0 : 0.1, f.rectangles,
                                 catalog.find(f.class_name), v->config.cuboid_pose, &R_cam_map);
    }
  return resultOf(now, spec, catalog, camera, noise, min_pixels);
}

/// \brief The earlier view evaluateAfter() gives a view of the harder set: the box whole in the image (the camera
/// turned onto it) for one cut by the border, the panel not yet in front for an occluded one, 1 m nearer for a
/// near-cubic one; its own noise.
inline ViewSpec earlierView(const ViewSpec& spec, bool nearer)
{
  ViewSpec v = spec;
  if (nearer) v.range = std::max(1.0, spec.range - 1.0);
  v.seed = spec.seed + 7777777;
  v.aim_off_yaw_deg = 0.0;
  v.aim_off_pitch_deg = 0.0;
  v.hide_share = 0.0;
  v.occluder = false;
  return v;
}

/// \brief View categories of the accuracy evaluation (see makeView).
enum class Category
{
  kFullyVisible,  ///< one face seen nearly head-on (front, side, back or top), whole box in the image
  kAdjacent,      ///< the front face, with a box of its class 1-3 cm to either side, masks dilated 2 px
  kCorner,        ///< seen on its corner: 2 or 3 faces
  kPartial,       ///< cut by the image border or behind a pole
  kDegradedMask,  ///< fully visible, but the mask eroded, dilated or shifted by a few pixels
  // The harder set of issue 14, closer to substation work (success within 1 % of range and 2 deg):
  kFar,          ///< one face nearly head-on at 4-6 m
  kOblique,      ///< a face seen at 40-70 deg from its normal
  kOccluded,     ///< a panel in front hides 20-60 % of the face (views outside that share are skipped)
  kCutByBorder,  ///< 20-60 % of the box outside the image
  kAdjacentRow,  ///< in a row of its class 0.5-3 cm apart, seen at up to 35 deg, masks dilated 2 px
  kNearCubic,    ///< small boxes whose sides are within 15 % of each other (the near-cubic classes)
  kNetworkMask,  ///< fully visible, the mask dilated or eroded 1-4 px and shifted 1-3 px, as a network's
};

/// \brief The categories of the harder set.
inline std::vector<Category> hardCategories()
{
  return {Category::kFullyVisible, Category::kAdjacentRow, Category::kCorner,
          Category::kOblique,      Category::kFar,         Category::kNearCubic,
          Category::kOccluded,     Category::kCutByBorder, Category::kNetworkMask};
}

/// \brief Categories whose views must show the whole box (a view cut by the border is skipped).
inline bool wholeViewCategory(Category c)
{
  return c != Category::kPartial && c != Category::kCutByBorder;
}

/// \brief Two small near-cubic classes (sides within 15 %), added to a catalog for kNearCubic.
inline Catalog withNearCubicClasses(Catalog catalog)
{
  catalog.add("terminal_box_cubic", Eigen::Vector3d(0.30, 0.28, 0.265));
  catalog.add("meter_box_cubic", Eigen::Vector3d(0.40, 0.37, 0.35));
  return catalog;
}

inline bool nearCubicClass(const std::string& name)
{
  return name == "terminal_box_cubic" || name == "meter_box_cubic";
}

inline const char* categoryName(Category c)
{
  switch (c)
  {
    case Category::kFullyVisible:
      return "fully visible";
    case Category::kAdjacent:
      return "adjacent boxes";
    case Category::kCorner:
      return "corner (2-3 faces)";
    case Category::kPartial:
      return "partial view";
    case Category::kDegradedMask:
      return "eroded/shifted mask";
    case Category::kFar:
      return "far (4-6 m)";
    case Category::kOblique:
      return "oblique (40-70 deg)";
    case Category::kOccluded:
      return "occluded 20-60 %";
    case Category::kCutByBorder:
      return "cut by the border";
    case Category::kAdjacentRow:
      return "adjacent row";
    case Category::kNearCubic:
      return "near-cubic small";
    case Category::kNetworkMask:
      return "network-like mask";
  }
  return "?";
}

/// \brief Smallest range at which the whole box fits into the image with a margin, seen from azimuth 0.
inline double fitRange(const Eigen::Vector3d& dims, const CameraIntrinsics& camera, double margin = 1.2)
{
  const double half_h = std::atan(0.5 * camera.height / camera.fy), half_w = std::atan(0.5 * camera.width / camera.fx);
  const double r = std::max(0.5 * dims.z() / std::tan(half_h), 0.5 * dims.norm() / std::tan(half_w));
  return margin * r + 0.5 * dims.y();
}

/// \brief The i-th view of a category for a class: deterministic from (seed), spread over ranges,
/// faces and angles. min_range / max_range bound the range (0: the class's fit range .. +1.5 m).
inline ViewSpec makeView(Category category, const std::string& class_name, const Catalog& catalog, std::uint64_t seed,
                         double max_range = 0.0)
{
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> u01(0.0, 1.0), u11(-1.0, 1.0);
  const Eigen::Vector3d dims = catalog.dimensions(class_name);
  const CameraIntrinsics camera;
  ViewSpec v;
  v.class_name = class_name;
  v.seed = seed;
  v.box_yaw_deg = 360.0 * u01(rng);
  v.roll_deg = 3.0 * u11(rng);
  const double r0 = std::max(1.0, fitRange(dims, camera));
  const double r1 = max_range > 0.0 ? std::max(r0, max_range) : r0 + 1.5;
  v.range = r0 + (r1 - r0) * u01(rng);
  v.centre_height = std::max(0.5 * dims.z() + 0.05, 1.3);
  const int face = static_cast<int>(4.0 * u01(rng));  // front, side, back, top
  switch (category)
  {
    case Category::kFullyVisible:
    case Category::kAdjacent:
    case Category::kDegradedMask:
      if (category != Category::kAdjacent && face == 3)
      {
        v.elevation_deg = 78.0 + 8.0 * u01(rng);  // from above
        v.azimuth_deg = 360.0 * u01(rng);
      }
      else
      {
        v.azimuth_deg = (category == Category::kAdjacent ? 0.0 : 90.0 * face) + 10.0 * u11(rng);
        v.elevation_deg = 8.0 * u11(rng);
      }
      if (category == Category::kAdjacent)
      {
        // A segmenter's masks bleed a little: 2 px onto the neighbours 1-3 cm away.
        v.degradation.dilate_px = 2;
        v.neighbours = 2;
        v.gap_m = 0.01 + 0.02 * u01(rng);
        v.range = std::max(v.range, fitRange(Eigen::Vector3d(3.0 * dims.x(), dims.y(), dims.z()), camera, 1.0));
      }
      if (category == Category::kDegradedMask)
      {
        const int kind = static_cast<int>(3.0 * u01(rng));
        v.degradation.erode_px = kind == 0 ? 4 : 0;
        v.degradation.dilate_px = kind == 1 ? 3 : 0;
        v.degradation.shift_u_px = kind == 2 ? 4 : 0;
        v.degradation.shift_v_px = kind == 2 ? -3 : 0;
      }
      break;
    case Category::kCorner:
      v.azimuth_deg = 45.0 + 90.0 * face + 12.0 * u11(rng);
      v.elevation_deg = u01(rng) < 0.5 ? 4.0 * u11(rng) : 20.0 + 20.0 * u01(rng);
      break;
    case Category::kPartial:
      v.azimuth_deg = 90.0 * face + 10.0 * u11(rng);
      if (face == 3) v.azimuth_deg = 20.0 * u11(rng);
      v.elevation_deg = 8.0 * u11(rng);
      if (u01(rng) < 0.5)
      {
        v.occluder = true;
      }
      else
      {
        // Aim past the box so that 20-60 % of it falls outside the image.
        const double half_w = std::atan(0.5 * camera.width / camera.fx) * 180.0 / M_PI;
        v.aim_off_yaw_deg = (u01(rng) < 0.5 ? -1.0 : 1.0) * half_w * (0.9 + 0.4 * u01(rng));
      }
      break;
    case Category::kFar:
    case Category::kNearCubic:
    case Category::kNetworkMask:
    case Category::kOccluded:
    case Category::kCutByBorder:
    {
      const int f3 = face % 3;  // front, side or back: a robot sees few tops
      v.azimuth_deg = 90.0 * f3 + 10.0 * u11(rng);
      v.elevation_deg = 8.0 * u11(rng);
      if (category == Category::kFar) v.range = 4.0 + 2.0 * u01(rng);
      if (category == Category::kNearCubic) v.range = r0 + (4.0 - r0) * u01(rng);
      if (category == Category::kNetworkMask)
      {
        const int px = 1 + static_cast<int>(4.0 * u01(rng));  // 1-4
        (u01(rng) < 0.5 ? v.degradation.dilate_px : v.degradation.erode_px) = px;
        const double a = 2.0 * M_PI * u01(rng), shift = 1.0 + 2.0 * u01(rng);  // 1-3 px
        v.degradation.shift_u_px = static_cast<int>(std::lround(shift * std::cos(a)));
        v.degradation.shift_v_px = static_cast<int>(std::lround(shift * std::sin(a)));
      }
      if (category == Category::kOccluded)
      {
        v.hide_share = 0.15 + 0.5 * u01(rng);
        v.hide_side = u01(rng) < 0.5 ? -1 : 1;
      }
      if (category == Category::kCutByBorder)
      {
        // Aim past the box so that the border cuts it (which share is outside depends on the range).
        const double half_w = std::atan(0.5 * camera.width / camera.fx) * 180.0 / M_PI;
        const double box_half = std::atan(0.5 * dims.x() / v.range) * 180.0 / M_PI;
        v.aim_off_yaw_deg = (u01(rng) < 0.5 ? -1.0 : 1.0) * (half_w + box_half * (0.2 + 1.2 * u01(rng) - 1.0));
      }
      break;
    }
    case Category::kOblique:
      v.azimuth_deg = 90.0 * (face % 3) + (u01(rng) < 0.5 ? -1.0 : 1.0) * (40.0 + 30.0 * u01(rng));
      v.elevation_deg = 8.0 * u11(rng);
      break;
    case Category::kAdjacentRow:
      v.degradation.dilate_px = 2;
      v.neighbours = 2;
      v.gap_m = 0.005 + 0.025 * u01(rng);
      v.azimuth_deg = 35.0 * u11(rng);
      v.elevation_deg = 8.0 * u11(rng);
      break;
  }
  return v;
}

/// \brief Median of a list (0 for an empty one).
inline double median(std::vector<double> v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// \brief Percentile (0-1) of a list (0 for an empty one).
inline double percentile(std::vector<double> v, double q)
{
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

/// \brief A fit succeeds when it names the right face and is within 2 % of the range and 2 degrees.
inline bool succeeded(const ViewResult& r)
{
  return r.fitted && r.face_ok && r.t_err <= 0.02 * r.range && r.r_err_deg <= 2.0;
}

/// \brief Issue 14's stricter success: the right face, within 1 % of the range and 2 degrees.
inline bool succeededStrict(const ViewResult& r)
{
  return r.fitted && r.face_ok && r.t_err <= 0.01 * r.range && r.r_err_deg <= 2.0;
}

/// \brief Figures of a set of views.
struct Summary
{
  int views = 0, fitted = 0, face_ok = 0, success = 0, partial = 0;
  int strict = 0;                           ///< succeededStrict
  int wrong_face_unflagged = 0;             ///< a wrong face reported as whole and not ambiguous
  int ambiguous = 0;                        ///< fits flagged ambiguous
  std::vector<double> t, t_rel, r, t_near;  ///< errors of the fitted views; t_near: range <= 2 m
  std::vector<double> t_maha, r_maha;       ///< Mahalanobis distances of the errors (right faces only)
  std::vector<double> ms;

  void add(const ViewResult& v)
  {
    if (!v.rendered) return;
    ++views;
    ms.push_back(v.chain_ms);
    if (!v.fitted) return;
    ++fitted;
    face_ok += v.face_ok ? 1 : 0;
    success += succeeded(v) ? 1 : 0;
    strict += succeededStrict(v) ? 1 : 0;
    partial += v.partial ? 1 : 0;
    wrong_face_unflagged += !v.face_ok && !v.partial && !v.ambiguous ? 1 : 0;
    ambiguous += v.ambiguous ? 1 : 0;
    if (v.face_ok)
    {
      t_maha.push_back(v.t_mahalanobis);
      r_maha.push_back(v.r_mahalanobis);
    }
    t.push_back(v.t_err);
    t_rel.push_back(v.t_err / v.range);
    r.push_back(v.r_err_deg);
    if (v.range <= 2.0) t_near.push_back(v.t_err);
  }
  double faceRate() const { return fitted > 0 ? static_cast<double>(face_ok) / fitted : 0.0; }
  double successRate() const { return views > 0 ? static_cast<double>(success) / views : 0.0; }
  double strictRate() const { return views > 0 ? static_cast<double>(strict) / views : 0.0; }
  /// Share of right-face fits whose error lies within the reported "2 sigma" (Mahalanobis <= 2.83, the 3-D
  /// distance a Gaussian error stays within as often as a 1-D one within 2 sigma: 95.4 %).
  static double coverage(const std::vector<double>& d)
  {
    if (d.empty()) return 0.0;
    return static_cast<double>(std::count_if(d.begin(), d.end(), [](double x) { return x <= 2.83; })) / d.size();
  }
  /// How many times too large the covariance is on the median: a calibrated 3-D Gaussian's median Mahalanobis
  /// distance is 1.54; > 1 too large, < 1 too small.
  static double inflation(const std::vector<double>& d)
  {
    const double m = median(d);
    return m > 0.0 ? 1.54 / m : 0.0;
  }
};

}  // namespace sim_eval
}  // namespace core
}  // namespace substation_perception
