// BoxDepth accuracy on rendered scenes with the simulated stereo noise: the paper's Table II situation and
// its overlap cases, both methods, printed as tables (the figures of doc/box_depth.md).
#include "box_depth_frame.h"

#include "substation_perception/common/config_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace
{
using box_depth_test::Frame;
using box_depth_test::renderScene;
namespace core = substation_perception::core;

struct Row
{
  std::string name;
  double truth, paper, robust_box, robust_mask;
};

double errorPercent(double estimate, double truth)
{
  return 100.0 * std::abs(estimate - truth) / truth;
}

std::vector<Row> evaluate(const Frame& f, int ds)
{
  core::BoxDepthConfig paper_config;
  paper_config.method = core::DepthMethod::kPaper;
  paper_config.downsample = ds;
  core::BoxDepthConfig box_config;
  box_config.downsample = ds;
  box_config.use_masks = false;
  core::BoxDepthConfig mask_config;
  mask_config.downsample = ds;
  core::BoxDepthEstimator paper(paper_config), robust_box(box_config), robust_mask(mask_config);
  const core::LabelView mask = f.mask();
  const auto p = paper.estimate(f.cloud(), nullptr, f.detections);
  const auto b = robust_box.estimate(f.cloud(), nullptr, f.detections);
  const auto m = robust_mask.estimate(f.cloud(), &mask, f.detections);
  std::vector<Row> rows;
  for (std::size_t i = 0; i < f.truth.size(); ++i)
  {
    EXPECT_TRUE(p[i].valid && b[i].valid && m[i].valid) << f.truth[i].name;
    EXPECT_TRUE(m[i].used_mask) << f.truth[i].name;
    rows.push_back({f.truth[i].name, f.truth[i].distance, p[i].distance, b[i].distance, m[i].distance});
  }
  return rows;
}

void print(const char* title, const std::vector<Row>& rows)
{
  std::printf("\n%s\n%-18s %9s | %9s %7s | %9s %7s | %9s %7s\n", title, "object", "truth m", "paper m", "err %",
              "box m", "err %", "mask m", "err %");
  for (const Row& r : rows)
    std::printf("%-18s %9.3f | %9.3f %7.2f | %9.3f %7.2f | %9.3f %7.2f\n", r.name.c_str(), r.truth, r.paper,
                errorPercent(r.paper, r.truth), r.robust_box, errorPercent(r.robust_box, r.truth), r.robust_mask,
                errorPercent(r.robust_mask, r.truth));
}

TEST(BoxDepthScenes, TableTwoSituation)
{
  const Frame f = renderScene(SP_SOURCE_DIR "/config/scenes/depth_table2.yaml");
  ASSERT_EQ(f.truth.size(), 3u);
  for (int ds : {1, 8})
  {
    const std::vector<Row> rows = evaluate(f, ds);
    print(ds == 1 ? "Table II situation, ds = 1 (paper: 0.607 / 2.063 / 3.326 % error)"
                  : "Table II situation, ds = 8 (paper: 0.607 / 2.063 / 3.326 % error)",
          rows);
    // Target <= 0.5 % for the robust method (with masks, its default); from the box alone at ds = 1 too.
    for (const Row& r : rows)
    {
      EXPECT_LE(errorPercent(r.robust_mask, r.truth), 0.5) << r.name << " ds " << ds;
      EXPECT_LE(errorPercent(r.robust_box, r.truth), ds == 1 ? 0.5 : 1.0) << r.name << " ds " << ds;
    }
  }
  // The ground truth of the scene is the paper's situation.
  EXPECT_NEAR(f.find("disconnector_1")->distance, 1.338, 0.03);
  EXPECT_NEAR(f.find("circuit_breaker")->distance, 2.736, 0.03);
  EXPECT_NEAR(f.find("disconnector_2")->distance, 3.403, 0.03);
}

TEST(BoxDepthScenes, OverlapCases)
{
  const Frame f = renderScene(SP_SOURCE_DIR "/config/scenes/depth_overlap.yaml");
  ASSERT_EQ(f.truth.size(), 4u);
  for (int ds : {1, 8})
  {
    const std::vector<Row> rows = evaluate(f, ds);
    print(ds == 1 ? "Overlap cases, ds = 1" : "Overlap cases, ds = 8", rows);
    for (const Row& r : rows)
    {
      EXPECT_LE(errorPercent(r.robust_mask, r.truth), 1.0) << r.name << " ds " << ds;
      EXPECT_LE(errorPercent(r.robust_box, r.truth), ds == 1 ? 1.0 : 1.5) << r.name << " ds " << ds;
      // The occluded objects are where the paper's nearest-points estimate breaks.
      if (r.name == "circuit_breaker" || r.name == "transformer")
      {
        EXPECT_GT(errorPercent(r.paper, r.truth), 10.0) << r.name << " ds " << ds;
      }
    }
  }
}

TEST(BoxDepthScenes, EquipmentIsLabelledButNeverAnEnclosure)
{
  const std::string text = R"(
catalog: {classes: {cabinet: {dimensions: [0.8, 0.6, 1.8]}}}
enclosures:
  - {class: cabinet, position: [3.0, 0.8], name: cab}
equipment:
  - {class: disconnector, shape: cylinder, radius: 0.1, height: 1.5, position: [2.0, -0.4], name: post}
  - {class: transformer, dimensions: [1.0, 1.0, 1.5], position: [3.5, -1.2]}
camera:
  path:
    - {t: 0.0, position: [0.0, 0.0, 1.0]}
)";
  const core::Scene scene = core::parseScene(text);
  ASSERT_EQ(scene.enclosures().size(), 1u);
  EXPECT_EQ(scene.enclosures()[0]->instance_id, 1);
  const auto equipment = core::equipmentObjects(scene);
  ASSERT_EQ(equipment.size(), 2u);
  EXPECT_EQ(equipment[0]->instance_id, 2);
  EXPECT_EQ(equipment[0]->shape, core::ShapeType::kCylinder);
  EXPECT_EQ(equipment[1]->name, "transformer_3");
  EXPECT_NEAR(equipment[1]->T_map_object.translation().z(), 0.75, 1e-12);

  core::CameraIntrinsics K;
  core::DepthNoiseModel noise;
  noise.enabled = false;
  core::SceneRenderer renderer(scene, K, noise);
  const std::size_t n = static_cast<std::size_t>(K.width) * K.height;
  std::vector<float> points(4 * n);
  std::vector<std::uint16_t> labels(n), equipment_labels(n);
  core::FrameBuffers buffers;
  buffers.points = points.data();
  buffers.labels = labels.data();
  const Eigen::Isometry3d T = scene.camera_path.poseAt(0.0);
  renderer.render(T, 0, buffers);
  const auto truth = core::splitEquipment(renderer, T, labels.data(), equipment_labels.data(), 1);
  ASSERT_EQ(truth.size(), 2u);
  for (std::size_t i = 0; i < n; ++i)
  {
    EXPECT_LE(labels[i], 1) << "equipment left in the enclosures' label image";
    EXPECT_TRUE(equipment_labels[i] == 0 || equipment_labels[i] >= 2);
  }
  EXPECT_EQ(renderer.groundTruth(T, labels.data()).size(), 1u);            // the cuboid chain's truth: the cabinet only
  EXPECT_NEAR(truth[0].distance, std::sqrt(1.9 * 1.9 + 0.4 * 0.4), 0.15);  // the post's visible front

  EXPECT_THROW(core::parseScene("equipment:\n  - {class: x, shape: cone, position: [0, 0]}\ncamera: {path: [{t: 0, "
                                "position: [0, 0, 1]}]}"),
               core::ConfigError);
  EXPECT_THROW(core::parseScene("equipment:\n  - {shape: box, dimensions: [1, 1, 1], position: [0, 0]}\ncamera: "
                                "{path: [{t: 0, position: [0, 0, 1]}]}"),
               core::ConfigError);
}

}  // namespace
