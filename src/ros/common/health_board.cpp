#include "substation_perception/ros/common/health_board.h"

#include <cstdio>

namespace substation_perception
{
void HealthBoard::add(const diagnostic_msgs::DiagnosticArray& array, double now_s)
{
  for (const diagnostic_msgs::DiagnosticStatus& s : array.status)
  {
    Entry& e = entries_[s.name];
    e.last = s;
    e.last_seen_s = now_s;
    ++e.reports;
    e.warn += s.level == diagnostic_msgs::DiagnosticStatus::WARN ? 1 : 0;
    e.error += s.level == diagnostic_msgs::DiagnosticStatus::ERROR ? 1 : 0;
  }
}

std::uint8_t HealthBoard::level(const Entry& e, double now_s) const
{
  if (stale(e, now_s)) return diagnostic_msgs::DiagnosticStatus::STALE;
  return e.last.level;
}

std::string HealthBoard::message(const Entry& e, double now_s) const
{
  if (!stale(e, now_s)) return e.last.message;
  char head[64];
  std::snprintf(head, sizeof(head), "no report for %.1f s (last: %s", now_s - e.last_seen_s, levelName(e.last.level));
  return std::string(head) + (e.last.message.empty() ? "" : " ") + e.last.message + ")";
}

const char* levelName(std::uint8_t level)
{
  static const char* kNames[] = {"OK", "WARN", "ERROR", "STALE"};
  return kNames[level < 3 ? level : 3];
}
}  // namespace substation_perception
