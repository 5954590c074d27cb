// NetworkSegmenter on the ONNX fixtures of scripts/make_onnx_fixtures.py: every layout decoded exactly against the
// boxes, classes, scores and mask rectangles designed there, NMS, thresholds, class names, load errors, encodings.
//
// The constant fixtures hold one scene (input pixels of a 640x480 image letterboxed into 640x640: 80 rows of padding
// above, so image v = input y - 80; YOLOX pads below: image = input). After per-class NMS at 0.45:
//   id 1 breaker 0.9      box x 100..300, y 100..300 (image), mask rectangle x 64..256, y 80..272 cut by the box
//   (suppressed)          breaker 0.8, IoU 0.79 with id 1
//   id 2 transformer 0.7  box x 120..320, y 120..320, mask x 128..336, y 160..336 cut by the box
//   id 3 transformer 0.6  box x 400..560, y 40..200,  mask x 432..576, y 16..176
//   id 4 breaker 0.5      box x 500..700, y -40..120 (clipped to x < 640, y >= 0), mask x 480..640, y -80..80
//   (below threshold)     breaker 0.2 at x 20..60, y 420..460
// Class-agnostic NMS also suppresses id 2 (IoU 0.68 with id 1).
#include "substation_perception/common/config_error.h"
#include "substation_perception/segment/network_segmenter.h"

#include <gtest/gtest.h>
#include <opencv2/core/version.hpp>
#include <opencv2/dnn.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace substation_perception::core;

