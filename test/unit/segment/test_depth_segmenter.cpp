// DepthSegmenter: catalog matching by face sizes, and whole frames of the simulator scored against its truth.
#include "class_visibility.h"
#include "segmentation_score.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/io/catalog.h"
#include "substation_perception/segment/depth_segmenter.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace sp = substation_perception::core;

namespace
{
sp::Catalog catalog()
{
  return sp::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
}

sp::MeasuredFace face(double a, double b, bool long_partial = false, bool short_partial = false)
{
  sp::MeasuredFace f;
  f.long_side = std::max(a, b);
  f.short_side = std::min(a, b);
  f.long_partial = long_partial;
  f.short_partial = short_partial;
  return f;
}

/// One rendered frame of a scene, with the truth.
struct Frame
{
  sp::CameraIntrinsics camera;
  std::vector<float> points;
  std::vector<std::uint16_t> labels;
  Eigen::Vector3d up;
  std::vector<sp::GroundTruthBox, Eigen::aligned_allocator<sp::GroundTruthBox>> truth;

  Frame(const sp::Scene& scene, const Eigen::Isometry3d& T_map_cam, std::uint64_t index = 0)
  {
    const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 3);
    points.resize(4 * static_cast<std::size_t>(camera.width) * camera.height);
    labels.resize(static_cast<std::size_t>(camera.width) * camera.height);
    sp::FrameBuffers buffers;
    buffers.points = points.data();
    buffers.labels = labels.data();
    renderer.render(T_map_cam, index, buffers);
    truth = renderer.groundTruth(T_map_cam, labels.data());
    up = T_map_cam.linear().transpose() * Eigen::Vector3d::UnitZ();
  }
  sp::CloudView cloud() const { return sp::CloudView::packedXyz(points.data(), camera.width, camera.height); }
};

/// Ground-truth id -> (predicted detection, IoU) for matches at IoU >= 0.5.
std::map<std::uint16_t, std::pair<sp::Detection2D, double>> matches(const sp::InstanceMasks& masks, const Frame& f)
{
  const sp::seg_eval::OverlapTable table(masks.labels.data(), f.labels.data(), f.camera.width * f.camera.height);
  std::map<std::uint16_t, std::pair<sp::Detection2D, double>> out;
  for (const auto& m : table.match(0.5))
    for (const sp::Detection2D& d : masks.detections)
      if (d.id == m.predicted) out[m.truth] = std::make_pair(d, m.iou);
  return out;
}
}  // namespace

TEST(MatchCatalogClass, NamesTheClassWhoseFaceFits)
{
  const sp::Catalog c = catalog();
  const sp::ClassMatch front = sp::matchCatalogClass({face(0.80, 2.00)}, c, 0.15);
  EXPECT_EQ(front.class_name, "cabinet_large");
  EXPECT_NEAR(front.error, 0.0, 1e-9);
  EXPECT_FLOAT_EQ(front.score, 1.0f);
  // Two faces of a switchgear panel, measured 4 % off.
  const sp::ClassMatch two = sp::matchCatalogClass({face(1.04, 2.25), face(0.88, 2.15)}, c, 0.15);
  EXPECT_EQ(two.class_name, "switchgear");
  EXPECT_NEAR(two.error, 0.04, 1e-9);
  EXPECT_NEAR(two.score, std::exp(-2.0 * (0.04 / 0.15) * (0.04 / 0.15)), 1e-6);
}

TEST(MatchCatalogClass, PartialSidesAreLowerBounds)
{
  const sp::Catalog c = catalog();
  // A cabinet_large front cut by the image border at 1.3 m of its 2 m height: whole it would be no class.
  EXPECT_EQ(sp::matchCatalogClass({face(0.80, 1.30)}, c, 0.15).class_name, "unknown");
  EXPECT_EQ(sp::matchCatalogClass({face(0.80, 1.30, true, false)}, c, 0.15).class_name, "cabinet_large");
  // Longer than any class, partial or not: unknown, with a score far below the tolerance's 0.14.
  const sp::ClassMatch big = sp::matchCatalogClass({face(3.5, 0.8, true, true)}, c, 0.15);
  EXPECT_EQ(big.class_name, "unknown");
  EXPECT_LT(big.score, 0.01f);
  EXPECT_EQ(sp::matchCatalogClass({}, c, 0.15).class_name, "unknown");
}

