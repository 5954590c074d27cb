// BoxDepth's messages and reconfigure mapping: method names both ways (an unknown one rejected naming ~method),
// the ObjectDistance of valid and invalid results, alerts, text markers (red while alerting, none for invalid),
// ROIs clamped, and the reconfigure fields round-tripping the settings.
#include "substation_perception/common/config_error.h"
#include "substation_perception/ros/depth/box_depth_messages.h"
#include "substation_perception/ros/depth/box_depth_params.h"

#include <gtest/gtest.h>

namespace sp = substation_perception;

TEST(BoxDepthMessages, MethodNamesRoundTripAndUnknownOnesAreRejected)
{
  EXPECT_EQ(sp::depthMethodName(sp::core::DepthMethod::kRobust), "robust");
  EXPECT_EQ(sp::depthMethodName(sp::core::DepthMethod::kPaper), "paper");
  EXPECT_EQ(sp::parseDepthMethod("paper"), sp::core::DepthMethod::kPaper);
  EXPECT_EQ(sp::parseDepthMethod("robust"), sp::core::DepthMethod::kRobust);
  try
  {
    sp::parseDepthMethod("median");
    FAIL() << "no throw";
  }
  catch (const sp::core::ConfigError& e)
  {
    EXPECT_EQ(e.field(), "~method");
    EXPECT_NE(std::string(e.what()).find("'median'"), std::string::npos) << e.what();
  }
}

TEST(BoxDepthMessages, DistancesSayWhatTheEstimateUsed)
{
  sp::core::Detection2D d;
  d.id = 4;
  d.class_name = "transformer";
  d.score = 0.9f;
  sp::core::DepthResult r;
  r.valid = true;
  r.distance = 3.25f;
  r.position = Eigen::Vector3f(0.5f, -0.2f, 3.2f);
  r.n_points = 800;
  r.used_mask = true;
  sp::ObjectDistance o = sp::toObjectDistanceMsg(d, r, sp::core::DepthMethod::kRobust, 2.0f);
  EXPECT_EQ(o.id, 4u);
  EXPECT_EQ(o.method, "robust_mask");
  EXPECT_EQ(o.status, sp::core::toString(sp::core::DepthStatus::kOk));
  EXPECT_FLOAT_EQ(o.distance, 3.25f);
  EXPECT_FLOAT_EQ(o.clearance, 2.0f);
  EXPECT_NEAR(o.position.z, 3.2, 1e-6);
  r.used_mask = false;
  EXPECT_EQ(sp::toObjectDistanceMsg(d, r, sp::core::DepthMethod::kRobust, 0.0f).method, "robust_box");
  EXPECT_EQ(sp::toObjectDistanceMsg(d, r, sp::core::DepthMethod::kPaper, 0.0f).method, "paper");
  r.valid = false;
  o = sp::toObjectDistanceMsg(d, r, sp::core::DepthMethod::kRobust, 0.0f);
  EXPECT_FALSE(o.valid);
  EXPECT_FLOAT_EQ(o.distance, 0.0f);

  sp::Detection m;
  m.roi.x_offset = 0xFFFFFFFFu;
  m.roi.width = 20;
  const sp::core::Detection2D back = sp::fromDepthDetectionMsg(m);
  EXPECT_EQ(back.roi_x, 1 << 30);
  EXPECT_EQ(back.roi_width, 20);
}

TEST(BoxDepthMessages, MarkersShowValidDistancesRedWhileAlerting)
{
  sp::ObjectDistanceArray a;
  a.header.frame_id = "camera";
  for (int i = 0; i < 3; ++i)
  {
    sp::ObjectDistance o;
    o.id = static_cast<std::uint16_t>(10 + i);
    o.class_name = "transformer";
    o.distance = 1.5f + i;
    o.valid = i != 1;
    a.objects.push_back(o);
  }
  const visualization_msgs::MarkerArrayPtr m = sp::makeDistanceMarkers(a, {true, false, false});
  ASSERT_EQ(m->markers.size(), 3u);  // DELETEALL + the two valid ones
  EXPECT_EQ(m->markers[0].action, visualization_msgs::Marker::DELETEALL);
  EXPECT_EQ(m->markers[1].ns, "box_depth");
  EXPECT_EQ(m->markers[1].id, 10);
  EXPECT_EQ(m->markers[1].text, "transformer 1.50 m");
  EXPECT_FLOAT_EQ(m->markers[1].color.g, 0.2f);  // alerting: red
  EXPECT_EQ(m->markers[2].id, 12);
  EXPECT_EQ(m->markers[2].text, "transformer 3.50 m");
  EXPECT_FLOAT_EQ(m->markers[2].color.g, 1.0f);  // white

  sp::core::ProximityEvent e;
  e.id = 10;
  e.class_name = "transformer";
  e.distance = 1.5;
  e.clearance = 2.0;
  e.active = true;
  const sp::ProximityAlertPtr alert = sp::toProximityAlertMsg(e, a.header);
  EXPECT_EQ(alert->header.frame_id, "camera");
  EXPECT_TRUE(alert->active);
  EXPECT_FALSE(alert->lost);
  EXPECT_FLOAT_EQ(alert->clearance, 2.0f);
}

TEST(BoxDepthParams, ReconfigureFieldsRoundTripTheSettings)
{
  sp::BoxDepthSettings s;
  s.depth.method = sp::core::DepthMethod::kPaper;
  s.depth.downsample = 8;
  s.depth.center_rate = 0.4;
  s.proximity.hysteresis = 0.3;
  s.proximity.clearance["transformer"] = 2.0;
  const sp::BoxDepthReconfigureConfig fields = sp::toReconfigureFields(s);
  EXPECT_EQ(fields.method, "paper");
  sp::BoxDepthSettings back;
  sp::applyReconfigure(fields, &back);
  EXPECT_EQ(back.depth.method, sp::core::DepthMethod::kPaper);
  EXPECT_EQ(back.depth.downsample, 8);
  EXPECT_DOUBLE_EQ(back.depth.center_rate, 0.4);
  EXPECT_DOUBLE_EQ(back.proximity.hysteresis, 0.3);
  EXPECT_TRUE(back.proximity.clearance.empty());  // the table is not reconfigurable
  EXPECT_EQ(sp::clearanceTable(s.proximity), "transformer 2.00 m");
  EXPECT_EQ(sp::clearanceTable(back.proximity), "");

  sp::BoxDepthReconfigureConfig bad = fields;
  bad.method = "median";
  EXPECT_THROW(sp::applyReconfigure(bad, &back), sp::core::ConfigError);
  bad = fields;
  bad.downsample = 0;
  sp::applyReconfigure(bad, &back);
  EXPECT_FALSE(back.validate().empty());
}
