// scene_folder: write a frame as a scene folder, read it back bit for bit; errors name the file.
#include "substation_perception/common/config_error.h"
#include "substation_perception/io/scene_folder.h"
#include "synthetic_frame.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <ftw.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
int removeEntry(const char* path, const struct stat*, int, struct FTW*)
{
  return ::remove(path);
}

/// A fresh directory under /tmp, removed with everything in it when the test ends.
class TempDir
{
public:
  TempDir()
  {
    char tmpl[] = "/tmp/sp_scene_folder_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    EXPECT_NE(d, nullptr);
    path_ = d ? d : "";
  }
  ~TempDir()
  {
    if (!path_.empty()) ::nftw(path_.c_str(), removeEntry, 16, FTW_DEPTH | FTW_PHYS);
  }
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

sp::SceneFolder sampleScene()
{
  sp::testing::SynthBox b;
  b.R = sp::testing::uprightFacing(20.0);
  const sp::testing::SynthFrame f = sp::testing::render({b}, {}, 0.0026, 3);
  sp::SceneFolder s;
  s.width = f.camera.width;
  s.height = f.camera.height;
  s.camera = f.camera;
  s.points = f.points;
  s.labels = f.labels;
  sp::Detection2D d;
  d.id = 1;
  d.class_name = "cabinet";
  d.score = 0.75f;
  s.instances.push_back(d);
  sp::GroundTruthBox g;
  g.instance_id = 1;
  g.class_name = "cabinet";
  g.dimensions = b.dims;
  g.T_cam_box = Eigen::Isometry3d::Identity();
  g.T_cam_box.linear() = b.R;
  g.T_cam_box.translation() = b.t;
  g.T_map_box = g.T_cam_box;
  s.ground_truth.push_back(g);
  return s;
}

void expectErrorNaming(const std::string& dir, const std::string& file, const std::string& why = "")
{
  try
  {
    sp::readSceneFolder(dir);
    ADD_FAILURE() << "no error for " << file;
  }
  catch (const sp::ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(SceneFolder, WritesAndReadsBackAFrameExactly)
{
  const TempDir tmp;
  const std::string dir = tmp.path() + "/frame_0";
  const sp::SceneFolder s = sampleScene();
  sp::writeSceneFolder(dir, s, "synthetic test frame");
  const sp::SceneFolder r = sp::readSceneFolder(dir);
  EXPECT_EQ(r.name, "frame_0");
  ASSERT_EQ(r.width, s.width);
  ASSERT_EQ(r.height, s.height);
  EXPECT_EQ(std::memcmp(r.points.data(), s.points.data(), s.points.size() * sizeof(float)), 0);  // NaN too
  EXPECT_EQ(r.labels, s.labels);
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_EQ(r.instances[0].id, 1);
  EXPECT_EQ(r.instances[0].class_name, "cabinet");
  EXPECT_FLOAT_EQ(r.instances[0].score, 0.75f);
  EXPECT_DOUBLE_EQ(r.camera.fx, s.camera.fx);
  EXPECT_DOUBLE_EQ(r.camera.cy, s.camera.cy);
  ASSERT_EQ(r.ground_truth.size(), 1u);
  EXPECT_LT((r.ground_truth[0].T_cam_box.matrix() - s.ground_truth[0].T_cam_box.matrix()).norm(), 1e-8);
  EXPECT_EQ(r.ground_truth[0].dimensions, s.ground_truth[0].dimensions);
  ASSERT_NE(r.truth(1), nullptr);
  EXPECT_EQ(r.truth(2), nullptr);
  // The views read the owned buffers in place.
  const sp::CloudView c = r.cloud();
  EXPECT_TRUE(c.validate().empty());
  EXPECT_EQ(c.data, reinterpret_cast<const std::uint8_t*>(r.points.data()));
  const int i = 240 * r.width + 320;
  EXPECT_EQ(c.z(i), r.points[4 * i + 2]);
  EXPECT_EQ(r.labelView().at(320, 240), r.labels[i]);
}

TEST(SceneFolder, ReadsEightBitLabelImages)
{
  const TempDir tmp;
  const std::string dir = tmp.path() + "/eight_bit";
  const sp::SceneFolder s = sampleScene();
  sp::writeSceneFolder(dir, s);
  cv::Mat labels8(s.height, s.width, CV_8UC1);
  for (int k = 0; k < s.width * s.height; ++k) labels8.data[k] = static_cast<std::uint8_t>(s.labels[k]);
  ASSERT_TRUE(cv::imwrite(dir + "/labels.png", labels8));
  EXPECT_EQ(sp::readSceneFolder(dir).labels, s.labels);
}

TEST(SceneFolder, ErrorsNameTheFile)
{
  const TempDir tmp;
  const std::string root = tmp.path();
  expectErrorNaming(root + "/nothing_here", "cloud.pcd");

  const sp::SceneFolder s = sampleScene();
  const std::string size = root + "/size";
  sp::writeSceneFolder(size, s);
  ASSERT_TRUE(cv::imwrite(size + "/labels.png", cv::Mat(240, 320, CV_16UC1, cv::Scalar(0))));
  expectErrorNaming(size, "labels.png");

  const std::string colour = root + "/colour";
  sp::writeSceneFolder(colour, s);
  ASSERT_TRUE(cv::imwrite(colour + "/labels.png", cv::Mat(s.height, s.width, CV_8UC3, cv::Scalar(0, 0, 0))));
  expectErrorNaming(colour, "labels.png");

  const std::string yaml = root + "/yaml";
  sp::writeSceneFolder(yaml, s);
  std::ofstream(yaml + "/instances.yaml") << "- {id: -3, class: x}\n";
  expectErrorNaming(yaml, "instances.yaml");

  const std::string info = root + "/info";
  sp::writeSceneFolder(info, s);
  std::ofstream(info + "/camera_info.yaml") << "width: 640\nheight: 480\nK: [0, 0, 1]\n";
  expectErrorNaming(info, "camera_info.yaml");

  const std::string gt = root + "/gt";
  sp::writeSceneFolder(gt, s);
  std::ofstream(gt + "/gt.yaml") << "instances: {1: {class: cabinet, T_cam_box: [1, 0, 0], dims: [1, 1, 1]}}\n";
  expectErrorNaming(gt, "gt.yaml");

  const std::string garbage = root + "/garbage";
  sp::writeSceneFolder(garbage, s);
  std::ofstream(garbage + "/cloud.pcd") << "not a pcd\n";
  expectErrorNaming(garbage, "cloud.pcd");

  // depth.png folders (no cloud.pcd): 8-bit depth, and a color.png of another size.
  const std::string eight = root + "/eight";
  sp::writeSceneFolder(eight, s);
  ASSERT_EQ(std::remove((eight + "/cloud.pcd").c_str()), 0);
  ASSERT_TRUE(cv::imwrite(eight + "/depth.png", cv::Mat(s.height, s.width, CV_8UC1, cv::Scalar(7))));
  expectErrorNaming(eight, "depth.png");
  const std::string small = root + "/small";
  sp::writeSceneFolder(small, s);
  ASSERT_EQ(std::remove((small + "/cloud.pcd").c_str()), 0);
  ASSERT_TRUE(cv::imwrite(small + "/depth.png", cv::Mat(s.height, s.width, CV_16UC1, cv::Scalar(1500))));
  ASSERT_TRUE(cv::imwrite(small + "/color.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 0))));
  expectErrorNaming(small, "color.png");
}

TEST(SceneFolder, PcdHeadersMustHaveEachLineOnceInOrder)
{
  // PCL acts on each header line as it comes: a repeated or misplaced one left its buffer smaller than its writes.
  const TempDir tmp;
  const sp::SceneFolder s = sampleScene();
  const auto edited = [&](const std::string& name, const std::string& from, const std::string& to)
  {
    const std::string dir = tmp.path() + "/" + name;
    sp::writeSceneFolder(dir, s);
    std::ifstream in(dir + "/cloud.pcd", std::ios::binary);
    std::string pcd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = pcd.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) pcd.replace(at, from.size(), to);
    std::ofstream(dir + "/cloud.pcd", std::ios::binary) << pcd;
    return dir;
  };
  expectErrorNaming(edited("repeated", "\nDATA", "\nWIDTH 99999\nDATA"), "cloud.pcd", "repeated or out of order");
  expectErrorNaming(edited("order", "\nWIDTH", "\nDATA binary\nWIDTH"), "cloud.pcd", "PCD header");
  expectErrorNaming(edited("points", "\nPOINTS ", "\nPOINTS 1"), "cloud.pcd", "POINTS their product");
  expectErrorNaming(edited("sizes", "\nSIZE 4", "\nSIZE 4 4"), "cloud.pcd", "same number of fields");
  EXPECT_NO_THROW(sp::readSceneFolder(edited("comment", "\nFIELDS", "\n# a comment\nFIELDS")));
  // PCL 1.13 takes keyword lines after DATA as header too: a COUNT there widened the points past their buffer.
  expectErrorNaming(edited("after_data", "DATA binary\n", "DATA binary\nCOUNT 1 1 1 4\n"), "cloud.pcd",
                    "'COUNT' after DATA");
  expectErrorNaming(edited("after_comment", "DATA binary\n", "DATA binary\n# c\n\nPOINTS 1\n"), "cloud.pcd",
                    "'POINTS' after DATA");
}

TEST(SceneFolder, PcdHeaderNumbersAreCheckedBeforePclReadsTheFile)
{
  // What the fuzzer found PCL doing with a header's numbers (rows 101-102 of doc/reliability.md): COUNT -1 spun
  // for 14 s, a huge WIDTH x HEIGHT allocated gigabytes from a 6 kB file. Each is refused before PCL sees it.
  const TempDir tmp;
  const sp::SceneFolder s = sampleScene();
  const std::string w = std::to_string(s.width), h = std::to_string(s.height);
  const std::string n = std::to_string(s.width * s.height);
  const auto edited = [&](const std::string& name, const std::vector<std::pair<std::string, std::string>>& edits)
  {
    const std::string dir = tmp.path() + "/" + name;
    sp::writeSceneFolder(dir, s);
    std::ifstream in(dir + "/cloud.pcd", std::ios::binary);
    std::string pcd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const auto& e : edits)
    {
      const std::size_t at = pcd.find(e.first);
      EXPECT_NE(at, std::string::npos) << e.first;
      if (at != std::string::npos) pcd.replace(at, e.first.size(), e.second);
    }
    std::ofstream(dir + "/cloud.pcd", std::ios::binary) << pcd;
    return dir;
  };
  expectErrorNaming(edited("count", {{"\nCOUNT 1 1 1 1\n", "\nCOUNT 1 1 1 -1\n"}}), "cloud.pcd",
                    "COUNT: each must be 1 to 65536");
  expectErrorNaming(edited("size", {{"\nSIZE 4 4 4 4\n", "\nSIZE 4 4 4 3\n"}}), "cloud.pcd",
                    "SIZE: each must be 1, 2, 4 or 8");
  expectErrorNaming(edited("huge", {{"\nWIDTH " + w + "\n", "\nWIDTH 5000\n"},
                                    {"\nHEIGHT " + h + "\n", "\nHEIGHT 5000\n"},
                                    {"\nPOINTS " + n + "\n", "\nPOINTS 25000000\n"}}),
                    "cloud.pcd", "more than 16 M points");
  expectErrorNaming(
      edited("truncated", {{"\nWIDTH " + w + "\n", "\nWIDTH " + std::to_string(2 * s.width) + "\n"},
                           {"\nPOINTS " + n + "\n", "\nPOINTS " + std::to_string(2 * s.width * s.height) + "\n"}}),
      "cloud.pcd", "truncated: the header's WIDTH x HEIGHT points do not fit in the file");
  // A key with bytes no one can read is named with them escaped, not cut at the first NUL.
  expectErrorNaming(edited("nul", {{"\nWIDTH ", std::string("\nWIDTH\0\x01 ", 9)}}), "cloud.pcd", "'WIDTH\\x00\\x01'");
}

TEST(SceneFolder, ImagesMustBePngsOfACamerasSize)
{
  // cv::imread would pick any of OpenCV's decoders from the content: only PNGs reach it, and only of a sane size.
  const TempDir tmp;
  const sp::SceneFolder s = sampleScene();
  const std::string bmp = tmp.path() + "/bmp";
  sp::writeSceneFolder(bmp, s);
  ASSERT_TRUE(cv::imwrite(bmp + "/labels.bmp", cv::Mat(s.height, s.width, CV_8UC1, cv::Scalar(0))));
  ASSERT_EQ(std::rename((bmp + "/labels.bmp").c_str(), (bmp + "/labels.png").c_str()), 0);
  expectErrorNaming(bmp, "labels.png", "not a PNG file");

  const std::string huge = tmp.path() + "/huge";
  sp::writeSceneFolder(huge, s);
  {
    // A valid PNG whose IHDR claims 100000 x 100000 pixels (the CRC is not checked before the size).
    std::ifstream in(huge + "/labels.png", std::ios::binary);
    std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(png.size(), 24u);
    const char dims[8] = {0, 1, static_cast<char>(0x86), static_cast<char>(0xa0),
                          0, 1, static_cast<char>(0x86), static_cast<char>(0xa0)};
    png.replace(16, 8, dims, 8);
    std::ofstream(huge + "/labels.png", std::ios::binary) << png;
  }
  expectErrorNaming(huge, "labels.png", "100000x100000 pixels");
}

TEST(SceneFolder, ReadsADepthPngFolderInPlace)
{
  const TempDir tmp;
  const sp::SceneFolder s = sampleScene();
  const std::string dir = tmp.path() + "/depth";
  sp::writeSceneFolder(dir, s);
  ASSERT_EQ(std::remove((dir + "/cloud.pcd").c_str()), 0);
  cv::Mat depth(s.height, s.width, CV_16UC1, cv::Scalar(0));
  depth.at<std::uint16_t>(3, 5) = 2345;
  ASSERT_TRUE(cv::imwrite(dir + "/depth.png", depth));
  const sp::SceneFolder d = sp::readSceneFolder(dir);
  ASSERT_EQ(d.width, s.width);
  EXPECT_FALSE(d.has_colour);  // no color.png
  const sp::CloudView view = d.cloud();
  ASSERT_TRUE(view.isDepthImage());
  EXPECT_EQ(view.validate(), "");
  const int i = 3 * s.width + 5;
  EXPECT_FLOAT_EQ(view.z(i), 2.345f);
  EXPECT_NEAR(view.x(i), (5 - d.camera.cx) * 2.345 / d.camera.fx, 1e-6);
  EXPECT_FLOAT_EQ(d.points[4 * static_cast<std::size_t>(i) + 2], 2.345f);  // points holds the same, back-projected
  EXPECT_FALSE(view.isValid(0));                                           // 0 mm
}

TEST(SceneFolder, WriterRejectsInconsistentBuffers)
{
  sp::SceneFolder s = sampleScene();
  s.labels.pop_back();
  const TempDir tmp;
  EXPECT_THROW(sp::writeSceneFolder(tmp.path() + "/bad", s), sp::ConfigError);
}
