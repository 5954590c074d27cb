// demo_monitor: a plain node that watches the demo's topics and prints what the chain saw
// (frames, objects, rates), every few seconds and at the end. The headless demo's eyes.
#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>

#include "substation_perception/chain/cuboid_pose.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/health_board.h"
#include "substation_perception/ros/common/subscriber_queue_stats.h"

#include <diagnostic_msgs/DiagnosticArray.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>

#include <algorithm>
#include <cmath>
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
// Fitted vs ground truth, matched by stamp and id.
std::map<double, substation_perception::CuboidArrayConstPtr> g_truth;
std::vector<double> g_trans_err_mm, g_rot_err_deg, g_latency_ms;
int g_fitted = 0, g_matched = 0;
// False when the chain's masks are not the simulator's (segmentation:=depth or onnx): their ids are not the ground
// truth's, so matching by id would measure nothing.
bool g_truth_masks = true;

double median(std::vector<double> v)
{
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Whole boxes (the ground truth not cut by the border, >= 2000 pixels) and those fitted within 2 % of their range and
// 2 deg, up to 4 m, 4-6 m (eval_accuracy's scene figure, through the nodelets), and those whose centre lies beyond the
// simulated sensor's 6 m (their far part has no depth: cut by the range, apart in eval_accuracy too).
constexpr double kSensorRange = 6.0;  // the simulated camera's default noise/max_range
int g_whole[3] = {0, 0, 0}, g_whole_ok[3] = {0, 0, 0};
std::map<std::string, std::pair<int, int>> g_whole_by_class;  // (fitted within, in view) up to 6 m

double rotationErrorRad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, const Eigen::Vector3d& dims)
{
  double best = 1e9;
  for (const Eigen::Matrix3d& sym : substation_perception::core::boxSymmetries(dims, 0.01))
    best = std::min(best, Eigen::AngleAxisd(b.linear().transpose() * a.linear() * sym).angle());
  return best;
}

void compare(const substation_perception::CuboidArray& fit)
{
  g_latency_ms.push_back((ros::Time::now() - fit.header.stamp).toSec() * 1e3);
  if (!g_truth_masks)
  {
    g_fitted += static_cast<int>(fit.cuboids.size());
    return;
  }
  const auto it = g_truth.find(fit.header.stamp.toSec());
  if (it != g_truth.end())
  {
    for (const auto& t : it->second->cuboids)
    {
      if (t.partial || t.n_points < 2000) continue;
      const Eigen::Isometry3d b = substation_perception::fromPoseMsg(t.pose.pose);
      const double range = b.translation().norm();
      const int bin = range <= 4.0 ? 0 : (range <= kSensorRange ? 1 : 2);
      ++g_whole[bin];
      std::pair<int, int> unused;
      std::pair<int, int>& by_class = bin < 2 ? g_whole_by_class[t.class_name] : unused;
      ++by_class.second;
      for (const auto& c : fit.cuboids)
      {
        if (c.id != t.id) continue;
        const Eigen::Isometry3d a = substation_perception::fromPoseMsg(c.pose.pose);
        const double rot = rotationErrorRad(a, b, Eigen::Vector3d(t.dimensions.x, t.dimensions.y, t.dimensions.z));
        if ((a.translation() - b.translation()).norm() <= 0.02 * range && rot <= 2.0 * M_PI / 180.0)
        {
          ++g_whole_ok[bin];
          ++by_class.first;
        }
      }
    }
  }
  for (const auto& c : fit.cuboids)
  {
    ++g_fitted;
    if (it == g_truth.end() || !c.dimensions_known || c.partial) continue;
    for (const auto& t : it->second->cuboids)
    {
      if (t.id != c.id) continue;
      const Eigen::Isometry3d a = substation_perception::fromPoseMsg(c.pose.pose);
      const Eigen::Isometry3d b = substation_perception::fromPoseMsg(t.pose.pose);
      const double best = rotationErrorRad(a, b, Eigen::Vector3d(t.dimensions.x, t.dimensions.y, t.dimensions.z));
      g_trans_err_mm.push_back((a.translation() - b.translation()).norm() * 1e3);
      g_rot_err_deg.push_back(best * 180.0 / M_PI);
      ++g_matched;
    }
  }
}
std::set<std::string> g_classes_seen;
std::set<int> g_ids_seen;
std::size_t g_enclosures_in_map = 0;
std::string g_last_distances;

void count(const std::string& topic, std::size_t items)
{
  TopicStats& s = g_stats[topic];
  const double now = ros::WallTime::now().toSec();
  if (s.first < 0) s.first = now;
  s.last = now;
  ++s.messages;
  s.items += items;
}

/// The nodelets' health from /diagnostics (a status whose reports stopped shows STALE).
substation_perception::HealthBoard g_health;

void onDiagnostics(const diagnostic_msgs::DiagnosticArrayConstPtr& m)
{
  g_health.add(*m, ros::WallTime::now().toSec());
}

