// NetworkSegmenter timing per 640x480 frame: median pre-processing, network and post-processing of a constant-
// output YOLOv8-seg fixture with 20 detections that survive (masks from 32 prototypes of 160x160), the network
// time of the tiny conv fixture, and our by-hand letterbox blob against cv::dnn::blobFromImage on the same frame.
// Usage: bench_network_segmenter [repetitions]
#include "substation_perception/segment/network_segmenter.h"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace core = substation_perception::core;

namespace
{
std::string cpuName()
{
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.compare(0, 10, "model name") == 0)
    {
      const std::size_t colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  return "unknown CPU";
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Frame
{
  int width, height;
  std::vector<std::uint8_t> data;
  core::ImageView view() const
  {
    core::ImageView v;
    v.data = data.data();
    v.width = width;
    v.height = height;
    v.step = width * 3;
    return v;
  }
};

Frame noiseFrame(int width, int height)
{
  Frame f{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 3)};
  std::uint32_t s = 12345;
  for (std::uint8_t& b : f.data) b = static_cast<std::uint8_t>((s = s * 1664525u + 1013904223u) >> 24);
  return f;
}
}  // namespace

int main(int argc, char** argv)
{
  const int reps = argc > 1 ? std::max(5, std::atoi(argv[1])) : 100;
  const std::string dir = SP_SOURCE_DIR "/test/fixtures/onnx/";
  std::printf("bench_network_segmenter: %s, OpenCV %s, %d OpenCV threads, %d repetitions\n", cpuName().c_str(),
              CV_VERSION, cv::getNumThreads(), reps);

  core::NetworkSegmenterConfig config;
  config.model_file = dir + "bench_yolov8_seg_20.onnx";
  core::NetworkSegmenter segmenter(config);
  const Frame frame = noiseFrame(640, 480);
  std::vector<double> pre, net, post;
  std::size_t detections = 0;
  for (int i = 0; i < reps + 5; ++i)
  {
    detections = segmenter.segment(frame.view()).detections.size();
    const core::NetworkSegmenter::Timing t = segmenter.lastTiming();
    if (i < 5) continue;  // warm-up
    pre.push_back(t.preprocess_ms);
    net.push_back(t.network_ms);
    post.push_back(t.postprocess_ms);
  }
  std::printf("yolov8_seg fixture, 640x480 bgr8 -> 640x640, %zu detections with masks:\n", detections);
  std::printf("  pre-processing %.3f ms, network %.3f ms (a constant graph: no real layers), post-processing %.3f ms\n",
              median(pre), median(net), median(post));

  // The by-hand blob (in pre-processing above) against blobFromImage on the padded frame (same result).
  std::vector<double> opencv_blob;
  cv::Mat padded, blob;
  const cv::Mat src(480, 640, CV_8UC3, const_cast<std::uint8_t*>(frame.data.data()));
  for (int i = 0; i < reps + 5; ++i)
  {
    const auto t0 = std::chrono::steady_clock::now();
    cv::copyMakeBorder(src, padded, 80, 80, 0, 0, cv::BORDER_CONSTANT, cv::Scalar::all(114));
    cv::dnn::blobFromImage(padded, blob, 1.0 / 255.0, cv::Size(), cv::Scalar(), true, false, CV_32F);
    const auto t1 = std::chrono::steady_clock::now();
    if (i >= 5) opencv_blob.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::printf("  pre-processing with copyMakeBorder + cv::dnn::blobFromImage instead: %.3f ms\n", median(opencv_blob));

  core::NetworkSegmenterConfig tiny;
  tiny.model_file = dir + "tiny_conv_yolov8_det.onnx";
  tiny.input_width = tiny.input_height = 64;
  core::NetworkSegmenter tiny_segmenter(tiny);
  const Frame small = noiseFrame(64, 64);
  std::vector<double> tiny_net;
  for (int i = 0; i < reps + 5; ++i)
  {
    tiny_segmenter.segment(small.view());
    if (i >= 5) tiny_net.push_back(tiny_segmenter.lastTiming().network_ms);
  }
  std::printf("tiny conv fixture (3 Conv layers, 64x64 input): network %.3f ms\n", median(tiny_net));
  return detections == 20 ? 0 : 1;
}
