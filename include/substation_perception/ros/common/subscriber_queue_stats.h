/// \file
/// \brief roscpp's own count of the messages it dropped from full subscriber queues, read from a running node over
/// its XML-RPC `getBusStats` (the slave API, answered by roscpp's own thread). A stage's /diagnostics count the
/// frames it superseded; a message roscpp pushed out of a full `~queue_size` queue before any callback saw it shows
/// only here. roscpp counts per topic and process (all callbacks of the topic in that process together), and its
/// getBusStats gives one publisher link a topic (roscpp 1.15 fills index 0 for every link, so with several
/// publishers the last link's figures).
#pragma once

#include <string>
#include <vector>

namespace substation_perception
{
struct SubscriberQueueStats
{
  std::string topic;
  long long received = 0;  ///< messages that reached the node's subscription
  long long dropped = 0;   ///< pushed out of a full subscriber queue before a callback took them
};

/// The subscriptions of the node named `node` (e.g. /nodelet_manager). Empty, with `error` set, when the master does
/// not know it or it does not answer.
std::vector<SubscriberQueueStats> subscriberQueueStats(const std::string& node, std::string* error);

/// The nodes that publish `topic` (the master's system state); empty when none or the master does not answer.
std::vector<std::string> publishersOf(const std::string& topic);
}  // namespace substation_perception
