// LatencyTracker: outputs matched to their inputs by stamp, percentiles within a bin (0.1 ms) of the exact ones,
// inputs without an output counted as lost after the timeout (before the first output: not connected yet), outputs
// without an input counted apart, windows.
#include "substation_perception/common/latency_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace sp = substation_perception;

TEST(LatencyTracker, PercentilesOfMatchedOutputsAreWithinABinOfTheExactOnes)
{
  sp::core::LatencyTracker t(1.0);
  std::mt19937 rng(3);
  std::exponential_distribution<double> delay(1.0 / 0.015);  // a long tail, mean 15 ms
  std::vector<double> exact;
  double now = 0.0;
  for (int i = 0; i < 3000; ++i)
  {
    const double stamp = i / 30.0;
    now = stamp + 0.002;
    t.input(stamp, now);
    const double d = std::min(0.5, delay(rng));
    ASSERT_TRUE(t.output(stamp, now + d));
    exact.push_back(d * 1e3);
  }
  std::sort(exact.begin(), exact.end());
  const sp::core::LatencyFigures f = t.total();
  EXPECT_EQ(f.inputs, 3000);
  EXPECT_EQ(f.matched, 3000);
  EXPECT_EQ(f.lost, 0);
  EXPECT_EQ(f.unmatched, 0);
  const auto rank = [&](double q) { return exact[static_cast<std::size_t>(std::ceil(q * exact.size())) - 1]; };
  EXPECT_NEAR(f.p50_ms, rank(0.50), 0.1);
  EXPECT_NEAR(f.p90_ms, rank(0.90), 0.1);
  EXPECT_NEAR(f.p99_ms, rank(0.99), 0.1);
  EXPECT_GE(f.p99_ms, rank(0.99));
  EXPECT_NEAR(f.max_ms, exact.back(), 1e-9);
}

TEST(LatencyTracker, InputsWithoutOutputAreLostAfterTheTimeoutAndStrayOutputsCountApart)
{
  sp::core::LatencyTracker t(0.5);
  t.input(0.0, 9.9);  // answered first: the losses count from it on
  EXPECT_TRUE(t.output(0.0, 9.95));
  t.input(1.0, 10.0);
  t.input(2.0, 10.1);
  t.input(3.0, 10.2);
  EXPECT_TRUE(t.output(2.0, 10.15));   // out of order is fine: matched by stamp
  EXPECT_FALSE(t.output(2.0, 10.16));  // a second output of the same stamp
  EXPECT_FALSE(t.output(9.0, 10.17));  // never seen
  t.expire(10.55);                     // 1.0 is over the timeout, 3.0 not yet
  sp::core::LatencyFigures f = t.total();
  EXPECT_EQ(f.lost, 1);
  EXPECT_EQ(f.unmatched, 2);
  EXPECT_EQ(f.matched, 2);
  EXPECT_NEAR(f.p50_ms, 50.0, 0.1);
  EXPECT_FALSE(t.output(1.0, 10.6));  // too late: already lost
  EXPECT_TRUE(t.output(3.0, 10.6));
}

TEST(LatencyTracker, WindowsStartAfreshTheTotalKeepsAll)
{
  sp::core::LatencyTracker t(1.0, 4);
  for (int i = 0; i < 6; ++i) t.input(i, i * 0.01);  // 6 inputs, room for 4: the two oldest go
  const sp::core::LatencyFigures first = t.takeWindow();
  EXPECT_EQ(first.before_first, 2);  // no output yet: the chain is not connected, that is not a loss
  EXPECT_EQ(first.lost, 0);
  const sp::core::LatencyFigures empty = t.takeWindow();
  EXPECT_EQ(empty.inputs, 0);
  EXPECT_EQ(empty.p50_ms, -1.0);
  EXPECT_TRUE(t.output(5, 0.2));
  EXPECT_EQ(t.takeWindow().matched, 1);
  EXPECT_EQ(t.total().inputs, 6);
  EXPECT_EQ(t.total().matched, 1);
  for (int i = 6; i < 11; ++i) t.input(i, 0.3);  // after the first output an input pushed out is lost
  EXPECT_EQ(t.total().lost, 1);                  // 6 makes room for 7 to 10; and 2, 3, 4 (still pending) ...
  EXPECT_EQ(t.total().before_first, 5);          // ... arrived before 5, the first answered: not losses
}

TEST(LatencyTracker, AnInputOlderThanTheFirstAnsweredIsNotALossThoughItExpiresAfterIt)
{
  // The network soak: a cloud whose colour image came before the segmenter had subscribed is never answered; it
  // expires a second later, after the next clouds were answered. Losses begin with the first answered input.
  sp::core::LatencyTracker t(1.0);
  t.input(0, 0.00);  // before the chain was connected
  t.input(1, 0.03);  // the first answered
  EXPECT_TRUE(t.output(1, 0.05));
  t.input(2, 0.06);  // after it: never answered, a loss
  t.input(3, 0.09);
  EXPECT_TRUE(t.output(3, 0.10));
  t.input(4, 1.50);  // expires 0 and 2
  EXPECT_EQ(t.total().before_first, 1);
  EXPECT_EQ(t.total().lost, 1);
  EXPECT_EQ(t.total().matched, 2);
}
