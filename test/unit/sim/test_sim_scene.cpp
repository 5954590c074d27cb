// Scene YAML parsing, its error messages, the camera path and the shipped scene files.
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

namespace core = substation_perception::core;

namespace
{
const char* kCatalog = R"(
catalog:
  classes:
    cabinet: {dimensions: [0.8, 0.6, 2.0]}
    small: {dimensions: [0.32, 0.26, 0.22]}
)";
const char* kCamera = R"(
camera:
  path:
    - {t: 0.0, position: [0, -3, 1.2], yaw_deg: 90}
)";

core::Scene parse(const std::string& body)
{
  return core::parseScene(std::string(kCatalog) + body + kCamera);
}

/// The field of the ConfigError that parsing `body` throws ("<no error>" when it parses).
std::string errorField(const std::string& text)
{
  try
  {
    core::parseScene(text);
  }
  catch (const core::ConfigError& e)
  {
    return e.field();
  }
  return "<no error>";
}

std::string bodyError(const std::string& body)
{
  return errorField(std::string(kCatalog) + body + kCamera);
}

std::string writeFile(const std::string& name, const std::string& text)
{
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

double yawDegOf(const Eigen::Isometry3d& T)
{
  return std::atan2(T.linear()(1, 0), T.linear()(0, 0)) * 180.0 / M_PI;
}
}  // namespace

TEST(SimScene, SingleEnclosureStandsOnTheFloor)
{
  const core::Scene scene = parse(R"(
floor: {height: 0.1}
enclosures:
  - {class: cabinet, position: [2.0, 1.0], yaw_deg: 30}
  - {class: small, position: [0.5, 0.5, 1.5], name: lifted}
)");
  ASSERT_EQ(scene.objects.size(), 2u);
  const core::SceneObject& a = scene.objects[0];
  EXPECT_EQ(a.class_name, "cabinet");
  EXPECT_EQ(a.instance_id, 1);
  EXPECT_EQ(a.name, "cabinet_1");
  EXPECT_TRUE(a.dimensions.isApprox(Eigen::Vector3d(0.8, 0.6, 2.0)));
  EXPECT_TRUE(a.T_map_object.translation().isApprox(Eigen::Vector3d(2.0, 1.0, 0.1 + 1.0)));
  EXPECT_NEAR(yawDegOf(a.T_map_object), 30.0, 1e-9);
  const core::SceneObject& b = scene.objects[1];
  EXPECT_EQ(b.instance_id, 2);
  EXPECT_EQ(b.name, "lifted");
  EXPECT_NEAR(b.T_map_object.translation().z(), 1.5, 1e-12);  // [x, y, z] is the centre
  EXPECT_EQ(scene.enclosures().size(), 2u);
  EXPECT_EQ(scene.frame_id, "map");
  EXPECT_TRUE(scene.has_floor);
}

TEST(SimScene, RowPlacesBoxesSideBySideWithTheirGaps)
{
  const core::Scene scene = parse(R"(
enclosures:
  - {class: small, position: [9, 9]}
  - row: {class: cabinet, start: [1.0, 2.0], direction_deg: 90, count: 4, gap_m: [0.01, 0.03, 0.05]}
  - row: {class: cabinet, start: [5.0, 0.0], count: 3, gap_m: 0.02, yaw_deg: 90, name_prefix: rotated}
)");
  ASSERT_EQ(scene.objects.size(), 8u);
  // Ids follow file order across singles and rows.
  for (std::size_t i = 0; i < scene.objects.size(); ++i) EXPECT_EQ(scene.objects[i].instance_id, i + 1);
  // Row along +y: the boxes' x axes (0.8 m) run along the row, so centres step 0.8 + gap.
  const double expected_y[] = {2.0, 2.81, 3.64, 4.49};
  for (int k = 0; k < 4; ++k)
  {
    const core::SceneObject& o = scene.objects[1 + k];
    EXPECT_NEAR(o.T_map_object.translation().x(), 1.0, 1e-9) << k;
    EXPECT_NEAR(o.T_map_object.translation().y(), expected_y[k], 1e-9) << k;
    EXPECT_NEAR(o.T_map_object.translation().z(), 1.0, 1e-9) << k;
    EXPECT_NEAR(yawDegOf(o.T_map_object), 90.0, 1e-9) << "yaw defaults to the row direction";
  }
  // Row along +x with boxes turned 90 degrees: the 0.6 m depth runs along the row.
  EXPECT_NEAR(scene.objects[6].T_map_object.translation().x() - scene.objects[5].T_map_object.translation().x(), 0.62,
              1e-9);
  EXPECT_EQ(scene.objects[5].name, "rotated_1");
  EXPECT_EQ(scene.objects[7].name, "rotated_3");
}

