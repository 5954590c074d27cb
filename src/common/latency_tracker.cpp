#include "substation_perception/common/latency_tracker.h"

#include <algorithm>
#include <cmath>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr double kBinMs = 0.1;
constexpr int kBins = 20000;  // 2 s
}  // namespace

LatencyTracker::LatencyTracker(double timeout_s, std::size_t max_pending)
  : timeout_s_(timeout_s), max_pending_(std::max<std::size_t>(1, max_pending))
{
  total_.histogram.assign(kBins, 0);
  window_.histogram.assign(kBins, 0);
}

void LatencyTracker::input(double stamp, double now)
{
  expire(now);
  ++total_.inputs;
  ++window_.inputs;
  if (pending_.size() >= max_pending_) expireOne();
  pending_.emplace_back(stamp, now);
}

bool LatencyTracker::output(double stamp, double now)
{
  // Newest first: the output is almost always of one of the last few inputs.
  for (auto it = pending_.rbegin(); it != pending_.rend(); ++it)
  {
    if (it->first != stamp) continue;
    if (total_.matched == 0) first_matched_arrival_ = it->second;
    record((now - it->second) * 1e3);
    pending_.erase(std::next(it).base());
    return true;
  }
  ++total_.unmatched;
  ++window_.unmatched;
  return false;
}

void LatencyTracker::expire(double now)
{
  while (!pending_.empty() && now - pending_.front().second > timeout_s_) expireOne();
}

void LatencyTracker::expireOne()
{
  const double arrival = pending_.front().second;
  pending_.pop_front();
  // Until the first output the chain is not connected yet (lazy subscriptions, processes starting): not a loss. An
  // input older than the first one answered is of that time too, though it expires after it (the network soak: a
  // cloud whose image came before the segmenter had subscribed was filed as lost, counted by no stage).
  if (total_.matched == 0 || arrival < first_matched_arrival_)
  {
    ++total_.before_first;
    ++window_.before_first;
  }
  else
  {
    ++total_.lost;
    ++window_.lost;
  }
}

void LatencyTracker::record(double latency_ms)
{
  const int bin = std::min(kBins - 1, std::max(0, static_cast<int>(latency_ms / kBinMs)));
  for (Counts* c : {&total_, &window_})
  {
    ++c->matched;
    ++c->histogram[bin];
    c->max_ms = std::max(c->max_ms, latency_ms);
  }
}

LatencyFigures LatencyTracker::takeWindow()
{
  const LatencyFigures f = figures(window_);
  window_ = Counts();
  window_.histogram.assign(kBins, 0);
  return f;
}

LatencyFigures LatencyTracker::figures(const Counts& c)
{
  LatencyFigures f;
  f.inputs = c.inputs;
  f.matched = c.matched;
  f.lost = c.lost;
  f.unmatched = c.unmatched;
  f.before_first = c.before_first;
  f.max_ms = c.max_ms;
  if (c.matched == 0) return f;
  // The upper edge of the bin that holds the q-quantile (nearest rank): never below the true value.
  double* out[] = {&f.p50_ms, &f.p90_ms, &f.p99_ms};
  const double q[] = {0.50, 0.90, 0.99};
  long long seen = 0;
  int k = 0;
  for (int b = 0; b < kBins && k < 3; ++b)
  {
    seen += c.histogram[b];
    while (k < 3 && seen >= static_cast<long long>(std::ceil(q[k] * c.matched)))
    {
      *out[k] = std::min((b + 1) * kBinMs, c.max_ms);
      ++k;
    }
  }
  return f;
}

}  // namespace core
}  // namespace substation_perception
