// The chain on the real scenes of ../shared/data/boxes (README there): no ground truth, so it checks what
// can be checked. Skipped, saying so, where the folder is absent.
#include "substation_perception/chain/cuboid_pipeline.h"
#include "substation_perception/io/scene_folder.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <dirent.h>
#include <ftw.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#ifndef SP_SHARED_DIR
#ifdef SP_SOURCE_DIR
#define SP_SHARED_DIR SP_SOURCE_DIR "/../shared"
#else
#define SP_SHARED_DIR "../shared"
#endif
#endif

namespace sp = substation_perception::core;

namespace
{
const std::string kRoot = std::string(SP_SHARED_DIR) + "/data/boxes";

bool isDir(const std::string& p)
{
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::vector<std::string> sceneDirs()
{
  std::vector<std::string> out;
  DIR* d = ::opendir(kRoot.c_str());
  if (d == nullptr) return out;
  while (const dirent* e = ::readdir(d))
  {
    const std::string name = e->d_name;
    struct stat st;
    if (name[0] != '.' && ::stat((kRoot + "/" + name + "/cloud.pcd").c_str(), &st) == 0) out.push_back(name);
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

/// Reads and fits a scene once per test binary.
struct Fitted
{
  sp::SceneFolder scene;
  sp::FrameFit fit;
};

// Takes a C string: gcc 14's -Wdangling-reference takes a reference returned from a call with a temporary
// std::string argument for one into that temporary (the cache outlives it).
const Fitted& fitted(const char* name)
{
  static std::map<std::string, Fitted> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Fitted f;
  f.scene = sp::readSceneFolder(kRoot + "/" + name);
  static const sp::Catalog catalog = sp::Catalog::load(kRoot + "/catalog.yaml");
  f.fit = sp::fitCuboids(f.scene.cloud(), f.scene.labelView(), f.scene.instances, catalog, sp::CuboidPipelineConfig());
  return cache.emplace(name, std::move(f)).first->second;
}

const Fitted& fitted(const std::string& name)
{
  return fitted(name.c_str());
}

const sp::InstanceFit& instance(const Fitted& f, int id)
{
  for (const sp::InstanceFit& i : f.fit.instances)
    if (i.id == id) return i;
  throw std::runtime_error("no instance " + std::to_string(id));
}

/// The dominant plane of the background (the floor or table) of a scene.
sp::PlaneFace backgroundPlane(const sp::SceneFolder& s)
{
  std::vector<int> idx;
  for (int i = 0; i < s.width * s.height; i += 3)
    if (s.labels[i] == 0 && std::isfinite(s.points[4 * i + 2])) idx.push_back(i);
  sp::PlaneSegmentationConfig c;
  c.max_planes = 1;
  c.distance_threshold = 0.01;
  const sp::PlaneSegmentationResult r = sp::segmentPlanes(s.cloud(), idx, c);
  EXPECT_TRUE(r.ok()) << r.message;
  return r.faces.front();
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / M_PI;
}

#define SKIP_WITHOUT_DATA()                                                                           \
  if (!isDir(kRoot)) GTEST_SKIP() << "no real scenes: " << kRoot << " is absent (set SP_SHARED_DIR)"; \
  (void)0
}  // namespace

TEST(RealScenes, EveryInstanceOfEveryScene)
{
  SKIP_WITHOUT_DATA();
  const std::vector<std::string> scenes = sceneDirs();
  ASSERT_GE(scenes.size(), 12u);
  int instances = 0;
  std::printf("%-28s %3s %-16s %-10s %-7s %7s %7s %5s %9s %6s %6s\n", "scene", "id", "class", "face", "partial",
              "side_u", "side_v", "fill", "mismatch", "planes", "t_ms");
  for (const std::string& name : scenes)
  {
    const Fitted& f = fitted(name);
    EXPECT_EQ(f.fit.status, sp::FitStatus::kOk) << name << ": " << f.fit.message;
    for (const sp::InstanceFit& i : f.fit.instances)
    {
      ++instances;
      SCOPED_TRACE(name + " instance " + std::to_string(i.id));
      ASSERT_TRUE(i.ok()) << i.message;
      const sp::FaceRectangle& r = i.rectangles.front();
      EXPECT_GT(r.extents.y(), 0.02);
      // Boxes partly behind another (mosd_learn00/17/21) cover as little as a fifth of their rectangle.
      EXPECT_GT(r.fill_ratio, 0.15);
      EXPECT_LT(i.planes.faces.front().rms, 0.004);
      std::printf("%-28s %3d %-16s %-10s %-7s %7.3f %7.3f %5.2f %9.4f %6zu %6.2f\n", name.c_str(), i.id,
                  i.class_name.c_str(), i.cuboid.face.c_str(), i.cuboid.partial ? "yes" : "no", r.extents.x(),
                  r.extents.y(), r.fill_ratio, i.cuboid.dimension_mismatch, i.planes.faces.size(), i.times.total());
    }
  }
  EXPECT_EQ(instances, 24);
}

TEST(RealScenes, SixDofFaceSidesMatchTheNominalCatalogBox)
{
  SKIP_WITHOUT_DATA();
  // 004_sugar_box: every whole side within 2 cm of the catalog. 003_cracker_box: its mask covers only part
  // of the box (unmasked points continue the fitted faces; README: the class is nominal, the face ~1.5 cm
  // off): 3.5 cm, and the result must say partial.
  const struct
  {
    const char* scene;
    double tolerance;
  } cases[] = {{"6dof_sugar", 0.02}, {"6dof_cheezit", 0.035}};
  for (const auto& c : cases)
  {
    const sp::InstanceFit& i = instance(fitted(c.scene), 1);
    ASSERT_TRUE(i.ok()) << i.message;
    EXPECT_TRUE(i.cuboid.known_class);
    std::printf("%s: face %s, dimension mismatch %.1f mm, faces used %d, partial %d\n", c.scene, i.cuboid.face.c_str(),
                1000.0 * i.cuboid.dimension_mismatch, i.cuboid.faces_used, i.cuboid.partial ? 1 : 0);
    EXPECT_LT(i.cuboid.dimension_mismatch, c.tolerance) << c.scene;
  }
  EXPECT_TRUE(instance(fitted("6dof_cheezit"), 1).cuboid.partial);
  EXPECT_GE(instance(fitted("6dof_sugar"), 1).cuboid.faces_used, 2);
}

TEST(RealScenes, ConsecutiveGrabberFramesAgree)
{
  SKIP_WITHOUT_DATA();
  // The camera shifts ~1 cm parallel to the floor between these frames (the floor plane stays put while
  // both boxes move alike), so the check is on quantities the camera motion leaves alone: the face's sides,
  // its tilt and height against the floor, and its distance to the other box's plane.
  const char* frames[] = {"pcltest_grabber_142255_814", "pcltest_grabber_142256_068", "pcltest_grabber_142256_332"};
  std::vector<double> side_u, side_v, tilt, height, gap;
  Eigen::Vector3d carton_normal = Eigen::Vector3d::Zero();
  for (const char* name : frames)
  {
    const Fitted& f = fitted(name);
    const sp::PlaneFace floor = backgroundPlane(f.scene);
    const sp::InstanceFit& box = instance(f, 1);
    const sp::InstanceFit& carton = instance(f, 2);
    ASSERT_TRUE(box.ok() && carton.ok());
    const sp::FaceRectangle& r = box.rectangles.front();
    side_u.push_back(r.extents.x());
    side_v.push_back(r.extents.y());
    tilt.push_back(angleDeg(r.normal, floor.normal));
    height.push_back(floor.distance(r.center));
    // The same carton face in every frame (the camera turns by a fraction of a degree between them): the
    // first frame's dominant face, then the face most parallel to it. Which face is dominant depends on
    // how much of the carton the image border cuts.
    const sp::PlaneFace* top = &carton.planes.faces.front();
    if (carton_normal.isZero()) carton_normal = top->normal;
    for (const sp::PlaneFace& p : carton.planes.faces)
      if (angleDeg(p.normal, carton_normal) < angleDeg(top->normal, carton_normal)) top = &p;
    ASSERT_LT(angleDeg(top->normal, carton_normal), 3.0) << name << ": the carton face is not seen";
    gap.push_back(top->distance(r.center));
    std::printf(
        "%s: product_box face %.4f x %.4f m, %.2f deg to the floor, %.4f m above it, %.4f m from the carton's "
        "plane\n",
        name, side_u.back(), side_v.back(), tilt.back(), height.back(), gap.back());
  }
  const auto spread = [](const std::vector<double>& v)
  { return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end()); };
  EXPECT_LT(spread(side_u), 0.005);
  EXPECT_LT(spread(side_v), 0.005);
  EXPECT_LT(spread(tilt), 0.5);
  EXPECT_LT(spread(height), 0.003);
  EXPECT_LT(spread(gap), 0.005);
}

TEST(RealScenes, StackedBoxesShareAPlane)
{
  SKIP_WITHOUT_DATA();
  // Stacks read off the scenes: (lower, upper) ids. The upper box's vertical faces end on the lower box's
  // top plane, and the top faces are parallel.
  const struct
  {
    const char* scene;
    int lower, upper;
  } stacks[] = {{"mosd_learn17", 1, 2},
                {"mosd_learn21", 1, 2},
                {"mosd_learn21", 2, 3},
                {"mosd_learn23", 1, 2},
                {"mosd_learn23", 2, 3}};
  const auto topFace = [](const sp::InstanceFit& i, const Eigen::Vector3d& up) -> const sp::PlaneFace&
  {
    std::size_t best = 0;
    for (std::size_t k = 1; k < i.planes.faces.size(); ++k)
      if (std::abs(i.planes.faces[k].normal.dot(up)) > std::abs(i.planes.faces[best].normal.dot(up))) best = k;
    return i.planes.faces[best];
  };
  for (const auto& s : stacks)
  {
    SCOPED_TRACE(std::string(s.scene) + " " + std::to_string(s.upper) + " on " + std::to_string(s.lower));
    const Fitted& f = fitted(s.scene);
    const Eigen::Vector3d up = backgroundPlane(f.scene).normal;  // the table
    const sp::InstanceFit& lower = instance(f, s.lower);
    const sp::InstanceFit& upper = instance(f, s.upper);
    ASSERT_TRUE(lower.ok() && upper.ok());
    const sp::PlaneFace& top = topFace(lower, up);
    EXPECT_LT(angleDeg(top.normal, topFace(upper, up).normal), 3.0);
    double best = 1.0;
    for (const sp::FaceRectangle& r : upper.rectangles)
    {
      if (std::abs(r.normal.dot(top.normal)) > 0.3) continue;  // only the vertical faces
      std::vector<double> d;
      for (const Eigen::Vector3d& c : r.corners) d.push_back(top.distance(c));
      std::sort(d.begin(), d.end());
      best = std::min(best, std::max(std::abs(d[0]), std::abs(d[1])));  // its two lowest corners
    }
    std::printf("%s: box %d stands %.1f mm from box %d's top plane\n", s.scene, s.upper, 1000.0 * best, s.lower);
    EXPECT_LT(best, 0.012);
  }
}

namespace
{
void copyFile(const std::string& from, const std::string& to)
{
  std::ifstream in(from, std::ios::binary);
  std::ofstream out(to, std::ios::binary);
  out << in.rdbuf();
}
}  // namespace

TEST(RealScenes, ADepthPngTwinFitsTheSameCuboids)
{
  // Robots' people export depth.png (16-bit mm) + color.png from bags instead of clouds: each scene's twin, made
  // here from its cloud, must fit within what the millimetres change.
  SKIP_WITHOUT_DATA();
  char tmpl[] = "/tmp/sp_depth_twin_XXXXXX";
  const char* tmp = ::mkdtemp(tmpl);
  ASSERT_NE(tmp, nullptr);
  static const sp::Catalog catalog = sp::Catalog::load(kRoot + "/catalog.yaml");
  double worst_t = 0.0, worst_r = 0.0;
  int compared = 0;
  for (const std::string& name : sceneDirs())
  {
    const Fitted& f = fitted(name);
    const std::string twin = std::string(tmp) + "/" + name;
    ASSERT_EQ(::mkdir(twin.c_str(), 0755), 0);
    cv::Mat depth(f.scene.height, f.scene.width, CV_16UC1, cv::Scalar(0)), bgr(f.scene.height, f.scene.width, CV_8UC3);
    for (int v = 0; v < f.scene.height; ++v)
      for (int u = 0; u < f.scene.width; ++u)
      {
        const float* p = &f.scene.points[4 * (static_cast<std::size_t>(v) * f.scene.width + u)];
        depth.at<std::uint16_t>(v, u) = sp::toMillimetres(p[2]);
        std::uint32_t rgb;
        std::memcpy(&rgb, &p[3], 4);
        bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff);
      }
    ASSERT_TRUE(cv::imwrite(twin + "/depth.png", depth));
    ASSERT_TRUE(cv::imwrite(twin + "/color.png", bgr));
    for (const char* file : {"labels.png", "instances.yaml", "camera_info.yaml"})
      copyFile(kRoot + "/" + name + "/" + file, twin + "/" + file);
    const sp::SceneFolder s = sp::readSceneFolder(twin);
    ASSERT_FALSE(s.depth_mm.empty()) << name;
    EXPECT_TRUE(s.cloud().isDepthImage());
    EXPECT_TRUE(s.has_colour);
    EXPECT_EQ(std::memcmp(&s.points[3], &f.scene.points[3], sizeof(float)), 0);  // the rgb came through
    const sp::FrameFit fit = sp::fitCuboids(s.cloud(), s.labelView(), s.instances, catalog, sp::CuboidPipelineConfig());
    ASSERT_EQ(fit.instances.size(), f.fit.instances.size()) << name;
    for (std::size_t i = 0; i < fit.instances.size(); ++i)
    {
      const sp::InstanceFit& a = f.fit.instances[i];
      const sp::InstanceFit& b = fit.instances[i];
      SCOPED_TRACE(name + " instance " + std::to_string(a.id));
      ASSERT_EQ(a.ok(), b.ok()) << b.message;
      if (!a.ok() || a.cuboid.face != b.cuboid.face) continue;
      ++compared;
      const double t = (a.cuboid.position - b.cuboid.position).norm();
      const double r = Eigen::AngleAxisd(a.cuboid.rotation.transpose() * b.cuboid.rotation).angle() * 180.0 / M_PI;
      worst_t = std::max(worst_t, t);
      worst_r = std::max(worst_r, r);
      EXPECT_LT(t, 0.003);
      EXPECT_LT(r, 1.0);
    }
  }
  std::printf("depth.png twins: %d cuboids compared, largest differences %.2f mm, %.3f deg\n", compared,
              1000.0 * worst_t, worst_r);
  EXPECT_GE(compared, 20);
  ::nftw(
      tmp, [](const char* p, const struct stat*, int, struct FTW*) { return ::remove(p); }, 16, FTW_DEPTH | FTW_PHYS);
}
