// NewestWins: frames handed over before the stage's turn do not queue up: only the newest waits, the ones it
// replaced are counted as dropped, one run is queued at a time, and every frame is processed when the stage keeps
// up. Runs through a real ros::CallbackQueue, as a nodelet's.
#include "substation_perception/ros/common/newest_wins.h"

#include <ros/callback_queue.h>

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace sp = substation_perception;

namespace
{
struct Stage
{
  Stage()
  {
    slot.init([this](const int& f) { process(f); }, [this] { ++drops; }, sp::postTo(&queue, this));
  }
  void process(int f)
  {
    if (f < 0) throw std::runtime_error("bad frame");
    done.push_back(f);
  }
  ros::CallbackQueue queue;
  sp::NewestWins<int> slot;
  std::vector<int> done;
  int drops = 0;
};
}  // namespace

TEST(NewestWins, WhenTheStageKeepsUpEveryFrameIsProcessedInOrder)
{
  Stage s;
  for (int i = 0; i < 5; ++i)
  {
    s.slot.admit(i);
    s.queue.callAvailable();  // its turn comes before the next frame
  }
  EXPECT_EQ(s.done, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(s.drops, 0);
}

TEST(NewestWins, FramesArrivingBeforeTheirTurnAreReplacedByTheNewestAndCounted)
{
  Stage s;
  for (int i = 0; i < 6; ++i) s.slot.admit(i);  // a burst: the stage's turn comes after all six
  EXPECT_TRUE(s.done.empty());                  // handing over does not process
  s.queue.callAvailable();
  EXPECT_EQ(s.done, (std::vector<int>{5}));  // one run was queued, for the newest
  EXPECT_EQ(s.drops, 5);
  EXPECT_TRUE(s.queue.isEmpty());
  s.slot.admit(6);  // and it takes frames again
  s.queue.callAvailable();
  EXPECT_EQ(s.done.back(), 6);
}

TEST(NewestWins, AThrowingStageStillTakesTheNextFrame)
{
  Stage s;
  s.slot.admit(-1);
  EXPECT_THROW(s.queue.callAvailable(), std::runtime_error);
  s.slot.admit(2);
  s.queue.callAvailable();
  EXPECT_EQ(s.done, (std::vector<int>{2}));
}
