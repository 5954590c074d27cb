/// \file
/// \brief A simulated substation scene (floor, walls, enclosures, clutter, camera path), read from YAML.
///
/// Map frame: REP-103, z up, floor at z = floor.height. See doc/simulated_camera.md for the YAML format.
#pragma once

#include "substation_perception/io/catalog.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
enum class ShapeType
{
  kBox,
  kCylinder
};

/// \brief One solid in the scene. Catalog enclosures have instance_id > 0; clutter and walls have 0.
/// Equipment (transformers, breakers... for BoxDepth, not catalog boxes) has instance_id > 0 and equipment = true.
struct SceneObject
{
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  std::string name;        ///< unique, e.g. "cabinet_3" (auto-generated when not given)
  std::string class_name;  ///< catalog class for enclosures; "clutter" / "wall" otherwise
  ShapeType shape = ShapeType::kBox;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Ones();            ///< box: [x, y, z]; cylinder: [2r, 2r, height]
  Eigen::Isometry3d T_map_object = Eigen::Isometry3d::Identity();  ///< pose of the centre; cylinder axis = local z
  Eigen::Vector3f color = Eigen::Vector3f(0.7f, 0.7f, 0.7f);       ///< linear RGB in [0, 1]
  std::uint16_t instance_id = 0;                                   ///< label value; 0 = not segmented
  bool equipment = false;  ///< an `equipment:` entry: labelled, but not a catalog enclosure (equipment.h)
};

/// \brief A camera keyframe: position of the optical centre in map and body yaw/pitch/roll.
///
/// Body frame: x forward, y left, z up; yaw about map z (0 = looking along +x), pitch positive
/// looking down, roll about the viewing axis. The published pose is the REP-103 optical frame.
struct CameraKeyframe
{
  double t = 0.0;  ///< seconds from the start of the path
  Eigen::Vector3d position = Eigen::Vector3d(0, 0, 1.2);
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

/// \brief Piecewise-linear (slerp for rotation) camera path; loops by default.
struct CameraPath
{
  std::vector<CameraKeyframe> keyframes;
  bool loop = true;

  double duration() const;
  /// \brief T_map_optical at time t (seconds); wraps when loop, clamps otherwise.
  Eigen::Isometry3d poseAt(double t) const;
};

/// \brief T_map_optical from a keyframe (helper for tests and tools).
Eigen::Isometry3d opticalPose(const CameraKeyframe& keyframe);

struct Scene
{
  std::string frame_id = "map";
  bool has_floor = true;
  double floor_height = 0.0;
  Eigen::Vector3f floor_color = Eigen::Vector3f(0.45f, 0.45f, 0.42f);
  Catalog catalog;  ///< classes the enclosures use (inline or from catalog_file)
  std::vector<SceneObject, Eigen::aligned_allocator<SceneObject>> objects;  ///< walls, enclosures, clutter
  CameraPath camera_path;

  /// \brief Objects with instance_id > 0 that are not equipment (the segmented catalog enclosures).
  std::vector<const SceneObject*> enclosures() const;
};

/// \brief Reads a scene file; throws ConfigError naming the file and the bad field
/// (e.g. "enclosures[2].class: unknown class 'foo'"). A relative catalog_file is resolved
/// against the scene file's folder.
Scene loadScene(const std::string& path);

/// \brief Parses scene YAML text; base_dir resolves a relative catalog_file.
Scene parseScene(const std::string& yaml_text, const std::string& base_dir = ".");

}  // namespace core
}  // namespace substation_perception
