/// \file
/// \brief MaskCrop: the pixels of one instance in a label image -> indices of its valid points in the
/// organized cloud (read in place), after mask erosion and depth gating.
#pragma once

#include "substation_perception/chain/fit_status.h"
#include "substation_perception/common/cloud_view.h"

#include <cstdint>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
/// \brief Parameters of MaskCrop (ROS: ~erode_px, ~min_points, ~depth_gating/...).
struct MaskCropConfig
{
  /// Erosion radius in pixels (square kernel) against mixed pixels and background bleed at the mask
  /// border. The image border itself does not erode a mask (a box cut by the border keeps its edge pixels).
  int erode_px = 2;
  /// Fewer valid points than this after gating -> kTooFewPoints.
  int min_points = 50;
  /// Keep the pixels of every s-th row and column only, s a power of two up to `stride`: s doubles while
  /// the mask would still give stride_min_pixels points or more (a 7k-28k pixel mask: s = 2, 28k-112k:
  /// s = 4), so a segment keeps at most ~stride_min_pixels points. Big segments dominate the chain's time
  /// and lose little: their faces still have thousands of points and ~70 edge pixels per side (the
  /// figures of bench/eval_accuracy at stride 1, 2 and 4 are in doc/cuboid_fitting.md); small ones cost
  /// little and need every point (a 0.3 m box at 3-4 m). 1: always every pixel. AxisSearch reads the
  /// stride off the indices.
  int stride = 4;
  int stride_min_pixels = 7000;
  /// Depth gating: keep the depth cluster around the dominant depth (the mode of a z histogram) and
  /// drop what is separated from it by an empty depth gap (background seen through the mask, a
  /// neighbour box behind or in front). The gap that separates grows with z because depth noise does.
  bool depth_gating = true;
  double depth_bin_rel = 0.005;    ///< histogram bin width, relative to the median z (0.5 %: 5 mm at 1 m)
  double depth_bin_min_m = 0.002;  ///< lower bound of the bin width
  double depth_gap_m = 0.03;       ///< a gap in depth at least max(depth_gap_m, depth_gap_rel * z) separates
  double depth_gap_rel = 0.02;
  /// Points farther than this from the dominant depth (either side) are dropped even without a gap
  /// (<= 0: no limit). The pipeline sets it from the catalog box diagonal when the class is known.
  double max_depth_spread_m = 0.0;

  /// \brief Empty when valid, else "field: problem".
  std::string validate() const;
};

/// \brief Bounding box and pixel count of one label id (inclusive pixel bounds).
struct LabelRegion
{
  int pixels = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;

  bool empty() const { return pixels == 0; }
};

/// \brief The segment of one instance. Maps onto the Segment message: indices + bookkeeping.
struct MaskCropResult
{
  FitStatus status = FitStatus::kOk;
  std::string message;          ///< what went wrong, empty on success
  std::vector<int> indices;     ///< organized indices (v * width + u) of the kept points, ascending
  int mask_pixels = 0;          ///< pixels of the id in the label image
  int eroded_pixels = 0;        ///< mask pixels left after erosion
  int valid_points = 0;         ///< of those, pixels with a finite point
  int gated_points = 0;         ///< of those, dropped by the depth gate
  float dominant_depth = 0.0f;  ///< z of the mode of the depth histogram (m)
  float depth_min = 0.0f;       ///< z range kept by the gate (m)
  float depth_max = 0.0f;
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;  ///< bounding box of the mask (before erosion)
  int stride = 1;  ///< every stride-th row and column of the mask was kept (see MaskCropConfig::stride)
  /// The mask reaches the image border on that side: the object may be cut there (a hint for CuboidPose).
  bool touches_left = false, touches_top = false, touches_right = false, touches_bottom = false;

  bool ok() const { return status == FitStatus::kOk; }
  bool touchesBorder() const { return touches_left || touches_top || touches_right || touches_bottom; }
};

/// \brief One pass over the label image: the region of every id in [0, max_id] (index = id).
/// Used by the pipeline to find all instances' ROIs at once instead of one full scan per instance.
std::vector<LabelRegion> labelRegions(const LabelView& labels, int max_id);

/// \brief Crops instance `id`. `region` (optional) is its region from labelRegions(): pixels of the id
/// outside it are ignored; without it the whole label image is scanned. Never throws for bad input:
/// size mismatch, missing id, whole-image mask, empty eroded mask, all-NaN segment and too few points
/// give a status and an empty index list. Throws ConfigError for an invalid config.
MaskCropResult cropMask(const CloudView& cloud, const LabelView& labels, std::uint16_t id, const MaskCropConfig& config,
                        const LabelRegion* region = nullptr);

}  // namespace core
}  // namespace substation_perception
