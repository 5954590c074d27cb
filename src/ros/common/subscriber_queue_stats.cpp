#include "substation_perception/ros/common/subscriber_queue_stats.h"

#include <ros/master.h>
#include <ros/network.h>
#include <ros/this_node.h>
#include <xmlrpcpp/XmlRpcClient.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cstdint>

namespace substation_perception
{
namespace
{
bool isArray(XmlRpc::XmlRpcValue& v, int min_size)
{
  return v.getType() == XmlRpc::XmlRpcValue::TypeArray && v.size() >= min_size;
}

long long asInt(XmlRpc::XmlRpcValue& v)
{
  return v.getType() == XmlRpc::XmlRpcValue::TypeInt ? static_cast<int>(v) : 0;
}
}  // namespace

std::vector<SubscriberQueueStats> subscriberQueueStats(const std::string& node, std::string* error)
{
  std::vector<SubscriberQueueStats> out;
  std::string dummy;
  std::string& why = error ? *error : dummy;
  why.clear();
  XmlRpc::XmlRpcValue args, response, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, response, payload, false) ||
      payload.getType() != XmlRpc::XmlRpcValue::TypeString)
  {
    why = "the master does not know node " + node;
    return out;
  }
  std::string host;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port))
  {
    why = "node " + node + " has no usable URI: " + static_cast<std::string>(payload);
    return out;
  }
  XmlRpc::XmlRpcValue request, result;
  request[0] = ros::this_node::getName();
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  // Not execute(): it waits without end for a node that accepted the connection and does not answer.
  bool done = client.executeNonBlock("getBusStats", request);
  if (done)
  {
    client._disp.work(2.0);  // seconds; returns once the answer is in
    done = client.executeCheckDone(result) && result.valid();
  }
  // The slave API's answer is [code, status, [publish stats, subscribe stats, service stats]]; roscpp's (1.15)
  // overwrites its code and status with the stats, so [publish stats, subscribe stats, ...] arrives. Subscribe
  // stats: [[topic, [[connection id, bytes received, messages received, drops, connected], ...]], ...].
  XmlRpc::XmlRpcValue* stats = nullptr;
  if (done && isArray(result, 2) && result[0].getType() == XmlRpc::XmlRpcValue::TypeArray)
    stats = &result;  // roscpp
  else if (done && isArray(result, 3) && asInt(result[0]) == 1 && isArray(result[2], 2))
    stats = &result[2];  // the API as documented (rospy)
  if (stats == nullptr || (*stats)[1].getType() != XmlRpc::XmlRpcValue::TypeArray)
  {
    why = "node " + node + " did not answer getBusStats within 2 s";
    return out;
  }
  XmlRpc::XmlRpcValue& subscriptions = (*stats)[1];
  for (int i = 0; i < subscriptions.size(); ++i)
  {
    XmlRpc::XmlRpcValue& s = subscriptions[i];
    if (!isArray(s, 2) || s[0].getType() != XmlRpc::XmlRpcValue::TypeString) continue;
    SubscriberQueueStats topic_stats;
    topic_stats.topic = static_cast<std::string>(s[0]);
    if (s[1].getType() == XmlRpc::XmlRpcValue::TypeArray)
      for (int c = 0; c < s[1].size(); ++c)
        if (isArray(s[1][c], 4))
        {
          topic_stats.received += asInt(s[1][c][2]);
          topic_stats.dropped += std::max(0LL, asInt(s[1][c][3]));  // rospy: -1, not counted
        }
    out.push_back(topic_stats);
  }
  return out;
}

std::vector<std::string> publishersOf(const std::string& topic)
{
  std::vector<std::string> out;
  XmlRpc::XmlRpcValue args, response, payload;
  args[0] = ros::this_node::getName();
  // payload: [publishers, subscribers, services], each [[name, [node, ...]], ...].
  if (!ros::master::execute("getSystemState", args, response, payload, false) || !isArray(payload, 1) ||
      payload[0].getType() != XmlRpc::XmlRpcValue::TypeArray)
    return out;
  for (int i = 0; i < payload[0].size(); ++i)
  {
    XmlRpc::XmlRpcValue& t = payload[0][i];
    if (!isArray(t, 2) || t[0].getType() != XmlRpc::XmlRpcValue::TypeString ||
        static_cast<std::string>(t[0]) != topic || t[1].getType() != XmlRpc::XmlRpcValue::TypeArray)
      continue;
    for (int n = 0; n < t[1].size(); ++n)
      if (t[1][n].getType() == XmlRpc::XmlRpcValue::TypeString) out.push_back(static_cast<std::string>(t[1][n]));
  }
  return out;
}
}  // namespace substation_perception
