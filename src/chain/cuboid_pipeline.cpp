#include "substation_perception/chain/cuboid_pipeline.h"

#include "substation_perception/common/config_error.h"

#include <chrono>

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

InstanceFit fitSegment(const CloudView& cloud, const Detection2D& detection, const MaskCropResult& segment,
                       const Catalog& catalog, const CuboidPipelineConfig& config)
{
  InstanceFit fit;
  fit.id = detection.id;
  fit.class_name = detection.class_name;
  fit.score = detection.score;
  fit.segment = segment;
  if (!segment.ok())
  {
    fail(fit, "mask_crop", segment.status, segment.message);
    return fit;
  }

  Clock::time_point t0 = Clock::now();
  if (config.cuboid_pose.upright && config.plane_segmentation.up.isZero())
  {
    PlaneSegmentationConfig planes = config.plane_segmentation;
    planes.up = config.cuboid_pose.up.normalized();
    fit.planes = segmentPlanes(cloud, segment.indices, planes);
  }
  else
  {
    fit.planes = segmentPlanes(cloud, segment.indices, config.plane_segmentation);
  }
  fit.times.plane_segmentation_ms = msSince(t0);
  if (!fit.planes.ok())
  {
    fail(fit, "plane_segmentation", fit.planes.status, fit.planes.message);
    return fit;
  }

  t0 = Clock::now();
  AxisSearchConfig axis_config = config.axis_search;
  axis_config.mask_erode_px = config.mask_crop.erode_px;
  axis_config.point_stride = segment.stride;
  fit.rectangles.reserve(fit.planes.faces.size());
  for (const PlaneFace& face : fit.planes.faces) fit.rectangles.push_back(searchAxes(cloud, face, axis_config));
  fit.times.axis_search_ms = msSince(t0);
  if (!fit.rectangles.front().ok())
  {
    fail(fit, "axis_search", fit.rectangles.front().status, fit.rectangles.front().message);
    return fit;
  }

  t0 = Clock::now();
  fit.cuboid = estimateCuboid(fit.rectangles, catalog.find(detection.class_name), config.cuboid_pose);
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

  FrameCropOptions options;
  options.use_detection_roi = config.use_detection_roi;
  options.gate_by_catalog = config.gate_by_catalog;
  const FrameCrop crop = cropFrame(cloud, labels, detections, catalog, config.mask_crop, options);
  const double crop_ms = msSince(start);

  FrameFit frame;
  frame.status = crop.status;
  frame.message = crop.message;
  frame.regions_ms = crop.regions_ms;
  frame.times.mask_crop_ms = crop_ms;
  double mask_pixels = 0.0;
  for (const MaskCropResult& s : crop.segments) mask_pixels += s.mask_pixels;
  frame.instances.reserve(detections.size());
  for (std::size_t i = 0; i < detections.size(); ++i)
  {
    frame.instances.push_back(fitSegment(cloud, detections[i], crop.segments[i], catalog, config));
    InstanceFit& fit = frame.instances.back();
    fit.times.mask_crop_ms = mask_pixels > 0.0 ? crop_ms * crop.segments[i].mask_pixels / mask_pixels : 0.0;
    frame.times.plane_segmentation_ms += fit.times.plane_segmentation_ms;
    frame.times.axis_search_ms += fit.times.axis_search_ms;
    frame.times.cuboid_pose_ms += fit.times.cuboid_pose_ms;
  }
  frame.total_ms = msSince(start);
  return frame;
}

}  // namespace core
}  // namespace substation_perception
