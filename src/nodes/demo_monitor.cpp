// demo_monitor: a plain node that watches the demo's topics and prints what the chain saw
// (frames, objects, rates), every few seconds and at the end. The headless demo's eyes.
#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>

#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace
{
template <class M>
ros::Subscriber subscribe(ros::NodeHandle& nh, const std::string& topic,
                          const boost::function<void(const boost::shared_ptr<const M>&)>& callback)
{
  return nh.subscribe<M>(topic, 2, callback);
}

struct TopicStats
{
  int messages = 0;
  double first = -1.0, last = -1.0;
  std::size_t items = 0;  // cuboids / detections summed over messages
  double rate() const { return messages > 1 && last > first ? (messages - 1) / (last - first) : 0.0; }
};

std::map<std::string, TopicStats> g_stats;
std::set<std::string> g_classes_seen;
std::set<int> g_ids_seen;

void count(const std::string& topic, std::size_t items)
{
  TopicStats& s = g_stats[topic];
  const double now = ros::WallTime::now().toSec();
  if (s.first < 0) s.first = now;
  s.last = now;
  ++s.messages;
  s.items += items;
}

void printSummary(double elapsed, bool final_summary)
{
  std::printf("%s after %.1f s:\n", final_summary ? "=== demo summary" : "--- demo", elapsed);
  for (const auto& kv : g_stats)
  {
    const TopicStats& s = kv.second;
    std::printf("  %-36s %6d msgs  %6.1f Hz", kv.first.c_str(), s.messages, s.rate());
    if (s.items > 0) std::printf("  %.1f objects/msg", static_cast<double>(s.items) / s.messages);
    std::printf("\n");
  }
  std::string classes;
  for (const auto& c : g_classes_seen) classes += (classes.empty() ? "" : ", ") + c;
  std::printf("  enclosures seen: %zu distinct ids, classes: %s\n", g_ids_seen.size(), classes.c_str());
  std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv)
{
  ros::init(argc, argv, "demo_monitor");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  double duration = 20.0;
  pnh.param("duration", duration, duration);

  std::vector<ros::Subscriber> subs;
  subs.push_back(subscribe<sensor_msgs::PointCloud2>(
      nh, "camera/points", [](const sensor_msgs::PointCloud2ConstPtr& m) {
        count("camera/points (" + std::to_string(m->width) + "x" + std::to_string(m->height) + ")", 0);
      }));
  subs.push_back(subscribe<substation_perception::InstanceSegmentation>(
      nh, "camera/segmentation", [](const substation_perception::InstanceSegmentationConstPtr& m) {
        count("camera/segmentation", m->detections.size());
      }));
  subs.push_back(subscribe<substation_perception::CuboidArray>(
      nh, "camera/ground_truth/cuboids", [](const substation_perception::CuboidArrayConstPtr& m) {
        count("camera/ground_truth/cuboids", m->cuboids.size());
        for (const auto& c : m->cuboids)
        {
          g_ids_seen.insert(c.id);
          g_classes_seen.insert(c.class_name);
        }
      }));
  std::vector<std::string> extra;
  pnh.param("cuboid_topics", extra, extra);
  for (const std::string& topic : extra)
    subs.push_back(subscribe<substation_perception::CuboidArray>(
        nh, topic, [topic](const substation_perception::CuboidArrayConstPtr& m) { count(topic, m->cuboids.size()); }));

  const ros::WallTime start = ros::WallTime::now();
  ros::WallTime last_print = start;
  ros::Rate loop(50);
  while (ros::ok() && (ros::WallTime::now() - start).toSec() < duration)
  {
    ros::spinOnce();
    if ((ros::WallTime::now() - last_print).toSec() >= 5.0)
    {
      printSummary((ros::WallTime::now() - start).toSec(), false);
      last_print = ros::WallTime::now();
    }
    loop.sleep();
  }
  printSummary((ros::WallTime::now() - start).toSec(), true);
  const bool saw_frames = !g_stats.empty() && g_ids_seen.size() > 0;
  if (!saw_frames) std::printf("  no frames with enclosures were received: is the camera running?\n");
  ros::shutdown();
  return saw_frames ? 0 : 1;
}
