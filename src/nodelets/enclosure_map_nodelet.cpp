// EnclosureMap: cuboids (+ points or a depth image) + tf -> an OctoMap of the substation in the map frame and a lasting
// registry of enclosures; voxel / enclosure markers, one tf frame per enclosure, the inspection path; save / load /
// reset / clear-box / list / inspection-path services; autosave. Thin glue around core::OccupancyMap,
// core::EnclosureRegistry, core::inspectionPath and core::saveMap; see doc/enclosure_map.md. The services live in
// ros/map/services, the periodic outputs in ros/map/publishers, the parameters in ros/map/params, the frames for the
// octree in ros/map/frame_input.
//
// Not lazy: the map must accumulate whether or not anyone watches it. Threading: the manager may run callbacks
// concurrently; state_->mutex guards the map, the registry and last_stamp_; the parameters are read-only after
// onInit.
#include "substation_perception/common/detection.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/keyed_throttle.h"
#include "substation_perception/ros/common/stage_health.h"
#include "substation_perception/ros/common/tf_filtered_subscriber.h"
#include "substation_perception/ros/map/frame_input.h"
#include "substation_perception/ros/map/messages.h"
#include "substation_perception/ros/map/params.h"
#include "substation_perception/ros/map/publishers.h"
#include "substation_perception/ros/map/services.h"

#include <substation_perception/CuboidArray.h>

#include <nodelet/nodelet.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <pluginlib/class_list_macros.hpp>
#ifdef SP_HAVE_OCTOMAP_MSGS
#include <octomap_msgs/Octomap.h>
#endif

#include <boost/bind/bind.hpp>
#include <boost/thread/mutex.hpp>

#include <memory>
#include <string>

namespace substation_perception
{
class EnclosureMapNodelet : public nodelet::Nodelet
{
public:
  ~EnclosureMapNodelet() override
  {
    // Unload or shutdown: a last save (a SIGKILL gets none; the autosave covers it).
    autosave_timer_.stop();
    publish_timer_.stop();
    health_reporter_ = HealthReporter();  // its timer before the health it reads
    cuboids_.shutdown();
    frames_.shutdown();
    if (services_ && p_.autosave_on_shutdown) services_->saveOnShutdown();
  }

private:
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      p_ = readEnclosureMapParams(pnh);
      state_.reset(new MapState(p_.map, p_.registry));
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("EnclosureMap not started: %s", e.what());
      throw;
    }
    services_.reset(new MapServices(state_.get(), p_.services, getName()));
    if (p_.load_on_start) services_->loadOnStart();
    const std::string& map_frame = p_.services.map_frame;

    // Before the first subscription: its callbacks run on the nodelet's thread while onInit goes on.
    health_.reset(new StageHealth(getName(), "EnclosureMap", readHealthThresholds(pnh)));
    health_reporter_.start(nh, pnh, health_.get());
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(30.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));

    publishers_.advertise(nh, getName());
#ifdef SP_HAVE_OCTOMAP_MSGS
    octomap_pub_ = nh.advertise<octomap_msgs::Octomap>("octomap_binary", 1, true);
