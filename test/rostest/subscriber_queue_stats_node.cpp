// rostest of subscriberQueueStats / publishersOf: a subscription with a queue of one whose callbacks never run (its
// callback queue is not spun) drops all but the newest of five messages, and roscpp's getBusStats, read over XML-RPC
// from this very node, says so.
#include "substation_perception/ros/common/subscriber_queue_stats.h"

#include <gtest/gtest.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <std_msgs/UInt32.h>

#include <boost/function.hpp>
#include <boost/make_shared.hpp>

#include <algorithm>
#include <cstdint>
#include <string>

namespace sp = substation_perception;

namespace
{
const char* kTopic = "/queue_stats_test/chatter";

bool statsOf(const std::string& topic, sp::SubscriberQueueStats* out, std::string* error)
{
  for (const auto& s : sp::subscriberQueueStats(ros::this_node::getName(), error))
    if (s.topic == topic)
    {
      *out = s;
      return true;
    }
  return false;
}
}  // namespace

TEST(SubscriberQueueStats, CountsWhatAFullQueuePushedOut)
{
  ros::NodeHandle nh;
  ros::CallbackQueue never_spun;
  ros::NodeHandle stalled;
  stalled.setCallbackQueue(&never_spun);
  int delivered = 0;
  const boost::function<void(const std_msgs::UInt32ConstPtr&)> count = [&delivered](const std_msgs::UInt32ConstPtr&)
  { ++delivered; };
  ros::Subscriber sub = stalled.subscribe<std_msgs::UInt32>(kTopic, 1, count);
  ros::Publisher pub = nh.advertise<std_msgs::UInt32>(kTopic, 10);
  for (int i = 0; i < 100 && pub.getNumSubscribers() == 0; ++i) ros::WallDuration(0.02).sleep();
  ASSERT_EQ(pub.getNumSubscribers(), 1u);

  sp::SubscriberQueueStats before;
  std::string error;
  ASSERT_TRUE(statsOf(kTopic, &before, &error)) << error;
  EXPECT_EQ(before.received, 0);
  EXPECT_EQ(before.dropped, 0);

  // Shared messages: roscpp hands them to an intra-process subscription inside publish().
  for (std::uint32_t i = 0; i < 5; ++i)
  {
    const auto m = boost::make_shared<std_msgs::UInt32>();
    m->data = i;
    pub.publish(m);
  }
  sp::SubscriberQueueStats after;
  for (int i = 0; i < 100; ++i)
  {
    ASSERT_TRUE(statsOf(kTopic, &after, &error)) << error;
    if (after.received == 5 && after.dropped == 4) break;
    ros::WallDuration(0.02).sleep();
  }
  EXPECT_EQ(after.received, 5);
  EXPECT_EQ(after.dropped, 4);  // the queue of one kept the newest
  never_spun.callAvailable();
  EXPECT_EQ(delivered, 1);
}

TEST(SubscriberQueueStats, PublishersOfATopicAndAnUnknownNode)
{
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<std_msgs::UInt32>("/queue_stats_test/other", 1);
  const auto nodes = sp::publishersOf("/queue_stats_test/other");
  EXPECT_NE(std::find(nodes.begin(), nodes.end(), ros::this_node::getName()), nodes.end());
  EXPECT_TRUE(sp::publishersOf("/queue_stats_test/nobody").empty());

  std::string error;
  EXPECT_TRUE(sp::subscriberQueueStats("/no_such_node", &error).empty());
  EXPECT_NE(error.find("does not know node /no_such_node"), std::string::npos) << error;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "subscriber_queue_stats_test");
  ros::NodeHandle keep_alive;  // roscpp's threads (XML-RPC, connections) run from the first handle to the last
  return RUN_ALL_TESTS();
}