TEST(MatchCatalogClass, UprightFacesMatchOnlyFrontsAndSidesAndTopsOnlyTops)
{
  const sp::Catalog c = catalog();
  using O = sp::MeasuredFace::Orientation;
  sp::MeasuredFace f = face(0.80, 0.60);  // cabinet_large's top, 0.8 x 0.6
  EXPECT_EQ(sp::matchCatalogClass({f}, c, 0.15).class_name, "cabinet_large");
  f.orientation = O::horizontal;
  EXPECT_EQ(sp::matchCatalogClass({f}, c, 0.15).class_name, "cabinet_large");
  // Standing, 0.8 m tall and 0.6 m wide: no upright class is that tall (a pedestal, say).
  f.orientation = O::long_up;
  EXPECT_EQ(sp::matchCatalogClass({f}, c, 0.15).class_name, "unknown");
  // junction_box's front is 0.4 wide and 0.5 tall: so only when the long side is the vertical one.
  sp::MeasuredFace j = face(0.50, 0.40);
  j.orientation = O::long_up;
  EXPECT_EQ(sp::matchCatalogClass({j}, c, 0.15).class_name, "junction_box");
  j.orientation = O::short_up;
  EXPECT_EQ(sp::matchCatalogClass({j}, c, 0.15).class_name, "unknown");
}

TEST(ClassVisibility, AWholeFrontTellsTheClassAFragmentDoesNot)
{
  const sp::Catalog c = catalog();
  const Eigen::Vector3d dims = c.classes().at("cabinet_large");
  // Points of the front face (y = -0.3 in the box frame, which is the camera's here), x in [x0, x1], z in [z0, z1].
  const auto view = [&](double x0, double x1, double z0, double z1)
  {
    std::vector<float> points;
    std::vector<std::uint16_t> labels;
    for (double x = x0; x <= x1 + 1e-9; x += 0.01)
      for (double z = z0; z <= z1 + 1e-9; z += 0.01)
      {
        points.insert(points.end(), {static_cast<float>(x), -0.3f, static_cast<float>(z), 0.0f});
        labels.push_back(7);
      }
    const sp::seg_eval::VisibleExtent seen = sp::seg_eval::visibleExtent(
        points.data(), 4, labels.data(), static_cast<int>(labels.size()), 7, Eigen::Isometry3d::Identity(), dims);
    return sp::seg_eval::otherClassesThatFit(seen, dims, c.classes(), "cabinet_large", 0.10);
  };
  // Whole front (0.8 x 2.0): switchgear's 0.9 and 1.0 m widths are more than 10 % off, so nothing else fits.
  EXPECT_TRUE(view(-0.4, 0.4, -1.0, 1.0).empty());
  // Height cut but the width whole: still told by the width.
  EXPECT_TRUE(view(-0.4, 0.4, -0.3, 0.5).empty());
  // Cut both ways, 0.5 x 0.8 m seen: cabinet_small and switchgear contain it too.
  const std::vector<std::string> others = view(-0.1, 0.4, -0.3, 0.5);
  EXPECT_NE(std::find(others.begin(), others.end(), "cabinet_small"), others.end());
  EXPECT_NE(std::find(others.begin(), others.end(), "switchgear"), others.end());
}

TEST(DepthSegmenter, RejectsBadConfigurationAndAnEmptyCatalog)
{
  sp::DepthSegmenterConfig bad;
  bad.cell_px = 0;
  EXPECT_THROW(sp::DepthSegmenter(bad, catalog()), sp::ConfigError);
  bad = sp::DepthSegmenterConfig();
  bad.normal_radius_cells[2] = 0;  // not increasing
  EXPECT_THROW(sp::DepthSegmenter(bad, catalog()), sp::ConfigError);
  bad = sp::DepthSegmenterConfig();
  bad.outline_noise_sigmas = -1.0;
  EXPECT_THROW(sp::DepthSegmenter(bad, catalog()), sp::ConfigError);
  EXPECT_THROW(sp::DepthSegmenter(sp::DepthSegmenterConfig(), sp::Catalog()), sp::ConfigError);
}

TEST(DepthSegmenter, BadCloudsGiveAnEmptyResultOfTheCloudsSize)
{
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  std::vector<float> nan(4 * 64 * 48, std::numeric_limits<float>::quiet_NaN());
  sp::DepthSegmenterStats stats;
  sp::InstanceMasks m = segmenter.segment(sp::CloudView::packedXyz(nan.data(), 64, 48), &stats);
  EXPECT_EQ(m.width, 64);
  EXPECT_EQ(m.height, 48);
  EXPECT_EQ(m.labels.size(), 64u * 48u);
  EXPECT_TRUE(m.detections.empty());
  EXPECT_EQ(stats.valid_cells, 0);
  // Drivers that mark no return as 0, 0, 0 (realsense's ordered_pc) are read as invalid too.
  std::vector<float> zeros(4 * 64 * 48, 0.0f);
  m = segmenter.segment(sp::CloudView::packedXyz(zeros.data(), 64, 48), &stats);
  EXPECT_TRUE(m.detections.empty());
  EXPECT_EQ(stats.valid_cells, 0);
  sp::CloudView broken = sp::CloudView::packedXyz(zeros.data(), 64, 48);
  broken.point_step = 4;  // fields outside the point
  m = segmenter.segment(broken);
  EXPECT_EQ(m.width, 64);
  EXPECT_TRUE(m.detections.empty());
}

