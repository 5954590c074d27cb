// HealthBoard: the last report of each status with its WARN / ERROR tally, and STALE once a status's reports stop
// for longer than the timeout (its level and message kept under it), per status, until reports resume.
#include "substation_perception/ros/common/health_board.h"

#include <gtest/gtest.h>

#include <string>

namespace sp = substation_perception;
using diagnostic_msgs::DiagnosticStatus;

namespace
{
diagnostic_msgs::DiagnosticArray report(const std::string& name, std::uint8_t level, const std::string& message)
{
  diagnostic_msgs::DiagnosticArray a;
  DiagnosticStatus s;
  s.name = name;
  s.hardware_id = name.substr(name.rfind('/') + 1);
  s.level = level;
  s.message = message;
  a.status.push_back(s);
  return a;
}
}  // namespace

TEST(HealthBoard, KeepsTheLastReportAndCountsWarnAndError)
{
  sp::HealthBoard board(5.0);
  board.add(report("/perception/plane_segmentation: PlaneSegmentation", DiagnosticStatus::OK, "ok"), 10.0);
  board.add(report("/perception/plane_segmentation: PlaneSegmentation", DiagnosticStatus::WARN, "slow"), 11.0);
  board.add(report("/perception/plane_segmentation: PlaneSegmentation", DiagnosticStatus::ERROR, "no output"), 12.0);
  ASSERT_EQ(board.entries().size(), 1u);
  const sp::HealthBoard::Entry& e = board.entries().begin()->second;
  EXPECT_EQ(e.reports, 3);
  EXPECT_EQ(e.warn, 1);
  EXPECT_EQ(e.error, 1);
  EXPECT_EQ(board.level(e, 12.5), DiagnosticStatus::ERROR);
  EXPECT_EQ(board.message(e, 12.5), "no output");
}

TEST(HealthBoard, AStatusThatStopsReportingIsStaleAfterTheTimeoutAndKeepsWhatItLastSaid)
{
  sp::HealthBoard board(5.0);
  for (int t = 0; t <= 10; ++t)
  {
    board.add(report("/a: MaskCrop", DiagnosticStatus::OK, "ok"), t);
    if (t <= 3) board.add(report("/b: AxisSearch", DiagnosticStatus::OK, "ok"), t);  // unloaded after t = 3
  }
  const sp::HealthBoard::Entry& a = board.entries().at("/a: MaskCrop");
  const sp::HealthBoard::Entry& b = board.entries().at("/b: AxisSearch");
  EXPECT_EQ(board.level(b, 8.0), DiagnosticStatus::OK);  // 5 s without a report: not yet
  EXPECT_EQ(board.level(b, 8.01), DiagnosticStatus::STALE);
  EXPECT_EQ(board.message(b, 10.0), "no report for 7.0 s (last: OK ok)");
  EXPECT_EQ(board.level(a, 10.0), DiagnosticStatus::OK);  // one status's silence is not the others'
  EXPECT_EQ(std::string(sp::levelName(board.level(b, 10.0))), "STALE");
}

TEST(HealthBoard, AStatusThatReportsAgainIsNoLongerStale)
{
  sp::HealthBoard board(2.0);
  board.add(report("/b: AxisSearch", DiagnosticStatus::WARN, "no input yet"), 0.0);
  const sp::HealthBoard::Entry& b = board.entries().at("/b: AxisSearch");
  EXPECT_EQ(board.level(b, 3.0), DiagnosticStatus::STALE);
  EXPECT_EQ(board.message(b, 3.0), "no report for 3.0 s (last: WARN no input yet)");
  board.add(report("/b: AxisSearch", DiagnosticStatus::OK, "ok"), 3.0);  // loaded again (a respawned loader)
  EXPECT_EQ(board.level(b, 3.5), DiagnosticStatus::OK);
  EXPECT_EQ(b.reports, 2);
}

TEST(HealthBoard, LevelNamesIncludeStaleAndReadAnUnknownLevelAsStale)
{
  EXPECT_STREQ(sp::levelName(DiagnosticStatus::OK), "OK");
  EXPECT_STREQ(sp::levelName(DiagnosticStatus::WARN), "WARN");
  EXPECT_STREQ(sp::levelName(DiagnosticStatus::ERROR), "ERROR");
  EXPECT_STREQ(sp::levelName(DiagnosticStatus::STALE), "STALE");
  EXPECT_STREQ(sp::levelName(42), "STALE");
}