std::string valueOf(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key)
{
  for (const auto& kv : s.values)
    if (kv.key == key) return kv.value;
  return "-";
}

void printHealth()
{
  if (g_health.entries().empty()) return;
  std::printf(
      "  health (/diagnostics; in / out Hz, in / out messages, dropped and empty results in all, median "
      "processing ms; STALE: no report for over %.0f s):\n",
      g_health.staleAfter());
  const double now = ros::WallTime::now().toSec();
  for (const auto& kv : g_health.entries())
  {
    const substation_perception::HealthBoard::Entry& e = kv.second;
    const diagnostic_msgs::DiagnosticStatus& s = e.last;
    if (s.hardware_id == "LatencyProbe" && !g_health.stale(e, now)) continue;  // below
    const std::string drop_why = valueOf(s, "last drop reason");
    std::printf("    %-5s %-44s %5s / %-5s %7s / %-7s drop %-4s empty %-4s %6s ms  (%d WARN, %d ERROR of %d)  %s%s%s\n",
                substation_perception::levelName(g_health.level(e, now)), kv.first.c_str(),
                valueOf(s, "input rate (Hz)").c_str(), valueOf(s, "output rate (Hz)").c_str(),
                valueOf(s, "inputs total").c_str(), valueOf(s, "outputs total").c_str(),
                valueOf(s, "dropped total").c_str(), valueOf(s, "empty results total").c_str(),
                valueOf(s, "processing median (ms)").c_str(), e.warn, e.error, e.reports,
                g_health.message(e, now).c_str(),
                drop_why == "-" ? "" : "; dropped: ", drop_why == "-" ? "" : drop_why.c_str());
  }
  for (const auto& kv : g_health.entries())
  {
    const diagnostic_msgs::DiagnosticStatus& s = kv.second.last;
    if (s.hardware_id != "LatencyProbe" || g_health.stale(kv.second, now)) continue;
    std::printf("  latency from the cloud's arrival (%s, %s; last second | since the start):\n", kv.first.c_str(),
                s.message.c_str());
    for (const char* out : {"cuboids", "distances"})
    {
      const std::string p = std::string("points->") + out + " ";
      if (valueOf(s, p + "inputs total") == "-") continue;
      std::printf(
          "    %-9s p50 %5s  p99 %5s  max %5s ms | p50 %5s  p99 %5s  max %5s ms; %s of %s clouds answered, %s "
          "lost, %s before the first\n",
          out, valueOf(s, p + "p50 (ms)").c_str(), valueOf(s, p + "p99 (ms)").c_str(),
          valueOf(s, p + "max (ms)").c_str(), valueOf(s, p + "p50 total (ms)").c_str(),
          valueOf(s, p + "p99 total (ms)").c_str(), valueOf(s, p + "max total (ms)").c_str(),
          valueOf(s, p + "answered total").c_str(), valueOf(s, p + "inputs total").c_str(),
          valueOf(s, p + "lost total").c_str(), valueOf(s, p + "before the first answer total").c_str());
    }
  }
}