TEST(DepthSegmenter, AWallAndAFloorAloneAreBackground)
{
  sp::Scene scene = sp::parseScene(
      "frame_id: map\nfloor: {height: 0.0}\nwalls:\n"
      "  - {name: w, from: [-4, 1], to: [4, 1], height: 3.0, thickness: 0.2}\n"
      "camera: {path: [{t: 0.0, position: [0, -2, 1.4]}]}\ncatalog_file: " +
      std::string(SP_SOURCE_DIR) + "/config/catalog.yaml\n");
  sp::CameraKeyframe k;
  k.position = Eigen::Vector3d(0.0, -2.0, 1.4);
  k.yaw_deg = 90.0;
  k.pitch_deg = 20.0;
  const Frame f(scene, sp::opticalPose(k));
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  sp::DepthSegmenterStats stats;
  const sp::InstanceMasks m = segmenter.segment(f.cloud(), &stats, f.up);
  EXPECT_TRUE(m.detections.empty()) << m.detections.size() << " instances, first " << m.detections[0].class_name
                                    << " roi " << m.detections[0].roi_x << " " << m.detections[0].roi_y << " "
                                    << m.detections[0].roi_width << " " << m.detections[0].roi_height;
  EXPECT_GE(stats.background_planes + stats.floor, 2);
}

TEST(DepthSegmenter, FindsTheCabinetOfSingleBoxAlongItsPath)
{
  const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/single_box.yaml");
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  int found = 0, frames = 0;
  for (int i = 0; i < 5; ++i)
  {
    const Frame f(scene, scene.camera_path.poseAt(4.0 * i), static_cast<std::uint64_t>(i));
    if (f.truth.empty() || f.truth[0].visible_pixels < 2000) continue;
    ++frames;
    const sp::InstanceMasks m = segmenter.segment(f.cloud(), nullptr, f.up);
    const auto found_here = matches(m, f);
    ASSERT_EQ(found_here.count(f.truth[0].instance_id), 1u) << "frame " << i;
    const auto& hit = found_here.at(f.truth[0].instance_id);
    EXPECT_EQ(hit.first.class_name, "cabinet_large") << "frame " << i;
    EXPECT_GT(hit.second, 0.85) << "frame " << i;
    // The ROI is the mask's bounding box.
    EXPECT_GT(hit.first.roi_width, 0);
    EXPECT_GT(hit.first.roi_height, 0);
    // Nothing else is named a catalog class (the floor, the seams along the cabinet's edges).
    for (const sp::Detection2D& d : m.detections)
    {
      if (d.id != hit.first.id)
      {
        EXPECT_EQ(d.class_name, "unknown") << "frame " << i;
      }
    }
    ++found;
  }
  EXPECT_GE(frames, 3);
  EXPECT_EQ(found, frames);
}

TEST(DepthSegmenter, WithUpKnownAStandingFaceIsNoCabinetTop)
{
  // A pedestal (no enclosure) seen square on: its 0.6 x 0.8 m front has the size of a cabinet_large's top. With the
  // world's up the segmenter knows the face stands, and no upright class is 0.8 m tall.
  sp::Scene scene =
      sp::parseScene("frame_id: map\nfloor: {height: 0.0}\ncatalog_file: " + std::string(SP_SOURCE_DIR) +
                     "/config/catalog.yaml\ncamera: {path: [{t: 0.0, position: [0, -2, 1.4]}]}\n"
                     "clutter:\n  - box: {name: pedestal, dimensions: [0.6, 0.5, 0.8], position: [0.0, 0.0]}\n");
  sp::CameraKeyframe k;
  k.position = Eigen::Vector3d(0.0, -1.8, 0.5);
  k.yaw_deg = 90.0;
  const Frame f(scene, sp::opticalPose(k));
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  const auto classes = [&](const Eigen::Vector3d& up)
  {
    std::vector<std::string> out;
    for (const sp::Detection2D& d : segmenter.segment(f.cloud(), nullptr, up).detections) out.push_back(d.class_name);
    return out;
  };
  EXPECT_EQ(classes(Eigen::Vector3d::Zero()), std::vector<std::string>{"cabinet_large"});  // up unknown: a top
  for (const std::string& c : classes(f.up)) EXPECT_EQ(c, "unknown");
}

