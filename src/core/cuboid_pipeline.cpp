#include "substation_perception/core/cuboid_pipeline.h"

#include "substation_perception/core/config_error.h"

#include <algorithm>
#include <chrono>
#include <set>

namespace substation_perception
{
namespace core
{
namespace
{
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void fail(InstanceFit& fit, const char* stage, FitStatus status, const std::string& message)
{
  fit.status = status;
  fit.message = std::string(stage) + ": " + message;
}
}  // namespace

std::string CuboidPipelineConfig::validate() const
{
  std::string p = mask_crop.validate();
  if (!p.empty()) return "mask_crop: " + p;
  p = plane_segmentation.validate();
  if (!p.empty()) return "plane_segmentation: " + p;
  p = axis_search.validate();
  if (!p.empty()) return "axis_search: " + p;
  p = cuboid_pose.validate();
  if (!p.empty()) return "cuboid_pose: " + p;
  return std::string();
}

StageTimes& StageTimes::operator+=(const StageTimes& o)
{
  mask_crop_ms += o.mask_crop_ms;
  plane_segmentation_ms += o.plane_segmentation_ms;
  axis_search_ms += o.axis_search_ms;
  cuboid_pose_ms += o.cuboid_pose_ms;
  return *this;
}

InstanceFit fitInstance(const CloudView& cloud, const LabelView& labels, const Detection2D& detection,
                        const Catalog& catalog, const CuboidPipelineConfig& config, const LabelRegion* region)
{
  InstanceFit fit;
  fit.id = detection.id;
  fit.class_name = detection.class_name;
  fit.score = detection.score;
  const Eigen::Vector3d* dims = catalog.find(detection.class_name);

  Clock::time_point t0 = Clock::now();
  MaskCropConfig crop_config = config.mask_crop;
  if (config.gate_by_catalog && dims != nullptr)
  {
    // No point of the box is farther in depth from another than the box diagonal.
    const double diagonal = dims->norm();
    crop_config.max_depth_spread_m =
        crop_config.max_depth_spread_m > 0.0 ? std::min(crop_config.max_depth_spread_m, diagonal) : diagonal;
  }
  fit.segment = cropMask(cloud, labels, detection.id, crop_config, region);
  fit.times.mask_crop_ms = msSince(t0);
  if (!fit.segment.ok())
  {
    fail(fit, "mask_crop", fit.segment.status, fit.segment.message);
    return fit;
  }

  t0 = Clock::now();
  fit.planes = segmentPlanes(cloud, fit.segment.indices, config.plane_segmentation);
  fit.times.plane_segmentation_ms = msSince(t0);
  if (!fit.planes.ok())
  {
    fail(fit, "plane_segmentation", fit.planes.status, fit.planes.message);
    return fit;
  }

  t0 = Clock::now();
  AxisSearchConfig axis_config = config.axis_search;
  axis_config.mask_erode_px = config.mask_crop.erode_px;
  fit.rectangles.reserve(fit.planes.faces.size());
  for (const PlaneFace& face : fit.planes.faces) fit.rectangles.push_back(searchAxes(cloud, face, axis_config));
  fit.times.axis_search_ms = msSince(t0);
  if (!fit.rectangles.front().ok())
  {
    fail(fit, "axis_search", fit.rectangles.front().status, fit.rectangles.front().message);
    return fit;
  }

  t0 = Clock::now();
  fit.cuboid = estimateCuboid(fit.rectangles, dims, config.cuboid_pose);
  fit.times.cuboid_pose_ms = msSince(t0);
  if (!fit.cuboid.ok()) fail(fit, "cuboid_pose", fit.cuboid.status, fit.cuboid.message);
  return fit;
}

FrameFit fitCuboids(const CloudView& cloud, const LabelView& labels, const std::vector<Detection2D>& detections,
                    const Catalog& catalog, const CuboidPipelineConfig& config)
{
  const Clock::time_point start = Clock::now();
  const std::string problem = config.validate();
  if (!problem.empty()) throw ConfigError("cuboid_pipeline", problem);
  FrameFit frame;
  frame.instances.reserve(detections.size());

  std::string frame_problem = cloud.validate();
  FitStatus frame_status = FitStatus::kInvalidInput;
  if (!frame_problem.empty())
  {
    frame_problem = "cloud: " + frame_problem;
  }
  else if (!(frame_problem = labels.validate()).empty())
  {
    frame_problem = "label image: " + frame_problem;
  }
  else if (labels.width != cloud.width || labels.height != cloud.height)
  {
    frame_status = FitStatus::kSizeMismatch;
    frame_problem = "label image is " + std::to_string(labels.width) + "x" + std::to_string(labels.height) +
                    " but the cloud is " + std::to_string(cloud.width) + "x" + std::to_string(cloud.height);
  }
  if (!frame_problem.empty())
  {
    frame.status = frame_status;
    frame.message = frame_problem;
    for (const Detection2D& d : detections)
    {
      InstanceFit fit;
      fit.id = d.id;
      fit.class_name = d.class_name;
      fit.score = d.score;
      fail(fit, "mask_crop", frame_status, frame_problem);
      frame.instances.push_back(fit);
    }
    frame.total_ms = msSince(start);
    return frame;
  }

  // One scan of the label image finds every instance's region, unless the detections carry ROIs.
  bool need_scan = false;
  int max_id = 0;
  for (const Detection2D& d : detections)
  {
    max_id = std::max<int>(max_id, d.id);
    need_scan = need_scan || !(config.use_detection_roi && d.roi_width > 0 && d.roi_height > 0);
  }
  std::vector<LabelRegion> regions;
  if (need_scan)
  {
    const Clock::time_point t0 = Clock::now();
    regions = labelRegions(labels, max_id);
    frame.regions_ms = msSince(t0);
  }

  std::set<std::uint16_t> seen;
  for (const Detection2D& d : detections)
  {
    if (!seen.insert(d.id).second)
    {
      InstanceFit fit;
      fit.id = d.id;
      fit.class_name = d.class_name;
      fit.score = d.score;
      fail(fit, "mask_crop", FitStatus::kDuplicateId, "id " + std::to_string(d.id) + " is listed twice in this frame");
      frame.instances.push_back(fit);
      continue;
    }
    LabelRegion roi;
    const LabelRegion* region = nullptr;
    if (config.use_detection_roi && d.roi_width > 0 && d.roi_height > 0)
    {
      roi.pixels = 1;  // only the window is used
      roi.x0 = d.roi_x;
      roi.y0 = d.roi_y;
      roi.x1 = d.roi_x + d.roi_width - 1;
      roi.y1 = d.roi_y + d.roi_height - 1;
      region = &roi;
    }
    else if (d.id < regions.size())
    {
      region = &regions[d.id];
    }
    frame.instances.push_back(fitInstance(cloud, labels, d, catalog, config, region));
    frame.times += frame.instances.back().times;
  }
  frame.total_ms = msSince(start);
  return frame;
}

}  // namespace core
}  // namespace substation_perception