TEST(SimScene, WallsAndClutterAreUnlabelledSolids)
{
  const core::Scene scene = parse(R"(
walls:
  - {from: [0, 0], to: [4, 3], height: 2.5, thickness: 0.1}
clutter:
  - box: {dimensions: [1, 2, 0.5], position: [1, 1], yaw_deg: 45}
  - cylinder: {radius: 0.1, height: 3.0, position: [0, 0], axis: [1, 0, 0]}
  - cylinder: {radius: 0.5, height: 2.0, position: [3, 3]}
)");
  ASSERT_EQ(scene.objects.size(), 4u);
  const core::SceneObject& wall = scene.objects[0];
  EXPECT_EQ(wall.class_name, "wall");
  EXPECT_EQ(wall.instance_id, 0);
  EXPECT_TRUE(wall.dimensions.isApprox(Eigen::Vector3d(5.0, 0.1, 2.5)));
  EXPECT_TRUE(wall.T_map_object.translation().isApprox(Eigen::Vector3d(2.0, 1.5, 1.25)));
  EXPECT_NEAR(yawDegOf(wall.T_map_object), std::atan2(3.0, 4.0) * 180.0 / M_PI, 1e-9);
  for (std::size_t i = 1; i < 4; ++i)
  {
    EXPECT_EQ(scene.objects[i].class_name, "clutter");
    EXPECT_EQ(scene.objects[i].instance_id, 0);
  }
  EXPECT_NEAR(scene.objects[1].T_map_object.translation().z(), 0.25, 1e-12);
  const core::SceneObject& pipe = scene.objects[2];
  EXPECT_EQ(pipe.shape, core::ShapeType::kCylinder);
  EXPECT_TRUE(pipe.dimensions.isApprox(Eigen::Vector3d(0.2, 0.2, 3.0)));
  EXPECT_NEAR(pipe.T_map_object.translation().z(), 0.1, 1e-12) << "a lying pipe rests on its side";
  EXPECT_TRUE((pipe.T_map_object.linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(scene.objects[3].T_map_object.translation().z(), 1.0, 1e-12);
  EXPECT_TRUE(scene.enclosures().empty());
}

TEST(SimScene, ColoursAreSrgbInTheFileAndLinearInTheScene)
{
  const core::Scene scene = parse(R"(
floor: {enabled: false}
enclosures:
  - {class: small, position: [0, 0], color: [1.0, 0.5, 0.0]}
)");
  EXPECT_FALSE(scene.has_floor);
  const Eigen::Vector3f c = scene.objects[0].color;
  EXPECT_FLOAT_EQ(c.x(), 1.0f);
  EXPECT_NEAR(c.y(), 0.214, 1e-3);  // sRGB 0.5 is about 21 % linear
  EXPECT_FLOAT_EQ(c.z(), 0.0f);
}

TEST(SimScene, ErrorsNameTheField)
{
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, 0]}\n  - {class: sofa, position: [1, 1]}\n"),
            "enclosures[1].class");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet}\n"), "enclosures[0].position");
  EXPECT_EQ(bodyError("enclosures:\n  - {position: [0, 0]}\n"), "enclosures[0].class");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, 0], postion: [1, 1]}\n"),
            "enclosures[0].postion");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: here}\n"), "enclosures[0].position");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, 0, 1, 2]}\n"), "enclosures[0].position");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, north]}\n"), "enclosures[0].position[1]");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, 0], yaw_deg: left}\n"), "enclosures[0].yaw_deg");
  EXPECT_EQ(bodyError("enclosures:\n  - row: {class: cabinet, start: [0, 0], count: 0}\n"), "enclosures[0].row.count");
  EXPECT_EQ(bodyError("enclosures:\n  - row: {class: cabinet, start: [0, 0], count: 2.5}\n"),
            "enclosures[0].row.count");
  EXPECT_EQ(bodyError("enclosures:\n  - row: {class: cabinet, start: [0, 0], count: 3, gap_m: [0.01]}\n"),
            "enclosures[0].row.gap_m");
  EXPECT_EQ(bodyError("enclosures:\n  - row: {class: nope, start: [0, 0], count: 3}\n"), "enclosures[0].row.class");
  EXPECT_EQ(bodyError("clutter:\n  - box: {dimensions: [1, -2, 1], position: [0, 0]}\n"),
            "clutter[0].box.dimensions[1]");
  EXPECT_EQ(bodyError("clutter:\n  - cylinder: {radius: 0, height: 1, position: [0, 0]}\n"),
            "clutter[0].cylinder.radius");
  EXPECT_EQ(bodyError("clutter:\n  - sphere: {radius: 1}\n"), "clutter[0].sphere");
  EXPECT_EQ(bodyError("walls:\n  - {from: [0, 0], to: [1, 0], height: -3}\n"), "walls[0].height");
  EXPECT_EQ(bodyError("walls:\n  - {from: [0, 0], to: [0, 0], height: 3}\n"), "walls[0].to");
  EXPECT_EQ(bodyError("walls:\n  - {from: [0, 0], to: [1, 0], height: 3, color: [0.5, 2, 0]}\n"), "walls[0].color[1]");
  EXPECT_EQ(bodyError("walls: {from: [0, 0]}\n"), "walls");
  EXPECT_EQ(bodyError("floor: {height: low}\n"), "floor.height");
  EXPECT_EQ(bodyError("enclosures:\n  - {class: cabinet, position: [0, 0], name: a}\n"
                      "  - {class: cabinet, position: [1, 0], name: a}\n"),
            "enclosures[1]");
  // Catalog and camera.
  EXPECT_EQ(errorField("catalog: {classes: {bad: {dimensions: [1, 0, 1]}}}\n" + std::string(kCamera)),
            "catalog.classes.bad.dimensions");
  EXPECT_EQ(errorField("enclosures:\n  - {class: cabinet, position: [0, 0]}\n" + std::string(kCamera)),
            "enclosures[0].class");
  EXPECT_EQ(errorField(std::string(kCatalog)), "camera");
  EXPECT_EQ(errorField(std::string(kCatalog) + "camera: {path: []}\n"), "camera.path");
  EXPECT_EQ(errorField(std::string(kCatalog) + "camera:\n  path:\n    - {t: 0}\n"), "camera.path[0].position");
  EXPECT_EQ(errorField(std::string(kCatalog) + "camera:\n  path:\n    - {t: 0, position: [0, 0]}\n"),
            "camera.path[0].position");
  EXPECT_EQ(errorField(std::string(kCatalog) +
                       "camera:\n  path:\n    - {t: 1, position: [0, 0, 1]}\n    - {t: 1, position: [1, 0, 1]}\n"),
            "camera.path[1].t");
  EXPECT_EQ(errorField(std::string(kCatalog) + "camera: {loop: sometimes, path: [{t: 0, position: [0, 0, 1]}]}\n"),
            "camera.loop");
  EXPECT_EQ(errorField("catalog_file: does_not_exist.yaml\n" + std::string(kCamera)), "catalog_file");
  EXPECT_EQ(errorField("scenery: 1\n" + std::string(kCatalog) + kCamera), "scenery");
}

