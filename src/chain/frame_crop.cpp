#include "substation_perception/chain/frame_crop.h"

#include "substation_perception/common/config_error.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <set>

namespace substation_perception
{
namespace core
{
namespace
{
MaskCropResult failed(FitStatus status, const std::string& message)
{
  MaskCropResult r;
  r.status = status;
  r.message = message;
  return r;
}

/// The ROI's last column (row): a request's 32-bit unsigned ROI arrives as int (fromDetectionMsg), and origin + size
/// may pass INT_MAX (signed overflow, UB); computed wide and capped, the window is then clipped to the image.
int farCorner(int origin, int size)
{
  const long long last = static_cast<long long>(origin) + size - 1;
  return static_cast<int>(std::min<long long>(last, std::numeric_limits<int>::max()));
}

bool hasRoi(const Detection2D& d, const FrameCropOptions& options)
{
  return options.use_detection_roi && d.roi_width > 0 && d.roi_height > 0;
}
}  // namespace

MaskCropConfig gateForClass(const MaskCropConfig& config, const Eigen::Vector3d* dimensions,
                            const FrameCropOptions& options)
{
  MaskCropConfig out = config;
  if (options.gate_by_catalog && dimensions != nullptr)
  {
    // No two points of the box are farther apart in depth than its diagonal.
    const double diagonal = dimensions->norm();
    out.max_depth_spread_m = out.max_depth_spread_m > 0.0 ? std::min(out.max_depth_spread_m, diagonal) : diagonal;
  }
  return out;
}

FrameCrop cropFrame(const CloudView& cloud, const LabelView& labels, const std::vector<Detection2D>& detections,
                    const Catalog& catalog, const MaskCropConfig& config, const FrameCropOptions& options)
{
  const std::string config_problem = config.validate();
  if (!config_problem.empty()) throw ConfigError("mask_crop", config_problem);

  FrameCrop frame;
  frame.segments.reserve(detections.size());
  std::string problem = cloud.validate();
  FitStatus status = FitStatus::kInvalidInput;
  if (!problem.empty())
  {
    problem = "cloud: " + problem;
  }
  else if (!(problem = labels.validate()).empty())
  {
    problem = "label image: " + problem;
  }
  else if (labels.width != cloud.width || labels.height != cloud.height)
  {
    status = FitStatus::kSizeMismatch;
    problem = "label image is " + std::to_string(labels.width) + "x" + std::to_string(labels.height) +
              " but the cloud is " + std::to_string(cloud.width) + "x" + std::to_string(cloud.height);
  }
  if (!problem.empty())
  {
    frame.status = status;
    frame.message = problem;
    for (std::size_t i = 0; i < detections.size(); ++i) frame.segments.push_back(failed(status, problem));
    return frame;
  }

  // One scan of the label image finds every instance's region, unless the detections carry ROIs.
  int max_id = 0;
  bool need_scan = false;
  for (const Detection2D& d : detections)
  {
    max_id = std::max<int>(max_id, d.id);
    need_scan = need_scan || !hasRoi(d, options);
  }
  std::vector<LabelRegion> regions;
  if (need_scan)
  {
    const auto t0 = std::chrono::steady_clock::now();
    regions = labelRegions(labels, max_id);
    frame.regions_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }

  std::set<std::uint16_t> seen;
  for (const Detection2D& d : detections)
  {
    if (d.id == 0)
    {
      frame.segments.push_back(failed(FitStatus::kIdMissing, "id 0 is the background, not an instance"));
      continue;
    }
    if (!seen.insert(d.id).second)
    {
      frame.segments.push_back(
          failed(FitStatus::kDuplicateId, "id " + std::to_string(d.id) + " is listed twice in this frame"));
      continue;
    }
    LabelRegion roi;
    const LabelRegion* region = nullptr;
    if (hasRoi(d, options))
    {
      roi.pixels = 1;  // only the window is used
      roi.x0 = d.roi_x;
      roi.y0 = d.roi_y;
      roi.x1 = farCorner(d.roi_x, d.roi_width);
      roi.y1 = farCorner(d.roi_y, d.roi_height);
      region = &roi;
    }
    else if (d.id < regions.size())
    {
      region = &regions[d.id];
    }
    frame.segments.push_back(
        cropMask(cloud, labels, d.id, gateForClass(config, catalog.find(d.class_name), options), region));
  }
  return frame;
}

}  // namespace core
}  // namespace substation_perception
