#include "output_layout.h"

#include <sstream>

namespace substation_perception
{
namespace core
{
int gridCellCount(int input_width, int input_height)
{
  int n = 0;
  for (const int s : {8, 16, 32}) n += (input_width / s) * (input_height / s);
  return n;
}

std::string describeShapes(const std::vector<std::vector<int>>& shapes)
{
  std::ostringstream s;
  for (std::size_t i = 0; i < shapes.size(); ++i)
  {
    s << (i ? ", " : "") << "[";
    for (std::size_t d = 0; d < shapes[i].size(); ++d) s << (d ? ", " : "") << shapes[i][d];
    s << "]";
  }
  return s.str();
}

namespace
{
bool isSeg(OutputLayout l)
{
  return l == OutputLayout::yolov8_seg || l == OutputLayout::yolov5_seg;
}
bool isV8(OutputLayout l)
{
  return l == OutputLayout::yolov8_seg || l == OutputLayout::yolov8_det;
}
}  // namespace

bool resolveLayout(const std::vector<std::vector<int>>& shapes, OutputLayout requested, int input_width,
                   int input_height, LayoutInfo& out, std::string& why)
{
  out = LayoutInfo();
  for (std::size_t i = 0; i < shapes.size(); ++i)
  {
    const std::vector<int>& s = shapes[i];
    if (s.empty() || s[0] != 1)
    {
      why = "output " + std::to_string(i) + " has no batch dimension of 1";
      return false;
    }
    if (s.size() != 3 && s.size() != 4)
    {
      why = "output " + std::to_string(i) + " is neither [1, a, b] (boxes) nor [1, nm, h, w] (prototypes)";
      return false;
    }
    int& slot = s.size() == 3 ? out.detections_output : out.prototypes_output;
    if (slot >= 0)
    {
      why = "more than one " + std::string(s.size() == 3 ? "3-D (boxes)" : "4-D (prototypes)") + " output";
      return false;
    }
    slot = static_cast<int>(i);
  }
  if (out.detections_output < 0)
  {
    why = "no 3-D [1, a, b] output (boxes)";
    return false;
  }
  const std::vector<int>& det = shapes[out.detections_output];
  const bool seg = out.prototypes_output >= 0;
  out.num_masks = seg ? shapes[out.prototypes_output][1] : 0;
  const int grid = gridCellCount(input_width, input_height);
  OutputLayout layout = requested;
  if (layout == OutputLayout::automatic)
  {
    // [1, C, N] against [1, N, C]: the anchors outnumber the channels.
    const bool channels_first = det[1] < det[2];
    const int anchors = channels_first ? det[2] : det[1];
    if (channels_first)
      layout = seg ? OutputLayout::yolov8_seg : OutputLayout::yolov8_det;
    else if (seg)
      layout = OutputLayout::yolov5_seg;
    else if (anchors == grid)
      layout = OutputLayout::yolox;
    else if (anchors == 3 * grid)
      layout = OutputLayout::yolov5_det;
    else
    {
      why = "[1, N, C] with N = " + std::to_string(anchors) + ": neither the YOLOX grid (" + std::to_string(grid) +
            " cells of strides 8, 16, 32 for a " + std::to_string(input_width) + "x" + std::to_string(input_height) +
            " input) nor 3 anchors a cell (YOLOv5, " + std::to_string(3 * grid) +
            "); check input_width/input_height or set the layout";
      return false;
    }
  }
  if (isSeg(layout) != seg)
  {
    why = outputLayoutName(layout) + (seg ? " has no prototype output, but the model has one"
                                          : " needs a prototype output [1, nm, h, w], and the model has none");
    return false;
  }
  out.layout = layout;
  out.channels_first = isV8(layout);
  out.num_channels = out.channels_first ? det[1] : det[2];
  out.num_anchors = out.channels_first ? det[2] : det[1];
  out.has_objectness = !out.channels_first;
  out.num_classes = out.num_channels - (out.has_objectness ? 5 : 4) - out.num_masks;
  if (out.num_classes < 1)
  {
    why = outputLayoutName(layout) + ": " + std::to_string(out.num_channels) + " values per anchor leave no class";
    return false;
  }
  if (layout == OutputLayout::yolox && out.num_anchors != grid)
  {
    why = "yolox: " + std::to_string(out.num_anchors) + " anchors, but a " + std::to_string(input_width) + "x" +
          std::to_string(input_height) + " input has " + std::to_string(grid) + " cells of strides 8, 16, 32";
    return false;
  }
  return true;
}

}  // namespace core
}  // namespace substation_perception
