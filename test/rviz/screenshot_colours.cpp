// screenshot_colours PNG [--map MIN_PIXELS] [--class NAME MIN_PIXELS]...
//
// Checks an rviz screenshot of rviz/substation_map.rviz: the voxel map is there when at least MIN_PIXELS
// pixels carry the height colouring (fully saturated, hue from red to blue) in at least four of its five
// hue bands; each enclosure class is there when at least MIN_PIXELS pixels have its marker colour
// (substation_perception::classColor) in hue and saturation, at any brightness (rviz shades the faces).
// Prints the counts; exits 0 when every check passes, 1 when one fails, 2 on bad arguments.
#include "substation_perception/ros/chain/cuboid_markers.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace
{
struct Hsv
{
  double h, s, v;  // degrees, [0, 1], [0, 1]
};

Hsv toHsv(double r, double g, double b)
{
  const double mx = std::max(r, std::max(g, b)), mn = std::min(r, std::min(g, b)), d = mx - mn;
  Hsv out{0.0, mx > 0.0 ? d / mx : 0.0, mx};
  if (d <= 0.0) return out;
  if (mx == r)
    out.h = 60.0 * std::fmod((g - b) / d, 6.0);
  else if (mx == g)
    out.h = 60.0 * ((b - r) / d + 2.0);
  else
    out.h = 60.0 * ((r - g) / d + 4.0);
  if (out.h < 0.0) out.h += 360.0;
  return out;
}

double hueDistance(double a, double b)
{
  const double d = std::abs(a - b);
  return std::min(d, 360.0 - d);
}

struct ClassCheck
{
  std::string name;
  int min_pixels;
  Hsv colour;
  int count = 0;
};
}  // namespace

int main(int argc, char** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s PNG [--map MIN_PIXELS] [--class NAME MIN_PIXELS]...\n", argv[0]);
    return 2;
  }
  int map_min = -1;
  std::vector<ClassCheck> classes;
  for (int i = 2; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--map") && i + 1 < argc)
    {
      map_min = std::atoi(argv[++i]);
    }
    else if (!std::strcmp(argv[i], "--class") && i + 2 < argc)
    {
      ClassCheck c;
      c.name = argv[++i];
      c.min_pixels = std::atoi(argv[++i]);
      const std_msgs::ColorRGBA rgb = substation_perception::classColor(c.name, 1.0f);
      c.colour = toHsv(rgb.r, rgb.g, rgb.b);
      classes.push_back(c);
    }
    else
    {
      std::fprintf(stderr, "unknown argument: %s\n", argv[i]);
      return 2;
    }
  }
  const cv::Mat image = cv::imread(argv[1], cv::IMREAD_COLOR);
  if (image.empty())
  {
    std::fprintf(stderr, "cannot read %s\n", argv[1]);
    return 2;
  }

  int bands[5] = {0, 0, 0, 0, 0};  // height colouring: red, yellow, green, cyan, blue (hue 0..240)
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
    {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);  // BGR
      const Hsv c = toHsv(p[2] / 255.0, p[1] / 255.0, p[0] / 255.0);
      if (c.v < 0.15) continue;  // background, shadowed edges
      if (c.s >= 0.9 && c.h <= 250.0) ++bands[std::min(4, static_cast<int>(std::lround(c.h / 60.0)))];
      for (ClassCheck& k : classes)
        if (hueDistance(c.h, k.colour.h) <= 10.0 && std::abs(c.s - k.colour.s) <= 0.12) ++k.count;
    }

  bool ok = true;
  if (map_min >= 0)
  {
    int total = 0, present = 0;
    for (const int b : bands)
    {
      total += b;
      present += b >= map_min / 20 ? 1 : 0;
    }
    const bool map_ok = total >= map_min && present >= 4;
    std::printf("voxel map (height colours): %d pixels; red %d yellow %d green %d cyan %d blue %d: %s\n", total,
                bands[0], bands[1], bands[2], bands[3], bands[4], map_ok ? "ok" : "MISSING");
    ok = ok && map_ok;
  }
  for (const ClassCheck& k : classes)
  {
    const bool class_ok = k.count >= k.min_pixels;
    std::printf("enclosure %s (hue %.0f, saturation %.2f): %d pixels (need %d): %s\n", k.name.c_str(), k.colour.h,
                k.colour.s, k.count, k.min_pixels, class_ok ? "ok" : "MISSING");
    ok = ok && class_ok;
  }
  return ok ? 0 : 1;
}
