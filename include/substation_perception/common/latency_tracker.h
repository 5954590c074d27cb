/// \file
/// \brief End-to-end latency of a chain, matched by stamp: when each input arrived, when the output with the same
/// stamp arrived; percentiles of the difference, and the inputs that got no output (lost somewhere on the way).
/// ROS-free (seconds as doubles); the LatencyProbe nodelet feeds it wall times. Not thread-safe: one caller.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
struct LatencyFigures
{
  long long inputs = 0;        ///< inputs seen
  long long matched = 0;       ///< outputs that found their input
  long long lost = 0;          ///< inputs with no output within the timeout, once outputs have begun
  long long before_first = 0;  ///< inputs that expired unanswered and arrived before the first answered one
  long long unmatched = 0;     ///< outputs whose input was never seen (or had expired)
  double p50_ms = -1.0, p90_ms = -1.0, p99_ms = -1.0, max_ms = -1.0;  ///< of the matched ones; -1: none yet
};

class LatencyTracker
{
public:
  /// timeout_s: an input with no output after this long counts as lost; max_pending bounds the memory.
  explicit LatencyTracker(double timeout_s = 1.0, std::size_t max_pending = 1000);

  /// An input with this stamp arrived at `now`.
  void input(double stamp, double now);
  /// An output with this stamp arrived at `now`; false when it matched no pending input.
  bool output(double stamp, double now);
  /// Counts the inputs older than the timeout as lost (call before reading the figures).
  void expire(double now);

  /// Since the start (histogram of 0.1 ms bins up to 2 s; beyond counts as 2 s).
  LatencyFigures total() const { return figures(total_); }
  /// Since the last call to takeWindow (and a new window).
  LatencyFigures takeWindow();

private:
  struct Counts
  {
    long long inputs = 0, matched = 0, lost = 0, unmatched = 0, before_first = 0;
    double max_ms = -1.0;
    std::vector<std::uint32_t> histogram;
  };
  void record(double latency_ms);
  void expireOne();
  static LatencyFigures figures(const Counts& c);

  double timeout_s_;
  std::size_t max_pending_;
  std::deque<std::pair<double, double>> pending_;  // (stamp, arrival), in arrival order
  Counts total_, window_;
  double first_matched_arrival_ = 0.0;  // the arrival of the first input answered (valid once total_.matched > 0)
};

}  // namespace core
}  // namespace substation_perception
