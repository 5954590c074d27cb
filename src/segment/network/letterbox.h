// Letterbox pre-processing of NetworkSegmenter (private to segment/network/): the image scaled into the network input
// with its aspect ratio kept, the rest padded with grey 114, as a float NCHW blob; and the mapping between image
// and input pixels that the decoders use to undo it.
#pragma once

#include "substation_perception/segment/instance_masks.h"

#include <opencv2/core.hpp>

namespace substation_perception
{
namespace core
{
/// \brief Where the image lies in the network input. Image pixel coordinates u map to input coordinates
/// u * scale_x + pad_left (continuous; pixel centres at u + 0.5).
struct Letterbox
{
  int input_width = 0, input_height = 0;
  int resized_width = 0, resized_height = 0;  ///< the image's size after scaling
  int pad_left = 0, pad_top = 0;
  double scale_x = 1, scale_y = 1;  ///< resized / image size (input pixels per image pixel)

  double toImageX(double x_input) const { return (x_input - pad_left) / scale_x; }
  double toImageY(double y_input) const { return (y_input - pad_top) / scale_y; }
};

/// \brief How a family of exports expects its input.
struct BlobStyle
{
  bool centred = true;         ///< YOLOv5/v8: padding split in two (the smaller half first); YOLOX: all below and right
  bool rgb = true;             ///< channel order of the blob (YOLOX: BGR)
  float unit = 1.0f / 255.0f;  ///< factor on the 8-bit values (YOLOX: 1)
};
BlobStyle yoloBlobStyle();
BlobStyle yoloxBlobStyle();

/// \brief scale = min(W_in / w, H_in / h). Centred (as YOLOv5/v8's letterbox): resized size rounded, pads
/// round(d - 0.1) before and the rest after; top-left (as YOLOX's preproc): resized size floored, no pad before.
Letterbox computeLetterbox(int image_width, int image_height, int input_width, int input_height, bool centred);

/// \brief The 1 x 3 x H_in x W_in float blob of a valid image (mono8 into three equal channels). `resized` is
/// scratch kept between calls; when the image needs no scaling it is read in place.
void makeBlob(const ImageView& image, const Letterbox& letterbox, const BlobStyle& style, cv::Mat& resized,
              cv::Mat& blob);

}  // namespace core
}  // namespace substation_perception
