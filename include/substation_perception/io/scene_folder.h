/// \file
/// \brief Scene folders (recorded frames for fit_scene, tests and benchmarks; format in ARCHITECTURE.md):
/// cloud.pcd (or depth.png: 16-bit millimetres, 0 = invalid, in the pixel grid of camera_info.yaml's K, with an
/// optional color.png), labels.png, instances.yaml, camera_info.yaml and optional gt.yaml, read into one owning
/// struct that hands out zero-copy views, and written back (e.g. simulated frames).
#pragma once

#include "substation_perception/common/camera_model.h"
#include "substation_perception/common/cloud_view.h"
#include "substation_perception/common/detection.h"
#include "substation_perception/common/ground_truth_box.h"

#include <Eigen/StdVector>

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief One recorded frame. Owns the buffers; cloud() and labelView() point into them.
struct SceneFolder
{
  std::string path;  ///< folder as given
  std::string name;  ///< its last path component (the "scene" field of fit_scene)
  int width = 0;
  int height = 0;
  std::vector<float> points;  ///< 4 floats per pixel: x, y, z (NaN = invalid), rgb packed as PCL does
  /// depth.png's millimetres (0 = invalid) when the folder has no cloud.pcd; points then holds the same depths
  /// back-projected with K, and the rgb of color.png when there is one.
  std::vector<std::uint16_t> depth_mm;
  bool has_colour = false;             ///< points' rgb is the scene's (cloud.pcd's rgb field, or color.png)
  std::vector<std::uint16_t> labels;   ///< 0 = background, k = instance k
  std::vector<Detection2D> instances;  ///< from instances.yaml (no ROIs)
  CameraIntrinsics camera;             ///< from camera_info.yaml (K; distortion ignored: clouds are rectified)
  /// gt.yaml when present: instance_id, class_name, dimensions, T_cam_box (T_map_box = T_cam_box).
  std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>> ground_truth;

  /// \brief View of points (x, y, z at offsets 0, 4, 8; point_step 16), or of depth.png with K when the folder
  /// has one (read in place, as a driver's depth image).
  CloudView cloud() const;
  /// \brief View of labels (mono16).
  LabelView labelView() const;
  /// \brief The ground truth of an id, or nullptr.
  const GroundTruthBox* truth(std::uint16_t id) const;
};

/// \brief Reads a scene folder (cloud.pcd, or depth.png when there is no cloud.pcd). Throws ConfigError whose field
/// is the offending file's path and whose problem says what is wrong (missing, unreadable, not organized, size
/// differs from cloud.pcd, ...).
SceneFolder readSceneFolder(const std::string& directory);

/// \brief Writes a scene folder (creating the directory). `note` becomes the header comment of
/// instances.yaml (where the frame came from). gt.yaml is written when ground_truth is not empty.
/// Throws ConfigError naming the file that could not be written.
void writeSceneFolder(const std::string& directory, const SceneFolder& scene, const std::string& note = "");

}  // namespace core
}  // namespace substation_perception
