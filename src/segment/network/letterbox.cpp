#include "letterbox.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
BlobStyle yoloBlobStyle()
{
  return BlobStyle();
}

BlobStyle yoloxBlobStyle()
{
  BlobStyle s;
  s.centred = false;
  s.rgb = false;
  s.unit = 1.0f;
  return s;
}

Letterbox computeLetterbox(int image_width, int image_height, int input_width, int input_height, bool centred)
{
  Letterbox lb;
  lb.input_width = input_width;
  lb.input_height = input_height;
  const double r =
      std::min(static_cast<double>(input_width) / image_width, static_cast<double>(input_height) / image_height);
  if (centred)
  {
    lb.resized_width = static_cast<int>(std::lround(image_width * r));
    lb.resized_height = static_cast<int>(std::lround(image_height * r));
    lb.pad_left = static_cast<int>(std::lround((input_width - lb.resized_width) / 2.0 - 0.1));
    lb.pad_top = static_cast<int>(std::lround((input_height - lb.resized_height) / 2.0 - 0.1));
  }
  else
  {
    lb.resized_width = static_cast<int>(image_width * r);
    lb.resized_height = static_cast<int>(image_height * r);
  }
  lb.resized_width = std::max(1, std::min(lb.resized_width, input_width));
  lb.resized_height = std::max(1, std::min(lb.resized_height, input_height));
  lb.scale_x = static_cast<double>(lb.resized_width) / image_width;
  lb.scale_y = static_cast<double>(lb.resized_height) / image_height;
  return lb;
}

void makeBlob(const ImageView& image, const Letterbox& lb, const BlobStyle& style, cv::Mat& resized, cv::Mat& blob)
{
  const int channels = image.channels();
  const cv::Mat src(image.height, image.width, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.data),
                    static_cast<std::size_t>(image.step));
  const cv::Mat* scaled = &src;
  if (lb.resized_width != image.width || lb.resized_height != image.height)
  {
    cv::resize(src, resized, cv::Size(lb.resized_width, lb.resized_height), 0, 0, cv::INTER_LINEAR);
    scaled = &resized;
  }
  const int W = lb.input_width, H = lb.input_height;
  const int sizes[] = {1, 3, H, W};
  blob.create(4, sizes, CV_32F);

  float lut[256];
  for (int i = 0; i < 256; ++i) lut[i] = static_cast<float>(i) * style.unit;
  // Blob plane p reads source channel map[p].
  const bool source_rgb = image.encoding == ImageView::Encoding::rgb8;
  int map[3] = {0, 1, 2};
  if (channels == 1)
    map[0] = map[1] = map[2] = 0;
  else if (source_rgb != style.rgb)
    std::swap(map[0], map[2]);

  const float pad = lut[114];
  const std::size_t plane_size = static_cast<std::size_t>(W) * H;
  const int x0 = lb.pad_left, x1 = lb.pad_left + lb.resized_width;
  const int y0 = lb.pad_top, y1 = lb.pad_top + lb.resized_height;
  for (int p = 0; p < 3; ++p)
  {
    float* plane = blob.ptr<float>() + p * plane_size;
    for (int y = 0; y < H; ++y)
    {
      float* row = plane + static_cast<std::size_t>(y) * W;
      if (y < y0 || y >= y1)
      {
        std::fill(row, row + W, pad);
        continue;
      }
      std::fill(row, row + x0, pad);
      std::fill(row + x1, row + W, pad);
      const std::uint8_t* s = scaled->ptr<std::uint8_t>(y - y0) + map[p];
      float* d = row + x0;
      for (int x = 0; x < lb.resized_width; ++x) d[x] = lut[s[x * channels]];
    }
  }
}

}  // namespace core
}  // namespace substation_perception