TEST(SimScene, MalformedYamlAndEmptyText)
{
  try
  {
    core::parseScene("enclosures: [ {class: cabinet, position: [0, 0] \n");
    FAIL() << "malformed YAML parsed";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("malformed YAML at line"), std::string::npos) << e.what();
  }
  EXPECT_THROW(core::parseScene(""), core::ConfigError);
  EXPECT_THROW(core::parseScene("- just\n- a list\n"), core::ConfigError);
}

TEST(SimScene, LoadSceneNamesTheFileAndResolvesTheCatalogBesideIt)
{
  EXPECT_THROW(core::loadScene("/nonexistent/scene.yaml"), core::ConfigError);
  try
  {
    core::loadScene("/nonexistent/scene.yaml");
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), "/nonexistent/scene.yaml");
  }
  writeFile("sim_scene_test_catalog.yaml", "classes: {crate: {dimensions: [1, 2, 3]}}\n");
  const std::string good = writeFile("sim_scene_test_good.yaml",
                                     "catalog_file: sim_scene_test_catalog.yaml\n"
                                     "enclosures: [{class: crate, position: [0, 0]}]\n" +
                                         std::string(kCamera));
  const core::Scene scene = core::loadScene(good);
  ASSERT_EQ(scene.enclosures().size(), 1u);
  EXPECT_TRUE(scene.objects[0].dimensions.isApprox(Eigen::Vector3d(1, 2, 3)));

  const std::string bad =
      writeFile("sim_scene_test_bad.yaml",
                "catalog_file: sim_scene_test_catalog.yaml\n"
                "enclosures: [{class: crate, position: [0, 0]}, {class: barrel, position: [1, 1]}]\n" +
                    std::string(kCamera));
  try
  {
    core::loadScene(bad);
    FAIL() << "unknown class accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), bad + ": enclosures[1].class");
    EXPECT_NE(std::string(e.what()).find("unknown class 'barrel'"), std::string::npos) << e.what();
  }
  const std::string broken = writeFile("sim_scene_test_broken.yaml", "floor: {height: [\n");
  try
  {
    core::loadScene(broken);
    FAIL() << "malformed YAML accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), broken);
    EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos) << e.what();
  }
}

