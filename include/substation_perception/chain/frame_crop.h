/// \file
/// \brief MaskCrop for every detection of a frame: the frame-level checks (cloud and label image usable
/// and of one size), duplicated ids, one label scan for all regions, the catalog depth gate.
/// The MaskCrop nodelet and fitCuboids() share it.
#pragma once

#include "substation_perception/chain/fit_status.h"
#include "substation_perception/chain/mask_crop.h"
#include "substation_perception/common/cloud_view.h"
#include "substation_perception/common/detection.h"
#include "substation_perception/io/catalog.h"

#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief The segments of one frame, in detection order (one per detection, failed ones empty).
struct FrameCrop
{
  FitStatus status = FitStatus::kOk;  ///< not kOk when the whole frame is unusable
  std::string message;
  std::vector<MaskCropResult> segments;
  double regions_ms = 0.0;  ///< time of the one label-image scan (0 when every detection had an ROI)
};

/// \brief Options of the frame-level crop.
struct FrameCropOptions
{
  /// Use a detection's ROI as the search window of its mask instead of one scan of the label image.
  /// The ROI must enclose the mask.
  bool use_detection_roi = true;
  /// Limit the depth gate of a catalog class to its box diagonal (MaskCropConfig::max_depth_spread_m).
  bool gate_by_catalog = true;
};

/// \brief The depth-gate config of one class: config with max_depth_spread_m limited to the box diagonal.
MaskCropConfig gateForClass(const MaskCropConfig& config, const Eigen::Vector3d* dimensions,
                            const FrameCropOptions& options);

/// \brief Crops every detection. Never throws for bad input (each failed segment says why); throws
/// ConfigError for an invalid config.
FrameCrop cropFrame(const CloudView& cloud, const LabelView& labels, const std::vector<Detection2D>& detections,
                    const Catalog& catalog, const MaskCropConfig& config, const FrameCropOptions& options);

}  // namespace core
}  // namespace substation_perception
