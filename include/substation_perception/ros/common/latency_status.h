/// \file
/// \brief The LatencyProbe's status on /diagnostics: for each output it follows, the latency from the input's
/// arrival (p50 / p90 / p99 / max of the window and since the start) and the inputs lost on the way.
///
/// Levels: WARN when the window lost inputs (no output within the timeout), had inputs and no output has come yet
/// (not connected), or its p99 is over warn_p99_ms; ERROR when inputs were lost and none was answered (the chain
/// stopped). Without inputs: OK, idle.
#pragma once

#include "substation_perception/common/latency_tracker.h"

#include <diagnostic_msgs/DiagnosticStatus.h>

#include <string>
#include <vector>

namespace substation_perception
{
struct LatencyReport
{
  std::string output;  ///< the output topic, e.g. cuboids
  core::LatencyFigures window, total;
};

diagnostic_msgs::DiagnosticStatus latencyStatus(const std::string& name, const std::string& input,
                                                const std::vector<LatencyReport>& reports, double warn_p99_ms);
}  // namespace substation_perception