TEST(SimScene, CameraPathInterpolatesLoopsAndClamps)
{
  core::CameraPath path;
  core::CameraKeyframe a, b;
  a.t = 1.0;
  a.position = Eigen::Vector3d(0, 0, 1);
  a.yaw_deg = 0.0;
  b.t = 3.0;
  b.position = Eigen::Vector3d(2, 0, 1);
  b.yaw_deg = 90.0;
  path.keyframes = {a, b};
  EXPECT_DOUBLE_EQ(path.duration(), 2.0);
  // Halfway: position linear, yaw slerped to 45 degrees. Optical z is the viewing direction.
  const Eigen::Isometry3d mid = path.poseAt(2.0);
  EXPECT_TRUE(mid.translation().isApprox(Eigen::Vector3d(1, 0, 1)));
  EXPECT_TRUE((mid.linear().col(2)).isApprox(Eigen::Vector3d(1, 1, 0).normalized(), 1e-9));
  // Looping wraps t into [1, 3); without loop, t clamps.
  EXPECT_TRUE(path.poseAt(4.0).translation().isApprox(Eigen::Vector3d(1, 0, 1)));
  EXPECT_TRUE(path.poseAt(0.0).translation().isApprox(Eigen::Vector3d(1, 0, 1)));
  path.loop = false;
  EXPECT_TRUE(path.poseAt(10.0).translation().isApprox(Eigen::Vector3d(2, 0, 1)));
  EXPECT_TRUE(path.poseAt(-10.0).translation().isApprox(Eigen::Vector3d(0, 0, 1)));
}

TEST(SimScene, OpticalPoseFollowsRep103)
{
  core::CameraKeyframe k;
  k.position = Eigen::Vector3d(1, 2, 3);
  const Eigen::Isometry3d T = core::opticalPose(k);
  // Yaw 0 looks along map +x: optical z = +x, optical x (right) = -y, optical y (down) = -z.
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(T.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(T.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(T.translation().isApprox(k.position));
  k.pitch_deg = 30.0;  // positive pitch looks down
  const Eigen::Vector3d view = core::opticalPose(k).linear().col(2);
  EXPECT_NEAR(view.z(), -0.5, 1e-12);
  k.pitch_deg = 0.0;
  k.yaw_deg = 90.0;
  EXPECT_TRUE(core::opticalPose(k).linear().col(2).isApprox(Eigen::Vector3d::UnitY()));
  k.yaw_deg = 0.0;
  k.roll_deg = 90.0;  // roll about the viewing axis turns the image's right towards map down
  EXPECT_TRUE(core::opticalPose(k).linear().col(0).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(core::opticalPose(k).linear().col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
}

TEST(SimScene, ShippedScenesLoad)
{
  const std::string dir = std::string(SP_SOURCE_DIR) + "/config/scenes/";
  const core::Scene single = core::loadScene(dir + "single_box.yaml");
  EXPECT_EQ(single.enclosures().size(), 1u);

  const core::Scene row = core::loadScene(dir + "cabinet_row.yaml");
  const auto cabinets = row.enclosures();
  ASSERT_GE(cabinets.size(), 5u);
  for (std::size_t i = 1; i < cabinets.size(); ++i)
  {
    const double step = (cabinets[i]->T_map_object.translation() - cabinets[i - 1]->T_map_object.translation()).norm();
    const double gap = step - cabinets[i]->dimensions.x();
    EXPECT_GE(gap, 0.01 - 1e-9) << i;
    EXPECT_LE(gap, 0.05 + 1e-9) << i;
  }

  const core::Scene bay = core::loadScene(dir + "substation_bay.yaml");
  EXPECT_GE(bay.enclosures().size(), 8u);
  int clutter = 0, walls = 0, cylinders = 0;
  for (const core::SceneObject& o : bay.objects)
  {
    clutter += o.class_name == "clutter";
    walls += o.class_name == "wall";
    cylinders += o.shape == core::ShapeType::kCylinder;
  }
  EXPECT_GE(clutter, 3);
  EXPECT_GE(walls, 1);
  EXPECT_GE(cylinders, 1);
  for (const core::Scene* s : {&single, &row, &bay})
  {
    EXPECT_GE(s->camera_path.duration(), 20.0);
    EXPECT_LE(s->camera_path.duration(), 30.0);
    EXPECT_TRUE(s->camera_path.loop);
  }
}