#endif
    services_->advertise(pnh);

    // A cuboid message tf cannot place is an input the map dropped, and why (before, its health said "no input").
    cuboids_.onDrop(
        [this](const std::string& why)
        {
          health_->input();
          health_->dropped(1, why);
        });
    cuboids_.subscribe(nh, "cuboids", p_.queue_size, *tf_buffer_, map_frame,
                       boost::bind(&EnclosureMapNodelet::onCuboids, this, boost::placeholders::_1), getName());
    if (p_.insert_cloud)
      frames_.start(nh, p_.depth_input, p_.cloud_insert_period, *tf_buffer_, map_frame, getName(),
                    boost::bind(&EnclosureMapNodelet::insertFrame, this, boost::placeholders::_1,
                                boost::placeholders::_2, boost::placeholders::_3));
    publish_timer_ = nh.createTimer(ros::Duration(p_.publish_period), &EnclosureMapNodelet::onPublish, this);
    if (p_.autosave_period > 0.0 && !p_.services.directory.empty())
      autosave_timer_ = nh.createTimer(ros::Duration(p_.autosave_period), &EnclosureMapNodelet::onAutosave, this);
    NODELET_INFO("EnclosureMap: frame %s, resolution %.3f m, max range %.1f m, confirm after %d, map %s/%s",
                 map_frame.c_str(), p_.map.resolution, p_.map.max_range, p_.registry.confirm_sightings,
                 p_.services.directory.empty() ? "(no directory: not saved)" : p_.services.directory.c_str(),
                 p_.services.name.c_str());
  }

  bool lookup(const std::string& topic, const std_msgs::Header& header, Eigen::Isometry3d* T_map_sensor)
  {
    try
    {
      *T_map_sensor =
          tf2::transformToEigen(tf_buffer_->lookupTransform(p_.services.map_frame, header.frame_id, header.stamp));
      return true;
    }
    catch (const tf2::TransformException& e)
    {
      if (throttle_.pass(topic + ": lookup " + header.frame_id))
        NODELET_WARN("%s: %s: dropped", topic.c_str(), e.what());
      return false;
    }
  }

  void onCuboids(const CuboidArrayConstPtr& msg)
  {
    const HealthFrame health(health_.get(), msg->header.stamp);
    Eigen::Isometry3d T;
    if (!lookup("cuboids", msg->header, &T)) return health_->empty("cuboids: no transform to the map frame");
    boost::mutex::scoped_lock lock(state_->mutex);
    for (const Cuboid& c : msg->cuboids)
    {
      if (!c.dimensions_known)
      {
        if (c.class_name != core::kUnknownClass && throttle_.pass("cuboids: unknown class " + c.class_name))
          NODELET_WARN("cuboids: class '%s' has no catalog dimensions: not mapped", c.class_name.c_str());
        continue;
      }
      // The centre of a box cut by the image border or hidden by its neighbour is unobservable along the cut
      // side (the chain's partial fits are off by 10-40 cm on the cabinet row): left out by default.
      if (c.partial && !p_.use_partial) continue;
      core::EnclosureObservation o;
      if (!toEnclosureObservation(c, T, msg->header.stamp.toSec(), &o))
      {
        if (throttle_.pass("cuboids: bad pose"))
          NODELET_WARN("cuboids: id %u (%s): non-finite position or non-unit quaternion: ignored", c.id,
                       c.class_name.c_str());
        continue;
      }
      const core::ObserveResult res = state_->registry.observe(o);
      if (!res.accepted)
      {
        if (throttle_.pass("cuboids: rejected " + res.problem))
          NODELET_WARN("cuboids: id %u (%s): %s: ignored", c.id, c.class_name.c_str(), res.problem.c_str());
        continue;
      }
      if (res.newly_confirmed) NODELET_INFO("enclosure %u (%s) confirmed", res.id, c.class_name.c_str());
      if (res.replaced)
        NODELET_INFO("enclosure %u (%s) revised: nearer, surer sightings disagreed with its pose", res.id,
                     c.class_name.c_str());
    }
    last_stamp_ = msg->header.stamp;
  }

  /// A cloud or depth image (MapFrameInput) into the octree, from where tf places it.
  void insertFrame(const std::string& topic, const std_msgs::Header& header, const core::CloudView& view)
  {
    Eigen::Isometry3d T;
    if (!lookup(topic, header, &T)) return health_->problem(topic + ": no transform to the map frame: not inserted");
    boost::mutex::scoped_lock lock(state_->mutex);
    const core::InsertStats s = state_->map.insertCloud(view, T);  // reads the message in place
    NODELET_DEBUG("%s: %d points, %d endpoint voxels, %.1f ms", topic.c_str(), s.valid_points, s.endpoints,
                  s.milliseconds);
  }

  void onPublish(const ros::TimerEvent&)
  {
    boost::mutex::scoped_lock lock(state_->mutex);
    const ros::Time now = ros::Time::now();
    state_->registry.expire((last_stamp_.isZero() ? now : last_stamp_).toSec());
    if (p_.insert_enclosures)
      for (const core::Enclosure& e : state_->registry.enclosures())
        if (e.confirmed) state_->map.insertBox(e.pose(), e.dimensions);
    std_msgs::Header header;
    header.frame_id = p_.services.map_frame;
    header.stamp = now;
    publishers_.publish(*state_, p_, header);
#ifdef SP_HAVE_OCTOMAP_MSGS
    if (octomap_pub_.getNumSubscribers() > 0)
    {
      octomap_msgs::OctomapPtr m = boost::make_shared<octomap_msgs::Octomap>();
      m->header = header;
      m->binary = true;
      m->id = "OcTree";
      m->resolution = state_->map.resolution();
      const std::string data = state_->map.toBinaryData();
      m->data.assign(data.begin(), data.end());
      octomap_pub_.publish(m);
    }
#endif
  }

  void onAutosave(const ros::TimerEvent&)
  {
    const std::string problem = services_->autosave();
    if (!problem.empty()) health_->problem(problem);
  }

  EnclosureMapParams p_;  // read in onInit, then only read

  std::unique_ptr<MapState> state_;  // map and registry, guarded by state_->mutex
  std::unique_ptr<MapServices> services_;
  std::unique_ptr<StageHealth> health_;  // cuboids in, integrated; tf and autosave problems
  HealthReporter health_reporter_;
  ros::Time last_stamp_;  // of the last cuboids (state_->mutex)

  KeyedThrottle throttle_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  TfFilteredSubscriber<CuboidArray> cuboids_;
  MapFrameInput frames_;
  MapPublishers publishers_;
#ifdef SP_HAVE_OCTOMAP_MSGS
  ros::Publisher octomap_pub_;
#endif
  ros::Timer publish_timer_, autosave_timer_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::EnclosureMapNodelet, nodelet::Nodelet)