TEST(DepthSegmenter, AWallPieceBetweenACabinetAndTheBorderIsNoCatalogBox)
{
  // Close to a cabinet with the wall behind it: the wall shows as a strip cut by the image border above, below and
  // on one side and under the nearer cabinet on the other, of a cabinet side's size. It has no outline of its own.
  sp::Scene scene = sp::parseScene("frame_id: map\nfloor: {height: 0.0}\ncatalog_file: " + std::string(SP_SOURCE_DIR) +
                                   "/config/catalog.yaml\ncamera: {path: [{t: 0.0, position: [0, -2, 1.4]}]}\n"
                                   "walls:\n  - {from: [-4.0, 1.2], to: [4.0, 1.2], height: 3.0, thickness: 0.2}\n"
                                   "enclosures:\n  - {class: cabinet_large, position: [0.0, 0.0]}\n");
  sp::CameraKeyframe k;
  k.position = Eigen::Vector3d(0.2, -1.2, 1.5);
  k.yaw_deg = 90.0;
  const Frame f(scene, sp::opticalPose(k));
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  const sp::InstanceMasks m = segmenter.segment(f.cloud(), nullptr, f.up);
  const auto found = matches(m, f);
  int wall_pieces = 0;
  for (const sp::Detection2D& d : m.detections)
  {
    bool matched = false;
    for (const auto& entry : found) matched = matched || entry.second.first.id == d.id;
    if (matched) continue;
    ++wall_pieces;
    EXPECT_EQ(d.class_name, "unknown") << "instance " << d.id << " roi x " << d.roi_x << " w " << d.roi_width;
  }
  EXPECT_GE(wall_pieces, 1);    // the strip is there, and box-like; only its class is withheld
  EXPECT_EQ(found.size(), 1u);  // the cabinet (cut at the top and bottom too, but its sides end against the wall)
}

TEST(DepthSegmenter, SplitsARowOfFlushPanelsByTheCatalogWidth)
{
  // Three cabinets side by side without a gap: their fronts are one plane with no depth step anywhere.
  sp::Scene scene =
      sp::parseScene("frame_id: map\nfloor: {height: 0.0}\ncatalog_file: " + std::string(SP_SOURCE_DIR) +
                     "/config/catalog.yaml\ncamera: {path: [{t: 0.0, position: [0, -2, 1.4]}]}\nenclosures:\n"
                     "  - row: {class: cabinet_large, start: [0.0, 0.0], count: 3, gap_m: [0.0, 0.0]}\n");
  sp::CameraKeyframe k;
  k.position = Eigen::Vector3d(0.8, -3.6, 1.2);
  k.yaw_deg = 90.0;
  k.pitch_deg = 5.0;
  const Frame f(scene, sp::opticalPose(k));
  ASSERT_EQ(f.truth.size(), 3u);
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  sp::DepthSegmenterStats stats;
  const sp::InstanceMasks m = segmenter.segment(f.cloud(), &stats, f.up);
  EXPECT_GE(stats.rows_split, 1);
  const auto found = matches(m, f);
  for (const sp::GroundTruthBox& gt : f.truth)
  {
    ASSERT_EQ(found.count(gt.instance_id), 1u) << "cabinet " << gt.instance_id;
    EXPECT_EQ(found.at(gt.instance_id).first.class_name, "cabinet_large");
    EXPECT_GT(found.at(gt.instance_id).second, 0.7) << "cabinet " << gt.instance_id;
  }
}

