// libFuzzer target: what the chain's nodelets and the fit_cuboids service read from messages: a PointCloud2 of any
// fields, offsets, steps and sizes, a label image of any encoding and size, detections with ids and ROIs out of
// range; where the views accept them, the whole chain runs on them (FitCuboidsServer::serve does the same). The
// input's layout (all little-endian) is the seeds' (scripts/make_fuzz_seeds.py): cloud width u16, height u16,
// point_step u8, row_step u32, big-endian u8, field count u8 and per field name u8 (an index into kNames), offset u8,
// datatype u8, count u8; label width u16, height u16, encoding u8 (kEncodings), step u32; detection count u8 and per
// detection id u16, class u8, roi x, y, w, h as u32 (the message's); the cloud's data length
// u32, its bytes, and the rest the labels.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/ros/chain/chain_conversions.h"
#include "substation_perception/ros/common/conversions.h"

#include "fuzz_input.h"
#include "project_catalog.h"

#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{
namespace core = substation_perception::core;
const char* const kNames[] = {"x", "y", "z", "rgb", "intensity", ""};
const char* const kEncodings[] = {"mono16", "16UC1", "mono8", "8UC1", "rgb8", "32FC1", ""};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  fuzz::Reader r(data, size);
  sensor_msgs::PointCloud2 cloud;
  cloud.width = r.u16();
  cloud.height = r.u16();
  cloud.point_step = r.u8();
  cloud.row_step = r.u32();
  cloud.is_bigendian = r.u8() & 1;
  const int n_fields = static_cast<int>(r.u8() % 8);
  for (int k = 0; k < n_fields; ++k)
  {
    sensor_msgs::PointField f;
    f.name = kNames[r.u8() % 6];
    f.offset = r.u8();
    f.datatype = static_cast<std::uint8_t>(r.u8() % 10);
    f.count = r.u8() % 4;
    cloud.fields.push_back(f);
  }
  sensor_msgs::Image labels;
  labels.width = r.u16();
  labels.height = r.u16();
  labels.encoding = kEncodings[r.u8() % 7];
  labels.step = r.u32();
  std::vector<core::Detection2D> detections(r.u8() % 6);
  static const std::vector<std::string> classes = []  // once, not per input
  {
    std::vector<std::string> out;
    for (const auto& c : fuzz::projectCatalog().classes()) out.push_back(c.first);
    out.push_back("no_such_class");
    return out;
  }();
  // As a fit_cuboids request carries them (uint32 ROIs, converted by fromDetectionMsg): any 32-bit value.
  const auto roi = [&r] { return r.u32(); };
  for (core::Detection2D& d : detections)
  {
    substation_perception::Detection m;
    m.id = static_cast<std::uint16_t>(r.u16());
    m.class_name = classes[r.u8() % classes.size()];
    m.roi.x_offset = roi();
    m.roi.y_offset = roi();
    m.roi.width = roi();
    m.roi.height = roi();
    d = substation_perception::fromDetectionMsg(m);
  }
  const std::string cloud_bytes = r.bytes(r.u32());
  cloud.data.assign(cloud_bytes.begin(), cloud_bytes.end());
  const std::string label_bytes = r.rest();
  labels.data.assign(label_bytes.begin(), label_bytes.end());

  core::CloudView cloud_view;
  core::LabelView label_view;
  std::string problem = substation_perception::makeCloudView(cloud, &cloud_view);
  if (problem.empty()) problem = substation_perception::makeLabelView(labels, &label_view);
  if (!problem.empty()) return fuzz::rejected(std::runtime_error(problem)), 0;
  try
  {
    core::CuboidPipelineConfig config;
    (void)core::fitCuboids(cloud_view, label_view, detections, fuzz::projectCatalog(), config);
    config.cuboid_pose.upright = true;  // the upright paths too
    (void)core::fitCuboids(cloud_view, label_view, detections, fuzz::projectCatalog(), config);
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