namespace
{
std::string fixture(const std::string& name)
{
  return std::string(SP_SOURCE_DIR) + "/test/fixtures/onnx/" + name;
}

NetworkSegmenterConfig configFor(const std::string& name)
{
  NetworkSegmenterConfig c;
  c.model_file = fixture(name);
  c.class_names = {"breaker", "transformer"};
  return c;
}

struct Image
{
  int width, height, channels;
  ImageView::Encoding encoding;
  std::vector<std::uint8_t> data;
  Image(int w, int h, ImageView::Encoding e = ImageView::Encoding::bgr8)
    : width(w),
      height(h),
      channels(e == ImageView::Encoding::mono8 ? 1 : 3),
      encoding(e),
      data(static_cast<std::size_t>(w) * h * channels, 90)
  {
  }
  ImageView view() const
  {
    ImageView v;
    v.data = data.data();
    v.width = width;
    v.height = height;
    v.step = width * channels;
    v.encoding = encoding;
    return v;
  }
};

struct Rect
{
  int u0, v0, u1, v1;  // pixels [u0, u1) x [v0, v1)
};

/// Rectangle i labelled i + 1 where no earlier one lies (the higher score keeps a pixel). With cut_corners (masks),
/// a corner pixel whose two edges both lie inside the image is not labelled: the prototypes' bilinear up-sampling
/// puts each edge pixel at 0.625 of the way (sigmoid ~1 inside, ~0 outside), so a corner is at 0.625^2 = 0.39,
/// below the 0.5 threshold, as in YOLOv8's own up-sampling.
void expectLabels(const InstanceMasks& got, int width, int height, const std::vector<Rect>& rects,
                  bool cut_corners = false)
{
  ASSERT_EQ(got.width, width);
  ASSERT_EQ(got.height, height);
  ASSERT_EQ(got.labels.size(), static_cast<std::size_t>(width) * height);
  std::vector<std::uint16_t> want(got.labels.size(), 0);
  for (std::size_t i = 0; i < rects.size(); ++i)
    for (int v = rects[i].v0; v < rects[i].v1; ++v)
      for (int u = rects[i].u0; u < rects[i].u1; ++u)
      {
        const Rect& r = rects[i];
        const bool soft_u = (u == r.u0 && r.u0 > 0) || (u == r.u1 - 1 && r.u1 < width);
        const bool soft_v = (v == r.v0 && r.v0 > 0) || (v == r.v1 - 1 && r.v1 < height);
        if (cut_corners && soft_u && soft_v) continue;
        if (want[static_cast<std::size_t>(v) * width + u] == 0)
          want[static_cast<std::size_t>(v) * width + u] = static_cast<std::uint16_t>(i + 1);
      }
  int wrong = 0;
  std::string first;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
    {
      const std::size_t k = static_cast<std::size_t>(v) * width + u;
      if (got.labels[k] == want[k]) continue;
      if (wrong++ == 0)
        first = "(" + std::to_string(u) + ", " + std::to_string(v) + "): " + std::to_string(got.labels[k]) +
                " instead of " + std::to_string(want[k]);
    }
  EXPECT_EQ(wrong, 0) << "first wrong pixel " << first;
}

struct Want
{
  std::string class_name;
  float score;
  int x, y, w, h;
};

void expectDetections(const InstanceMasks& got, const std::vector<Want>& want)
{
  ASSERT_EQ(got.detections.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i)
  {
    const Detection2D& d = got.detections[i];
    SCOPED_TRACE("detection " + std::to_string(i));
    EXPECT_EQ(d.id, i + 1);
    EXPECT_EQ(d.class_name, want[i].class_name);
    EXPECT_NEAR(d.score, want[i].score, 1e-5);
    EXPECT_EQ(d.roi_x, want[i].x);
    EXPECT_EQ(d.roi_y, want[i].y);
    EXPECT_EQ(d.roi_width, want[i].w);
    EXPECT_EQ(d.roi_height, want[i].h);
  }
}

// The seg fixtures' masks (image pixels) and their ROIs: id 2's ROI is its mask's, of which id 1 took a corner.
const std::vector<Rect> kSegMasks = {
    {100, 100, 256, 272}, {128, 160, 320, 320}, {432, 40, 560, 176}, {500, 0, 640, 80}};
const std::vector<Want> kSegDetections = {{"breaker", 0.9f, 100, 100, 156, 172},
                                          {"transformer", 0.7f, 128, 160, 192, 160},
                                          {"transformer", 0.6f, 432, 40, 128, 136},
                                          {"breaker", 0.5f, 500, 0, 140, 80}};
// The det fixtures' boxes (image pixels, clipped), which are also their ROIs.
const std::vector<Rect> kBoxes = {{100, 100, 300, 300}, {120, 120, 320, 320}, {400, 40, 560, 200}, {500, 0, 640, 120}};
const std::vector<Want> kBoxDetections = {{"breaker", 0.9f, 100, 100, 200, 200},
                                          {"transformer", 0.7f, 120, 120, 200, 200},
                                          {"transformer", 0.6f, 400, 40, 160, 160},
                                          {"breaker", 0.5f, 500, 0, 140, 120}};

std::string loadError(const NetworkSegmenterConfig& c)
{
  try
  {
    NetworkSegmenter s(c);
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(NetworkSegmenter, LayoutsAreDetectedFromTheOutputShapes)
{
  const std::vector<std::pair<std::string, OutputLayout>> cases = {{"yolov8_seg.onnx", OutputLayout::yolov8_seg},
                                                                   {"yolov8_det.onnx", OutputLayout::yolov8_det},
                                                                   {"yolov5_seg.onnx", OutputLayout::yolov5_seg},
                                                                   {"yolov5_det.onnx", OutputLayout::yolov5_det},
                                                                   {"yolox.onnx", OutputLayout::yolox}};
  for (const auto& c : cases)
  {
    NetworkSegmenter s(configFor(c.first));
    EXPECT_EQ(s.layout(), c.second) << c.first << ": " << outputLayoutName(s.layout());
    EXPECT_EQ(s.numClasses(), 2) << c.first;
  }
}

TEST(NetworkSegmenter, Yolov8SegMasksAreExactRectanglesInTheImageGrid)
{
  NetworkSegmenter s(configFor("yolov8_seg.onnx"));
  const InstanceMasks m = s.segment(Image(640, 480).view());
  expectLabels(m, 640, 480, kSegMasks, true);
  expectDetections(m, kSegDetections);
  const NetworkSegmenter::Timing t = s.lastTiming();
  EXPECT_GT(t.preprocess_ms, 0.0);
  EXPECT_GT(t.network_ms, 0.0);
  EXPECT_GT(t.postprocess_ms, 0.0);
}

TEST(NetworkSegmenter, Yolov5SegMasksAreExactRectanglesInTheImageGrid)
{
  NetworkSegmenter s(configFor("yolov5_seg.onnx"));
  const InstanceMasks m = s.segment(Image(640, 480).view());
  expectLabels(m, 640, 480, kSegMasks, true);
  expectDetections(m, kSegDetections);  // scores = objectness x class (one row passes on its class alone: not kept)
}

TEST(NetworkSegmenter, DetectionLayoutsLabelTheBoxes)
{
  for (const std::string name : {"yolov8_det.onnx", "yolov5_det.onnx", "yolox.onnx"})
  {
    SCOPED_TRACE(name);
    NetworkSegmenter s(configFor(name));
    const InstanceMasks m = s.segment(Image(640, 480).view());
    expectLabels(m, 640, 480, kBoxes);
    expectDetections(m, kBoxDetections);
  }
}

TEST(NetworkSegmenter, ScaledImagesAreUnLetterboxed)
{
  // 1280x960 into 640x640: scale 0.5, 80 rows of padding above; image = (input - (0, 80)) * 2.
  NetworkSegmenter s(configFor("yolov8_det.onnx"));
  const InstanceMasks m = s.segment(Image(1280, 960).view());
  expectLabels(m, 1280, 960, {{200, 200, 600, 600}, {240, 240, 640, 640}, {800, 80, 1120, 400}, {1000, 0, 1280, 240}});
  ASSERT_EQ(m.detections.size(), 4u);
  EXPECT_EQ(m.detections[3].roi_width, 280);
  // YOLOX pads below and right, and scales the same way: image = input * 2.
  NetworkSegmenter x(configFor("yolox.onnx"));
  const InstanceMasks mx = x.segment(Image(1280, 960).view());
  expectLabels(mx, 1280, 960, {{200, 200, 600, 600}, {240, 240, 640, 640}, {800, 80, 1120, 400}, {1000, 0, 1280, 240}});
}

TEST(NetworkSegmenter, ClassAgnosticNmsSuppressesAcrossClasses)
{
  NetworkSegmenterConfig c = configFor("yolov8_seg.onnx");
  c.class_agnostic_nms = true;
  NetworkSegmenter s(c);
  const InstanceMasks m = s.segment(Image(640, 480).view());
  expectLabels(m, 640, 480, {kSegMasks[0], kSegMasks[2], kSegMasks[3]}, true);
  expectDetections(m, {{"breaker", 0.9f, 100, 100, 156, 172},
                       {"transformer", 0.6f, 432, 40, 128, 136},
                       {"breaker", 0.5f, 500, 0, 140, 80}});
}

TEST(NetworkSegmenter, NmsThresholdAboveTheOverlapKeepsBoth)
{
  NetworkSegmenterConfig c = configFor("yolov8_det.onnx");
  c.nms_threshold = 0.8f;  // the two breakers overlap with IoU 0.79
  NetworkSegmenter s(c);
  const InstanceMasks m = s.segment(Image(640, 480).view());
  ASSERT_EQ(m.detections.size(), 5u);
  EXPECT_NEAR(m.detections[1].score, 0.8f, 1e-6);
  EXPECT_EQ(m.detections[1].roi_x, 112);
  EXPECT_EQ(m.detections[1].roi_y, 112);
}

TEST(NetworkSegmenter, ScoreThresholdAndMaxDetections)
{
  NetworkSegmenterConfig c = configFor("yolov8_det.onnx");
  c.score_threshold = 0.55f;
  {
    NetworkSegmenter s(c);
    const InstanceMasks m = s.segment(Image(640, 480).view());
    expectDetections(m, {kBoxDetections[0], kBoxDetections[1], kBoxDetections[2]});
  }
  c.score_threshold = 0.15f;  // the low box (0.2) now passes
  {
    NetworkSegmenter s(c);
    const InstanceMasks m = s.segment(Image(640, 480).view());
    ASSERT_EQ(m.detections.size(), 5u);
    EXPECT_NEAR(m.detections[4].score, 0.2f, 1e-6);
    EXPECT_EQ(m.detections[4].roi_x, 20);
    EXPECT_EQ(m.detections[4].roi_y, 420);
  }
  c.score_threshold = 0.25f;
  c.max_detections = 2;
  NetworkSegmenter s(c);
  expectDetections(s.segment(Image(640, 480).view()), {kBoxDetections[0], kBoxDetections[1]});
}

TEST(NetworkSegmenter, MaskThresholdIsOnTheSigmoid)
{
  NetworkSegmenterConfig c = configFor("yolov8_seg.onnx");
  c.mask_threshold = 0.99999f;  // above sigmoid(10): every mask empty, every detection dropped
  NetworkSegmenter s(c);
  const InstanceMasks m = s.segment(Image(640, 480).view());
  EXPECT_TRUE(m.detections.empty());
  for (const std::uint16_t v : m.labels) ASSERT_EQ(v, 0);
}

TEST(NetworkSegmenter, ClassNamesAndClassMap)
{
  NetworkSegmenterConfig c = configFor("yolov8_det.onnx");
  c.class_map = {{"breaker", "circuit_breaker"}, {"unused", "x"}};
  NetworkSegmenter s(c);
  const InstanceMasks m = s.segment(Image(640, 480).view());
  ASSERT_EQ(m.detections.size(), 4u);
  EXPECT_EQ(m.detections[0].class_name, "circuit_breaker");
  EXPECT_EQ(m.detections[1].class_name, "transformer");
  c.class_names.clear();  // no names: class_<k>, then the map
  c.class_map = {{"class_1", "transformer"}};
  NetworkSegmenter unnamed(c);
  const InstanceMasks u = unnamed.segment(Image(640, 480).view());
  ASSERT_EQ(u.detections.size(), 4u);
  EXPECT_EQ(u.detections[0].class_name, "class_0");
  EXPECT_EQ(u.detections[1].class_name, "transformer");
}

TEST(NetworkSegmenter, ImageEncodings)
{
  NetworkSegmenter s(configFor("yolov8_seg.onnx"));
  for (const ImageView::Encoding e : {ImageView::Encoding::rgb8, ImageView::Encoding::bgr8, ImageView::Encoding::mono8})
  {
    const InstanceMasks m = s.segment(Image(640, 480, e).view());
    expectLabels(m, 640, 480, kSegMasks, true);
    expectDetections(m, kSegDetections);
  }
}

TEST(NetworkSegmenter, BadImageViewsGiveAnEmptyResultOfTheImageSize)
{
  NetworkSegmenter s(configFor("yolov8_seg.onnx"));
  ImageView no_data = Image(640, 480).view();
  no_data.data = nullptr;
  InstanceMasks m = s.segment(no_data);
  EXPECT_EQ(m.width, 640);
  EXPECT_EQ(m.height, 480);
  EXPECT_EQ(m.labels.size(), 640u * 480u);
  EXPECT_TRUE(m.detections.empty());
  const Image image(640, 480);
  ImageView short_step = image.view();
  short_step.step = 100;
  m = s.segment(short_step);
  EXPECT_EQ(m.labels.size(), 640u * 480u);
  EXPECT_TRUE(m.detections.empty());
  ImageView empty = image.view();
  empty.width = 0;
  m = s.segment(empty);
  EXPECT_EQ(m.width, 0);
  EXPECT_TRUE(m.labels.empty());
  ImageView negative = image.view();
  negative.height = -3;
  m = s.segment(negative);
  EXPECT_TRUE(m.labels.empty());
}

TEST(NetworkSegmenter, RowPaddingIsHonoured)
{
  // A 640x480 image in rows of 2000 bytes (step > width * 3).
  std::vector<std::uint8_t> data(2000 * 480, 7);
  ImageView v;
  v.data = data.data();
  v.width = 640;
  v.height = 480;
  v.step = 2000;
  NetworkSegmenter s(configFor("yolov8_seg.onnx"));
  expectLabels(s.segment(v), 640, 480, kSegMasks, true);
}

TEST(NetworkSegmenter, ClassNamesCountMustMatchTheNetwork)
{
  NetworkSegmenterConfig c = configFor("yolov8_seg.onnx");
  c.class_names = {"breaker", "transformer", "disconnector"};
  const std::string e = loadError(c);
  EXPECT_NE(e.find("3 class names"), std::string::npos) << e;
  EXPECT_NE(e.find("2 classes"), std::string::npos) << e;
  EXPECT_NE(e.find("yolov8_seg.onnx"), std::string::npos) << e;
}

TEST(NetworkSegmenter, MissingModelFile)
{
  NetworkSegmenterConfig c = configFor("no_such_model.onnx");
  const std::string e = loadError(c);
  EXPECT_NE(e.find("no_such_model.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("cannot be read"), std::string::npos) << e;
}

TEST(NetworkSegmenter, CorruptModelFileNamesOpenCvAndTheAdvice)
{
  NetworkSegmenterConfig c = configFor("classes.txt");  // not an ONNX file
  const std::string e = loadError(c);
  EXPECT_NE(e.find("classes.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("OpenCV " CV_VERSION " cannot import"), std::string::npos) << e;
}

TEST(NetworkSegmenter, BroadcastingAddOfYolov8HeadsIsAClearError)
{
#if CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR >= 7)
  GTEST_SKIP() << "OpenCV " CV_VERSION " runs broadcasting Adds";
#endif
  NetworkSegmenterConfig c = configFor("broadcast_add.onnx");
  c.input_width = c.input_height = 64;
  c.class_names.clear();
  const std::string e = loadError(c);
  EXPECT_NE(e.find("broadcast_add.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("OpenCV " CV_VERSION), std::string::npos) << e;
  EXPECT_NE(e.find("imported this model but cannot run it"), std::string::npos) << e;
  EXPECT_NE(e.find("OpenCV < 4.7 cannot run the anchor-free head of Ultralytics exports"), std::string::npos) << e;
  EXPECT_NE(e.find("export the original YOLOv5 or YOLOX at opset 11 or 12"), std::string::npos) << e;
}

TEST(NetworkSegmenter, ShapeArithmeticOfUnsimplifiedYolov8ExportsIsAClearImportError)
{
#if CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR >= 7)
  GTEST_SKIP() << "OpenCV " CV_VERSION " imports the shape arithmetic of chunk()";
#endif
  NetworkSegmenterConfig c = configFor("chunk_shape_add.onnx");
  c.input_width = c.input_height = 64;
  c.class_names.clear();
  const std::string e = loadError(c);
  EXPECT_NE(e.find("chunk_shape_add.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("OpenCV " CV_VERSION " cannot import this model"), std::string::npos) << e;
  EXPECT_NE(e.find("OpenCV >= 4.8 (Debian 13 has 4.10)"), std::string::npos) << e;
}

TEST(NetworkSegmenter, UnknownLayoutNamesTheFileAndTheShapes)
{
  const std::string e = loadError(configFor("unknown_layout.onnx"));
  EXPECT_NE(e.find("unknown_layout.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 100, 7]"), std::string::npos) << e;
  EXPECT_NE(e.find("8400"), std::string::npos) << e;
}

TEST(NetworkSegmenter, ForcedLayoutIsCheckedAgainstTheShapes)
{
  NetworkSegmenterConfig c = configFor("yolov8_det.onnx");
  c.layout = OutputLayout::yolov8_seg;
  EXPECT_NE(loadError(c).find("prototype"), std::string::npos) << loadError(c);
  c.layout = OutputLayout::yolox;
  EXPECT_NE(loadError(c).find("[1, 6, 8400]"), std::string::npos) << loadError(c);
  c = configFor("yolov5_det.onnx");
  c.layout = OutputLayout::yolov5_det;  // forced, the same as detected
  NetworkSegmenter s(c);
  expectDetections(s.segment(Image(640, 480).view()), kBoxDetections);
}

TEST(NetworkSegmenter, ConfigIsValidated)
{
  NetworkSegmenterConfig c = configFor("yolov8_det.onnx");
  c.input_width = 100;
  EXPECT_NE(loadError(c).find("multiples of 32"), std::string::npos);
  c = configFor("yolov8_det.onnx");
  c.max_detections = 70000;
  EXPECT_NE(loadError(c).find("max_detections"), std::string::npos);
  c = configFor("yolov8_det.onnx");
  c.score_threshold = std::nanf("");
  EXPECT_NE(loadError(c).find("score_threshold"), std::string::npos);
  c.model_file.clear();
  EXPECT_NE(loadError(c).find("model_file"), std::string::npos);
}

TEST(NetworkSegmenter, LayoutNamesRoundTrip)
{
  for (const OutputLayout l : {OutputLayout::automatic, OutputLayout::yolov8_seg, OutputLayout::yolov8_det,
                               OutputLayout::yolov5_seg, OutputLayout::yolov5_det, OutputLayout::yolox})
  {
    OutputLayout back = OutputLayout::yolox;
    ASSERT_TRUE(parseOutputLayout(outputLayoutName(l), back));
    EXPECT_EQ(back, l);
  }
  OutputLayout l;
  EXPECT_TRUE(parseOutputLayout("automatic", l));
  EXPECT_EQ(l, OutputLayout::automatic);
  EXPECT_FALSE(parseOutputLayout("yolov9", l));
}

namespace
{
/// tiny_conv_image() of the script: bgr8 64x64, pixel (x, y) channel c = (5x + 3y + 40c) mod 256.
Image tinyConvImage()
{
  Image image(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c)
        image.data[(y * 64 + x) * 3 + c] = static_cast<std::uint8_t>((5 * x + 3 * y + 40 * c) % 256);
  return image;
}
}  // namespace

TEST(NetworkSegmenter, TinyConvNetMatchesNumpy)
{
  std::ifstream in(fixture("tiny_conv_yolov8_det_expected.txt"));
  ASSERT_TRUE(in.good());
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line))
  {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::vector<double> row;
    for (double v; s >> v;) row.push_back(v);
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 7u);
  const std::vector<double> best = rows[0];
  ASSERT_EQ(best.size(), 7u);

  // OpenCV's inference against numpy's, on the blob the script used (RGB / 255).
  const Image image = tinyConvImage();
  cv::dnn::Net net = cv::dnn::readNetFromONNX(fixture("tiny_conv_yolov8_det.onnx"));
  const int sizes[] = {1, 3, 64, 64};
  cv::Mat blob(4, sizes, CV_32F);
  for (int p = 0; p < 3; ++p)
    for (int i = 0; i < 64 * 64; ++i) blob.ptr<float>()[p * 4096 + i] = image.data[i * 3 + (2 - p)] / 255.0f;
  net.setInput(blob);
  const cv::Mat out = net.forward();
  ASSERT_EQ(out.dims, 3);
  ASSERT_EQ(out.size[1], 6);
  ASSERT_EQ(out.size[2], 64);
  double worst = 0;
  for (int c = 0; c < 6; ++c)
  {
    ASSERT_EQ(rows[1 + c].size(), 64u);
    for (int i = 0; i < 64; ++i)
      worst =
          std::max(worst, std::abs(out.ptr<float>()[c * 64 + i] - rows[1 + c][i]) / (1.0 + std::abs(rows[1 + c][i])));
  }
  EXPECT_LT(worst, 1e-4);

  // The whole front end (its own pre-processing) finds numpy's best box first.
  NetworkSegmenterConfig c;
  c.model_file = fixture("tiny_conv_yolov8_det.onnx");
  c.input_width = c.input_height = 64;
  c.score_threshold = 0.0f;
  NetworkSegmenter s(c);
  EXPECT_EQ(s.layout(), OutputLayout::yolov8_det);
  const InstanceMasks m = s.segment(image.view());
  ASSERT_FALSE(m.detections.empty());
  const Detection2D& d = m.detections[0];
  EXPECT_EQ(d.class_name, "class_" + std::to_string(static_cast<int>(best[1])));
  EXPECT_NEAR(d.score, best[2], 1e-4);
  const double x0 = best[3] - best[5] / 2, y0 = best[4] - best[6] / 2;
  EXPECT_NEAR(d.roi_x, std::max(0.0, x0), 1.0);
  EXPECT_NEAR(d.roi_y, std::max(0.0, y0), 1.0);
  EXPECT_NEAR(d.roi_x + d.roi_width, std::min(64.0, x0 + best[5]), 1.0);
  EXPECT_NEAR(d.roi_y + d.roi_height, std::min(64.0, y0 + best[6]), 1.0);
}

TEST(ReadClassNames, TextFileSkipsBlankAndCommentLines)
{
  EXPECT_EQ(readClassNames(fixture("classes.txt")), (std::vector<std::string>{"breaker", "transformer"}));
}

TEST(ReadClassNames, YoloDataYamlAsMapOrList)
{
  EXPECT_EQ(readClassNames(fixture("classes.yaml")), (std::vector<std::string>{"breaker", "transformer"}));
  const std::string path = testing::TempDir() + "sp_names_list.yaml";
  std::ofstream(path) << "names: [a, b, c]\n";
  EXPECT_EQ(readClassNames(path), (std::vector<std::string>{"a", "b", "c"}));
  std::ofstream(path) << "names:\n  0: a\n  2: c\n";
  EXPECT_THROW(readClassNames(path), ConfigError);
  std::ofstream(path) << "nc: 2\n";
  EXPECT_THROW(readClassNames(path), ConfigError);
}

TEST(ReadClassNames, MissingFileNamesIt)
{
  try
  {
    readClassNames("/nonexistent/names.txt");
    FAIL() << "no error";
  }
  catch (const ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/names.txt"), std::string::npos);
  }
}
