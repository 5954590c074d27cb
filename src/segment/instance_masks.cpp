#include "substation_perception/segment/instance_masks.h"

#include <algorithm>
#include <limits>

namespace substation_perception
{
namespace core
{
InstanceMasks InstanceMasks::empty(int width, int height)
{
  InstanceMasks m;
  m.width = std::max(0, width);
  m.height = std::max(0, height);
  m.labels.assign(static_cast<std::size_t>(m.width) * m.height, 0);
  return m;
}

void updateRois(InstanceMasks& masks)
{
  struct Box
  {
    int u0 = std::numeric_limits<int>::max(), v0 = std::numeric_limits<int>::max(), u1 = -1, v1 = -1;
  };
  std::uint16_t max_id = 0;
  for (const Detection2D& d : masks.detections) max_id = std::max(max_id, d.id);
  std::vector<Box> boxes(static_cast<std::size_t>(max_id) + 1);
  for (int v = 0; v < masks.height; ++v)
  {
    const std::uint16_t* row = masks.labels.data() + static_cast<std::size_t>(v) * masks.width;
    for (int u = 0; u < masks.width; ++u)
    {
      if (row[u] == 0 || row[u] > max_id) continue;
      Box& b = boxes[row[u]];
      b.u0 = std::min(b.u0, u);
      b.u1 = std::max(b.u1, u);
      b.v0 = std::min(b.v0, v);
      b.v1 = std::max(b.v1, v);
    }
  }
  std::vector<Detection2D> kept;
  kept.reserve(masks.detections.size());
  for (Detection2D d : masks.detections)
  {
    const Box& b = boxes[d.id];
    if (d.id == 0 || b.u1 < 0) continue;
    d.roi_x = b.u0;
    d.roi_y = b.v0;
    d.roi_width = b.u1 - b.u0 + 1;
    d.roi_height = b.v1 - b.v0 + 1;
    kept.push_back(d);
  }
  masks.detections.swap(kept);
}

std::string ImageView::validate() const
{
  if (data == nullptr) return "no data";
  if (width <= 0 || height <= 0) return "image is empty";
  if (step < width * channels()) return "step is smaller than width * channels";
  return std::string();
}

bool ImageView::parseEncoding(const std::string& name, Encoding& out)
{
  if (name == "rgb8")
    out = Encoding::rgb8;
  else if (name == "bgr8")
    out = Encoding::bgr8;
  else if (name == "mono8")
    out = Encoding::mono8;
  else
    return false;
  return true;
}

}  // namespace core
}  // namespace substation_perception
