#include "substation_perception/ros/common/latency_status.h"

#include <diagnostic_msgs/KeyValue.h>

#include <algorithm>
#include <cstdio>

namespace substation_perception
{
namespace
{
void add(diagnostic_msgs::DiagnosticStatus* s, const std::string& key, const std::string& value)
{
  diagnostic_msgs::KeyValue v;
  v.key = key;
  v.value = value;
  s->values.push_back(v);
}

std::string ms(double x)
{
  if (x < 0.0) return "-";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", x);
  return buf;
}
}  // namespace

diagnostic_msgs::DiagnosticStatus latencyStatus(const std::string& name, const std::string& input,
                                                const std::vector<LatencyReport>& reports, double warn_p99_ms)
{
  diagnostic_msgs::DiagnosticStatus s;
  s.name = name;
  s.hardware_id = "LatencyProbe";
  s.level = diagnostic_msgs::DiagnosticStatus::OK;
  std::string problems;
  bool any_input = false;
  for (const LatencyReport& r : reports)
  {
    const std::string p = input + "->" + r.output + " ";
    any_input = any_input || r.window.inputs > 0;
    add(&s, p + "p50 (ms)", ms(r.window.p50_ms));
    add(&s, p + "p90 (ms)", ms(r.window.p90_ms));
    add(&s, p + "p99 (ms)", ms(r.window.p99_ms));
    add(&s, p + "max (ms)", ms(r.window.max_ms));
    add(&s, p + "p50 total (ms)", ms(r.total.p50_ms));
    add(&s, p + "p99 total (ms)", ms(r.total.p99_ms));
    add(&s, p + "max total (ms)", ms(r.total.max_ms));
    add(&s, p + "inputs total", std::to_string(r.total.inputs));
    add(&s, p + "answered total", std::to_string(r.total.matched));
    add(&s, p + "lost total", std::to_string(r.total.lost));
    add(&s, p + "before the first answer total", std::to_string(r.total.before_first));
    add(&s, p + "outputs without input total", std::to_string(r.total.unmatched));
    std::string problem;
    if (r.window.lost > 0 && r.window.matched == 0)
    {
      s.level = diagnostic_msgs::DiagnosticStatus::ERROR;
      problem = r.output + ": " + std::to_string(r.window.lost) + " inputs, no output";
    }
    else if (r.window.lost > 0)
    {
      s.level = std::max<unsigned char>(s.level, diagnostic_msgs::DiagnosticStatus::WARN);
      problem = r.output + ": " + std::to_string(r.window.lost) + " inputs lost";
    }
    else if (r.window.before_first > 0)
    {
      s.level = std::max<unsigned char>(s.level, diagnostic_msgs::DiagnosticStatus::WARN);
      problem = r.output + ": none yet for " + std::to_string(r.total.before_first) + " inputs";
    }
    else if (r.window.p99_ms > warn_p99_ms)
    {
      s.level = std::max<unsigned char>(s.level, diagnostic_msgs::DiagnosticStatus::WARN);
      problem = r.output + ": p99 " + ms(r.window.p99_ms) + " ms > " + ms(warn_p99_ms) + " ms";
    }
    if (!problem.empty()) problems += (problems.empty() ? "" : "; ") + problem;
  }
  if (!problems.empty())
    s.message = problems;
  else if (!any_input)
    s.message = "idle: no " + input;
  else
    s.message = "OK";
  return s;
}
}  // namespace substation_perception
