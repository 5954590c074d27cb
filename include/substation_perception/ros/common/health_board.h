/// \file
/// \brief The nodelets' health as a monitor reads it from /diagnostics: the last report of each status, how many
/// reports were WARN / ERROR, and STALE for a status whose reports stopped. A stage cannot report its own end: a
/// nodelet unloaded by its manager (a broken bond on a starved machine, a loader that was killed) or a process that
/// died just falls silent, and its last report (often OK) would stand for it. ROS's diagnostic_aggregator and the
/// robot monitors mark such a status stale the same way, after a timeout without reports.
#pragma once

#include <diagnostic_msgs/DiagnosticArray.h>
#include <diagnostic_msgs/DiagnosticStatus.h>

#include <cstdint>
#include <map>
#include <string>

namespace substation_perception
{
class HealthBoard
{
public:
  struct Entry
  {
    diagnostic_msgs::DiagnosticStatus last;
    int reports = 0, warn = 0, error = 0;
    double last_seen_s = 0.0;  ///< the monitor's clock when the last report arrived
  };

  /// stale_after_s: no report for longer than this is STALE (the stages report every ~diagnostics_period, 1 s by
  /// default; 5 s is the aggregator's default timeout).
  explicit HealthBoard(double stale_after_s = 5.0) : stale_after_s_(stale_after_s) {}

  /// Takes every status of `array`, received at `now_s` (a steady or wall clock: the reports' stamps are the
  /// publishers' clocks, simulated in a bag replay).
  void add(const diagnostic_msgs::DiagnosticArray& array, double now_s);

  bool stale(const Entry& e, double now_s) const { return now_s - e.last_seen_s > stale_after_s_; }
  /// The status's level now: its last report's, or DiagnosticStatus::STALE.
  std::uint8_t level(const Entry& e, double now_s) const;
  /// The status's message now: its last report's, or "no report for N s (last: LEVEL message)".
  std::string message(const Entry& e, double now_s) const;
  /// The statuses by name.
  const std::map<std::string, Entry>& entries() const { return entries_; }
  double staleAfter() const { return stale_after_s_; }

private:
  double stale_after_s_;
  std::map<std::string, Entry> entries_;
};

/// "OK", "WARN", "ERROR" or "STALE" (a level out of range reads as STALE).
const char* levelName(std::uint8_t level);
}  // namespace substation_perception