/// What roscpp itself dropped from full subscriber queues in each node that reports health (the stages' own
/// counts do not include it): a line a node, and the topics with drops.
void printQueueDrops()
{
  bool header = false;
  for (const std::string& node : substation_perception::publishersOf("/diagnostics"))
  {
    if (node == ros::this_node::getName()) continue;
    if (!header)
      std::printf("  roscpp subscriber queues (getBusStats; messages pushed out of a full queue before a callback):\n");
    header = true;
    std::string error;
    const auto stats = substation_perception::subscriberQueueStats(node, &error);
    if (!error.empty())
    {
      std::printf("    %s: %s\n", node.c_str(), error.c_str());
      continue;
    }
    long long received = 0, dropped = 0;
    std::string topics;
    for (const auto& s : stats)
    {
      received += s.received;
      dropped += s.dropped;
      if (s.dropped > 0) topics += "; " + s.topic + " " + std::to_string(s.dropped);
    }
    // The drops are all of a topic's callbacks in that node together, the messages received once a topic.
    std::printf("    %s: roscpp queue drops %lld, %lld messages received (%zu topics)%s\n", node.c_str(), dropped,
                received, stats.size(), topics.c_str());
  }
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
  if (g_fitted > 0 && !g_truth_masks)
    std::printf(
        "  fitted cuboids: %d; median latency stamp->cuboids %.1f ms; accuracy against the ground truth not "
        "measured: the chain's masks are not the simulator's (their ids are not the ground truth's)\n",
        g_fitted, median(g_latency_ms));
  else if (g_fitted > 0)
    std::printf(
        "  fitted cuboids: %d; %d whole fits matched to ground truth: median error %.1f mm, %.2f deg; "
        "median latency stamp->cuboids %.1f ms\n",
        g_fitted, g_matched, median(g_trans_err_mm), median(g_rot_err_deg), median(g_latency_ms));
  const auto share = [](int ok, int all) { return all > 0 ? 100.0 * ok / all : 0.0; };
  if (g_whole[0] + g_whole[1] + g_whole[2] > 0)
    std::printf(
        "  whole boxes in view (not cut, >= 2000 px) fitted within 2 %% of range and 2 deg: up to 4 m %d of %d "
        "(%.1f %%), 4-6 m %d of %d (%.1f %%); centre beyond the sensor's 6 m (far part without depth) %d of %d\n",
        g_whole_ok[0], g_whole[0], share(g_whole_ok[0], g_whole[0]), g_whole_ok[1], g_whole[1],
        share(g_whole_ok[1], g_whole[1]), g_whole_ok[2], g_whole[2]);
  if (!g_whole_by_class.empty())
  {
    std::printf("    by class (up to 6 m):");
    for (const auto& kv : g_whole_by_class)
      std::printf(" %s %d/%d", kv.first.c_str(), kv.second.first, kv.second.second);
    std::printf("\n");
  }
  if (g_enclosures_in_map > 0) std::printf("  enclosures in the map: %zu\n", g_enclosures_in_map);
  if (!g_last_distances.empty()) std::printf("  distances (last frame): %s\n", g_last_distances.c_str());
  std::string classes;
  for (const auto& c : g_classes_seen) classes += (classes.empty() ? "" : ", ") + c;
  std::printf("  enclosures seen: %zu distinct ids, classes: %s\n", g_ids_seen.size(), classes.c_str());
  printHealth();
  printQueueDrops();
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
  double stale_after = g_health.staleAfter();
  pnh.param("stale_after_s", stale_after, stale_after);
  pnh.param("masks_from_ground_truth", g_truth_masks, g_truth_masks);
  if (stale_after > 0)
    g_health = substation_perception::HealthBoard(stale_after);
  else
    ROS_ERROR("%s/stale_after_s: %g must be > 0: the default %g s kept", pnh.getNamespace().c_str(), stale_after,
              g_health.staleAfter());

  std::vector<ros::Subscriber> subs;
  // The camera's frames counted by their camera_info (published with each cloud): a subscription to the 5 MB clouds
  // made the camera serialise each one for this process.
  subs.push_back(subscribe<sensor_msgs::CameraInfo>(
      nh, "camera/color/camera_info",
      [](const sensor_msgs::CameraInfoConstPtr& m) {
        count("camera frames (camera_info, " + std::to_string(m->width) + "x" + std::to_string(m->height) + ")", 0);
      }));
  subs.push_back(subscribe<substation_perception::InstanceSegmentation>(
      nh, "camera/segmentation",
      [](const substation_perception::InstanceSegmentationConstPtr& m)
      { count("camera/segmentation", m->detections.size()); }));
  subs.push_back(subscribe<substation_perception::CuboidArray>(nh, "camera/ground_truth/cuboids",
                                                               [](const substation_perception::CuboidArrayConstPtr& m)
                                                               {
                                                                 count("camera/ground_truth/cuboids",
                                                                       m->cuboids.size());
                                                                 g_truth[m->header.stamp.toSec()] = m;
                                                                 while (g_truth.size() > 100)
                                                                   g_truth.erase(g_truth.begin());
                                                                 for (const auto& c : m->cuboids)
                                                                 {
                                                                   g_ids_seen.insert(c.id);
                                                                   g_classes_seen.insert(c.class_name);
                                                                 }
                                                               }));
  subs.push_back(subscribe<substation_perception::CuboidArray>(nh, "perception/cuboids",
                                                               [](const substation_perception::CuboidArrayConstPtr& m)
                                                               {
                                                                 count("perception/cuboids", m->cuboids.size());
                                                                 compare(*m);
                                                               }));
  subs.push_back(subscribe<substation_perception::CuboidArray>(nh, "perception/enclosures",
                                                               [](const substation_perception::CuboidArrayConstPtr& m)
                                                               {
                                                                 count("perception/enclosures (map)",
                                                                       m->cuboids.size());
                                                                 g_enclosures_in_map = m->cuboids.size();
                                                               }));
  subs.push_back(subscribe<substation_perception::ObjectDistanceArray>(
      nh, "perception/distances",
      [](const substation_perception::ObjectDistanceArrayConstPtr& m)
      {
        count("perception/distances", m->objects.size());
        g_last_distances.clear();
        char item[96];
        for (const auto& o : m->objects)
        {
          if (!o.valid) continue;
          std::snprintf(item, sizeof(item), "%s%s %.2f m", g_last_distances.empty() ? "" : ", ", o.class_name.c_str(),
                        o.distance);
          g_last_distances += item;
        }
      }));
  subs.push_back(nh.subscribe("/diagnostics", 50, &onDiagnostics));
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
