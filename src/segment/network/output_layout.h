// Which YOLO layout a network's outputs have (private to segment/network/): the rule of doc/instance_segmenter.md,
// "Detecting the layout", and the sizes the decoders need.
#pragma once

#include "substation_perception/segment/network_segmenter.h"

#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
struct LayoutInfo
{
  OutputLayout layout = OutputLayout::automatic;
  int detections_output = -1;  ///< index of the [1, a, b] output
  int prototypes_output = -1;  ///< index of the [1, nm, H/4, W/4] output (seg layouts), else -1
  int num_anchors = 0;         ///< N
  int num_channels = 0;        ///< values per anchor: 4 + nc (+ nm), or 5 + nc (+ nm)
  int num_classes = 0;
  int num_masks = 0;            ///< nm (0 for detection layouts)
  bool channels_first = false;  ///< [1, C, N] (YOLOv8) rather than [1, N, C]
  bool has_objectness = false;  ///< YOLOv5 and YOLOX: column 4 multiplies the class scores
};

/// \brief sum over strides 8, 16, 32 of (W / s) * (H / s): one anchor per cell (YOLOX, YOLOv8); YOLOv5 has 3.
int gridCellCount(int input_width, int input_height);

/// \brief "[1, 38, 8400], [1, 32, 160, 160]"
std::string describeShapes(const std::vector<std::vector<int>>& shapes);

/// \brief The layout of outputs of these shapes: `requested` checked against them, or decided when automatic.
/// False with `why` when the shapes fit no layout (or not the requested one).
bool resolveLayout(const std::vector<std::vector<int>>& shapes, OutputLayout requested, int input_width,
                   int input_height, LayoutInfo& out, std::string& why);

}  // namespace core
}  // namespace substation_perception
