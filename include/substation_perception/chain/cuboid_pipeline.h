/// \file
/// \brief The whole cuboid-fitting chain for one frame: MaskCrop -> PlaneSegmentation -> AxisSearch ->
/// CuboidPose per detected instance, with per-stage timings. The FitCuboids service and fit_scene call
/// fitCuboids(); the stage nodelets call the stages one by one with the same configs.
#pragma once

#include "substation_perception/chain/axis_search.h"
#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/chain/fit_status.h"
#include "substation_perception/chain/frame_crop.h"
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/chain/plane_segmentation.h"
#include "substation_perception/common/cloud_view.h"
#include "substation_perception/common/detection.h"
#include "substation_perception/io/catalog.h"

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Configs of all four stages plus how the chain links them.
struct CuboidPipelineConfig
{
  MaskCropConfig mask_crop;
  PlaneSegmentationConfig plane_segmentation;
  AxisSearchConfig axis_search;  ///< mask_erode_px and point_stride are overwritten from mask_crop
  CuboidPoseConfig cuboid_pose;
  /// FrameCropOptions: use a detection's ROI (roi_width, roi_height > 0) as the search window of its mask
  /// instead of one scan of the label image for all instances (the ROI must enclose the mask) ...
  bool use_detection_roi = true;
  /// ... and limit the depth gate of a catalog class to its box diagonal (MaskCropConfig::max_depth_spread_m).
  bool gate_by_catalog = true;

  /// \brief Empty when every stage config is valid, else "stage: field: problem".
  std::string validate() const;
};

/// \brief Wall time of each stage (milliseconds). MaskCrop runs for the whole frame at once (cropFrame);
/// an instance's mask_crop_ms is the frame's crop time apportioned by its share of the mask pixels.
struct StageTimes
{
  double mask_crop_ms = 0.0;
  double plane_segmentation_ms = 0.0;
  double axis_search_ms = 0.0;
  double cuboid_pose_ms = 0.0;

  double total() const { return mask_crop_ms + plane_segmentation_ms + axis_search_ms + cuboid_pose_ms; }
  StageTimes& operator+=(const StageTimes& o);
};

/// \brief Everything the chain found for one detection; status/message name the first stage that failed.
struct InstanceFit
{
  std::uint16_t id = 0;
  std::string class_name;
  float score = 0.0f;
  FitStatus status = FitStatus::kOk;
  std::string message;  ///< e.g. "mask_crop: all-invalid segment: ..."
  MaskCropResult segment;
  PlaneSegmentationResult planes;
  std::vector<FaceRectangle> rectangles;  ///< one per plane, the dominant face first
  CuboidEstimate cuboid;
  StageTimes times;

  bool ok() const { return status == FitStatus::kOk; }
};

/// \brief The fits of one frame, in the order of the detections.
struct FrameFit
{
  FitStatus status = FitStatus::kOk;  ///< not kOk when the whole frame is unusable (each instance says so too)
  std::string message;
  std::vector<InstanceFit> instances;
  StageTimes times;         ///< summed over the instances
  double regions_ms = 0.0;  ///< the one label-image scan for the ROIs (0 when the detections had ROIs)
  double total_ms = 0.0;    ///< the whole call
};

/// \brief The stages after MaskCrop (PlaneSegmentation, AxisSearch, CuboidPose) for one segment.
/// An unusable segment is passed through (its status becomes the instance's).
InstanceFit fitSegment(const CloudView& cloud, const Detection2D& detection, const MaskCropResult& segment,
                       const Catalog& catalog, const CuboidPipelineConfig& config);

/// \brief Runs the chain for every detection of a frame: cropFrame(), then fitSegment() per instance.
/// Bad frames (unorganized cloud, label image of another size) and bad instances (duplicated or missing
/// id, empty / whole-image mask, all-NaN segment) give a status each; the rest is still fitted; an
/// unknown class gets its face pose only. Throws ConfigError for an invalid config.
FrameFit fitCuboids(const CloudView& cloud, const LabelView& labels, const std::vector<Detection2D>& detections,
                    const Catalog& catalog, const CuboidPipelineConfig& config);

}  // namespace core
}  // namespace substation_perception