TEST(DepthSegmenter, ColourSeamsSplitFlushPanelsThatDepthCannot)
{
  // A row of three cabinets 2 cm apart, seen obliquely and close: the gaps show no depth step (the rays meet the
  // neighbour's side) and the panels are cut at the top and bottom of the image, so the catalog widths cannot
  // split the plane; the seams are still darker lines in the colour.
  sp::Scene scene =
      sp::parseScene("frame_id: map\nfloor: {height: 0.0}\ncatalog_file: " + std::string(SP_SOURCE_DIR) +
                     "/config/catalog.yaml\ncamera: {path: [{t: 0.0, position: [0, -2, 1.4]}]}\n"
                     "enclosures:\n"
                     "  - row: {class: cabinet_large, start: [0.0, 0.0], count: 3, gap_m: [0.02, 0.02]}\n");
  sp::CameraKeyframe k;
  k.position = Eigen::Vector3d(-1.0, -1.4, 1.0);
  k.yaw_deg = 50.0;
  k.pitch_deg = 0.0;
  const Frame f(scene, sp::opticalPose(k));
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), catalog());
  sp::DepthSegmenterStats with, without;
  const sp::InstanceMasks depth_only = segmenter.segment(f.cloud(), &without, f.up);
  const sp::InstanceMasks coloured =
      segmenter.segment(f.cloud(), &with, f.up, sp::CloudColour::packedRgb(f.points.data(), f.camera.width));
  const auto found_depth = matches(depth_only, f), found_colour = matches(coloured, f);
  std::printf("visible cabinets %zu; found from depth alone %zu, with colour %zu (%d colour splits)\n", f.truth.size(),
              found_depth.size(), found_colour.size(), with.colour_splits);
  EXPECT_GE(with.colour_splits, 1);
  EXPECT_GT(found_colour.size(), found_depth.size());
  EXPECT_GE(found_colour.size(), 2u);
}

TEST(DepthSegmenter, SimulatedScenesMeetTheTargets)
{
  // Issue 12's targets on eval_segmentation's documented set (the three enclosure scenes, 40 frames each along their
  // camera paths, colour on, up known): recall >= 90 % of enclosures with >= 2000 visible pixels within 4 m (mask
  // IoU >= 0.5), precision >= 90 % of the predictions with a catalog class, class right >= 90 % where the view
  // tells it (fits no other class within 10 %). Before the rim's noise was taken out of the sides (face_measure):
  // precision 89.4 %, class right where told 86.4 %.
  const sp::Catalog cat = catalog();
  sp::DepthSegmenter segmenter(sp::DepthSegmenterConfig(), cat);
  int eligible = 0, found = 0, predicted_catalog = 0, catalog_right = 0, told = 0, told_right = 0;
  for (const char* name : {"single_box", "cabinet_row", "substation_bay"})
  {
    const sp::Scene scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/" + name + ".yaml");
    std::set<std::uint16_t> enclosure_ids;
    for (const sp::SceneObject* o : scene.enclosures()) enclosure_ids.insert(o->instance_id);
    for (int i = 0; i < 40; ++i)
    {
      const Frame f(scene, scene.camera_path.poseAt(scene.camera_path.duration() * i / 40),
                    static_cast<std::uint64_t>(i));
      const sp::InstanceMasks m =
          segmenter.segment(f.cloud(), nullptr, f.up, sp::CloudColour::packedRgb(f.points.data(), f.camera.width));
      const int n = f.camera.width * f.camera.height;
      const sp::seg_eval::OverlapTable table(m.labels.data(), f.labels.data(), n);
      std::map<std::uint16_t, std::uint16_t> truth_of;  // predicted id -> enclosure id
      for (const auto& match : table.match(0.5))
        if (enclosure_ids.count(match.truth)) truth_of[match.predicted] = match.truth;
      for (const sp::Detection2D& d : m.detections)
        if (d.class_name != "unknown")
        {
          ++predicted_catalog;
          if (truth_of.count(d.id)) ++catalog_right;
        }
      for (const sp::GroundTruthBox& gt : f.truth)
      {
        if (gt.visible_pixels < 2000 || gt.T_cam_box.translation().norm() > 4.0) continue;
        ++eligible;
        for (const sp::Detection2D& d : m.detections)
        {
          if (!truth_of.count(d.id) || truth_of.at(d.id) != gt.instance_id) continue;
          ++found;
          if (sp::seg_eval::otherClassesThatFit(
                  sp::seg_eval::visibleExtent(f.points.data(), 4, f.labels.data(), n, gt.instance_id, gt.T_cam_box,
                                              gt.dimensions),
                  gt.dimensions, cat.classes(), gt.class_name, 0.10)
                  .empty())
          {
            ++told;
            if (d.class_name == gt.class_name) ++told_right;
          }
        }
      }
    }
  }
  const double recall = 100.0 * found / std::max(1, eligible);
  const double precision = 100.0 * catalog_right / std::max(1, predicted_catalog);
  const double class_right = 100.0 * told_right / std::max(1, told);
  std::printf("recall %.1f %% (%d of %d), precision %.1f %% (%d of %d), class right where told %.1f %% (%d of %d)\n",
              recall, found, eligible, precision, catalog_right, predicted_catalog, class_right, told_right, told);
  ASSERT_GE(eligible, 200);
  ASSERT_GE(told, 150);
  EXPECT_GE(recall, 90.0);
  EXPECT_GE(precision, 90.0);
  EXPECT_GE(class_right, 90.0);
}
