// libFuzzer target: what the depth-input stages (~depth_input) read from a driver: a depth image of any encoding,
// size, step and endianness with a camera_info of any size and pinhole (makeDepthView); where the view accepts
// them, the whole chain runs on it with a label image of the same size (its centre quarter id 1) and one detection,
// as MaskCrop does on the depth path. The input's layout (all little-endian) is the seeds'
// (scripts/make_fuzz_seeds.py): image width u16, height u16, encoding u8 (an index into kEncodings), step u32,
// big-endian u8; camera_info width u16, height u16, then fx, cx, fy, cy as float32; the rest the image's data.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/ros/common/conversions.h"

#include "fuzz_input.h"
#include "project_catalog.h"

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <cstdint>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{
namespace core = substation_perception::core;
const char* const kEncodings[] = {"16UC1", "mono16", "32FC1", "mono8", "rgb8", "32FC3", ""};

double f32(fuzz::Reader& r)
{
  const std::uint32_t bits = r.u32();
  float v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  fuzz::Reader r(data, size);
  sensor_msgs::Image depth;
  depth.width = r.u16();
  depth.height = r.u16();
  depth.encoding = kEncodings[r.u8() % 7];
  depth.step = r.u32();
  depth.is_bigendian = r.u8() & 1;
  sensor_msgs::CameraInfo info;
  info.width = r.u16();
  info.height = r.u16();
  info.K[0] = f32(r);
  info.K[2] = f32(r);
  info.K[4] = f32(r);
  info.K[5] = f32(r);
  info.K[8] = 1.0;
  const std::string bytes = r.rest();
  depth.data.assign(bytes.begin(), bytes.end());

  core::CloudView view;
  const std::string problem = substation_perception::makeDepthView(depth, info, &view);
  if (!problem.empty()) return fuzz::rejected(std::runtime_error(problem)), 0;
  // A label image of the view's size (bounded: the view accepted the data, so width x height pixels exist).
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(view.width) * view.height, 0);
  for (int v = view.height / 4; v < 3 * view.height / 4; ++v)
    for (int u = view.width / 4; u < 3 * view.width / 4; ++u) labels[static_cast<std::size_t>(v) * view.width + u] = 1;
  const core::LabelView label_view = core::LabelView::mono16(labels.data(), view.width, view.height);
  core::Detection2D d;
  d.id = 1;
  d.class_name = fuzz::projectCatalog().classes().begin()->first;
  try
  {
    (void)core::fitCuboids(view, label_view, {d}, fuzz::projectCatalog(), core::CuboidPipelineConfig());
  }
  catch (const std::exception& e)
  {
    fuzz::rejected(e);
  }
  return 0;
}
