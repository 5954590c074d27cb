// EnclosureMap: cuboids (+ points) + tf -> an OctoMap of the substation in the map frame and a lasting registry
// of enclosures; voxel / enclosure markers, one tf frame per enclosure, the inspection path; save / load / reset /
// clear-box / list / inspection-path services; autosave. Thin glue around core::OccupancyMap,
// core::EnclosureRegistry, core::inspectionPath and core::saveMap; see doc/enclosure_map.md.
//
// Not lazy: the map must accumulate whether or not anyone watches it. Threading: the manager may run callbacks
// concurrently; one mutex guards the map, the registry and the parameters that services change.
#include "substation_perception/common/config_error.h"
#include "substation_perception/map/enclosure_registry.h"
#include "substation_perception/map/inspection_path.h"
#include "substation_perception/map/map_store.h"
#include "substation_perception/map/occupancy_map.h"
#include "substation_perception/ros/conversions.h"
#include "substation_perception/ros/cuboid_markers.h"
#include "substation_perception/ros/keyed_throttle.h"

#include <substation_perception/ClearBox.h>
#include <substation_perception/CuboidArray.h>
#include <substation_perception/EnclosureArray.h>
#include <substation_perception/GetInspectionPath.h>
#include <substation_perception/ListEnclosures.h>
#include <substation_perception/LoadMap.h>
#include <substation_perception/SaveMap.h>

#include <message_filters/subscriber.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_srvs/Empty.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/message_filter.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>
#include <pluginlib/class_list_macros.hpp>
#ifdef SP_HAVE_OCTOMAP_MSGS
#include <octomap_msgs/Octomap.h>
#endif

#include <boost/bind/bind.hpp>
#include <boost/thread/mutex.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

namespace substation_perception
{
namespace
{
Eigen::Matrix3d rotateBlock(const std::array<double, 36>& c, int r0, const Eigen::Matrix3d& r)
{
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) m(i, k) = c[(r0 + i) * 6 + r0 + k];
  return r * m * r.transpose();
}

/// Blue (low) -> red (high), as octomap_server's height colouring.
std_msgs::ColorRGBA heightColor(double h)
{
  h = std::min(1.0, std::max(0.0, h));
  const double hue = (1.0 - h) * 4.0;  // 0..4: red, yellow, green, cyan, blue
  const int i = static_cast<int>(std::floor(hue));
  const double f = hue - i;
  std_msgs::ColorRGBA c;
  c.a = 1.0;
  switch (std::min(i, 3))
  {
    case 0:
      c.r = 1;
      c.g = f;
      c.b = 0;
      break;
    case 1:
      c.r = 1 - f;
      c.g = 1;
      c.b = 0;
      break;
    case 2:
      c.r = 0;
      c.g = 1;
      c.b = f;
      break;
    default:
      c.r = 0;
      c.g = 1 - f;
      c.b = 1;
      break;
  }
  return c;
}
}  // namespace

class EnclosureMapNodelet : public nodelet::Nodelet
{
public:
  ~EnclosureMapNodelet() override
  {
    // Unload or shutdown: a last save (a SIGKILL gets none; the autosave covers it).
    autosave_timer_.stop();
    publish_timer_.stop();
    cuboid_filter_.reset();
    cloud_filter_.reset();
    if (registry_ && !map_directory_.empty() && autosave_on_shutdown_) save(map_name_, "shutdown");
  }

private:
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    core::OccupancyMapConfig mc;
    core::EnclosureRegistryConfig rc;
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param("resolution", mc.resolution, mc.resolution);
    pnh.param("sensor_model/max_range", mc.max_range, mc.max_range);
    pnh.param("sensor_model/hit", mc.hit, mc.hit);
    pnh.param("sensor_model/miss", mc.miss, mc.miss);
    pnh.param("sensor_model/min", mc.min, mc.min);
    pnh.param("sensor_model/max", mc.max, mc.max);
    pnh.param("cloud_decimation", mc.cloud_decimation, mc.cloud_decimation);
    pnh.param("confirm_sightings", rc.confirm_sightings, rc.confirm_sightings);
    pnh.param("tentative_timeout", rc.tentative_timeout_s, rc.tentative_timeout_s);
    pnh.param("association/max_centre_distance_rel", rc.max_centre_distance_rel, rc.max_centre_distance_rel);
    pnh.param("association/min_iou", rc.min_iou, rc.min_iou);
    pnh.param("association/max_rotation_deg", rc.max_rotation_deg, rc.max_rotation_deg);
    pnh.param("insert_cloud", insert_cloud_, true);
    pnh.param("cloud_insert_period", cloud_insert_period_, 0.5);
    pnh.param("use_partial", use_partial_, false);
    pnh.param("insert_enclosures", insert_enclosures_, true);
    pnh.param<std::string>("map_directory", map_directory_, "");
    pnh.param<std::string>("map_name", map_name_, "map");
    pnh.param("load_on_start", load_on_start_, true);
    pnh.param("autosave_period", autosave_period_, 30.0);
    pnh.param("autosave_on_shutdown", autosave_on_shutdown_, true);
    pnh.param("publish_period", publish_period_, 1.0);
    pnh.param("hide_enclosure_voxels", hide_enclosure_voxels_, true);
    pnh.param("publish_tf", publish_tf_, true);
    pnh.param<std::string>("tf_prefix", tf_prefix_, "enclosure_");
    pnh.param("queue_size", queue_size_, 10);
    pnh.param("inspection_id", inspection_id_, 0);
    pnh.param<std::string>("inspection/face", inspection_.face, "");
    pnh.param("inspection/standoff", inspection_.standoff, 0.10);
    pnh.param("inspection/step", inspection_.step, 0.10);
    try
    {
      if (map_frame_.empty()) throw core::ConfigError("map_frame", "must not be empty");
      if (!map_directory_.empty() || pnh.hasParam("map_name"))
      {
        const std::string bad = core::checkMapName(map_name_);
        if (!bad.empty()) throw core::ConfigError("map_name", bad);
      }
      if (queue_size_ < 1) throw core::ConfigError("queue_size", "must be >= 1");
      if (!(publish_period_ > 0.0)) throw core::ConfigError("publish_period", "must be > 0");
      if (!(inspection_.standoff >= 0.0) || !(inspection_.step > 0.0))
        throw core::ConfigError("inspection", "standoff must be >= 0 and step > 0");
      map_.reset(new core::OccupancyMap(mc));
      registry_.reset(new core::EnclosureRegistry(rc));
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("EnclosureMap not started: %s", e.what());
      throw;
    }

    if (!map_directory_.empty() && load_on_start_ && core::mapExists(map_directory_, map_name_))
    {
      std::string message;
      if (load(map_name_, &message))
        NODELET_INFO("EnclosureMap: %s", message.c_str());
      else
      {
        // Never overwrite a map that could not be read: it may be the only copy of a day's work.
        autosave_blocked_ = true;
        NODELET_ERROR(
            "EnclosureMap: %s; starting with an empty map, autosave off until save_map, load_map or "
            "reset is called",
            message.c_str());
      }
    }

    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(30.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));
    tf_broadcaster_.reset(new tf2_ros::TransformBroadcaster());

    voxel_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("occupied_cells_vis_array", 1, true);
    voxel_cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("octomap_point_cloud_centers", 1, true);
    enclosure_pub_ = nh.advertise<CuboidArray>("enclosures", 1, true);
    enclosure_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("enclosure_markers", 1, true);
    path_pub_ = nh.advertise<nav_msgs::Path>("inspection_path", 1, true);
    path_marker_pub_ = nh.advertise<visualization_msgs::Marker>("inspection_path_marker", 1, true);
#ifdef SP_HAVE_OCTOMAP_MSGS
    octomap_pub_ = nh.advertise<octomap_msgs::Octomap>("octomap_binary", 1, true);
#endif
    services_.push_back(pnh.advertiseService("save_map", &EnclosureMapNodelet::onSave, this));
    services_.push_back(pnh.advertiseService("load_map", &EnclosureMapNodelet::onLoad, this));
    services_.push_back(pnh.advertiseService("reset", &EnclosureMapNodelet::onReset, this));
    services_.push_back(pnh.advertiseService("clear_bbx", &EnclosureMapNodelet::onClearBox, this));
    services_.push_back(pnh.advertiseService("list_enclosures", &EnclosureMapNodelet::onList, this));
    services_.push_back(pnh.advertiseService("get_inspection_path", &EnclosureMapNodelet::onGetPath, this));

    cuboid_sub_.subscribe(nh, "cuboids", queue_size_);
    cuboid_filter_.reset(
        new tf2_ros::MessageFilter<CuboidArray>(cuboid_sub_, *tf_buffer_, map_frame_, queue_size_, nh));
    cuboid_filter_->registerCallback(&EnclosureMapNodelet::onCuboids, this);
    cuboid_filter_->registerFailureCallback(boost::bind(&EnclosureMapNodelet::onTfFailure<CuboidArray>, this, "cuboids",
                                                        boost::placeholders::_1, boost::placeholders::_2));
    if (insert_cloud_)
    {
      cloud_sub_.subscribe(nh, "points", 2);  // a slow map drops clouds rather than lagging behind
      cloud_filter_.reset(
          new tf2_ros::MessageFilter<sensor_msgs::PointCloud2>(cloud_sub_, *tf_buffer_, map_frame_, 2, nh));
      cloud_filter_->registerCallback(&EnclosureMapNodelet::onCloud, this);
      cloud_filter_->registerFailureCallback(boost::bind(&EnclosureMapNodelet::onTfFailure<sensor_msgs::PointCloud2>,
                                                         this, "points", boost::placeholders::_1,
                                                         boost::placeholders::_2));
    }
    publish_timer_ = nh.createTimer(ros::Duration(publish_period_), &EnclosureMapNodelet::onPublish, this);
    if (autosave_period_ > 0.0 && !map_directory_.empty())
      autosave_timer_ = nh.createTimer(ros::Duration(autosave_period_), &EnclosureMapNodelet::onAutosave, this);
    NODELET_INFO("EnclosureMap: frame %s, resolution %.3f m, max range %.1f m, confirm after %d, map %s/%s",
                 map_frame_.c_str(), mc.resolution, mc.max_range, rc.confirm_sightings,
                 map_directory_.empty() ? "(no directory: not saved)" : map_directory_.c_str(), map_name_.c_str());
  }

  template <class M>
  void onTfFailure(const std::string& topic, const boost::shared_ptr<const M>& msg,
                   tf2_ros::filter_failure_reasons::FilterFailureReason reason)
  {
    const char* why = reason == tf2_ros::filter_failure_reasons::OutTheBack     ? "older than the tf buffer"
                      : reason == tf2_ros::filter_failure_reasons::EmptyFrameID ? "empty frame_id"
                                                                                : "no transform";
    if (throttle_.pass(topic + ": tf " + why + msg->header.frame_id))
      NODELET_WARN("%s: %s from '%s' to '%s' at %.3f: dropped (the map keeps what it has)", topic.c_str(), why,
                   msg->header.frame_id.c_str(), map_frame_.c_str(), msg->header.stamp.toSec());
  }

  bool lookup(const std::string& topic, const std_msgs::Header& header, Eigen::Isometry3d* T_map_sensor)
  {
    try
    {
      *T_map_sensor = tf2::transformToEigen(tf_buffer_->lookupTransform(map_frame_, header.frame_id, header.stamp));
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
    Eigen::Isometry3d T;
    if (!lookup("cuboids", msg->header, &T)) return;
    const Eigen::Matrix3d r = T.linear();
    boost::mutex::scoped_lock lock(mutex_);
    for (const Cuboid& c : msg->cuboids)
    {
      if (!c.dimensions_known)
      {
        if (throttle_.pass("cuboids: unknown class " + c.class_name))
          NODELET_WARN("cuboids: class '%s' has no catalog dimensions: not mapped", c.class_name.c_str());
        continue;
      }
      // The centre of a box cut by the image border or hidden by its neighbour is unobservable along the cut
      // side (the chain's partial fits are off by 10-40 cm on the cabinet row): left out by default.
      if (c.partial && !use_partial_) continue;
      core::EnclosureObservation o;
      o.class_name = c.class_name;
      o.dimensions = Eigen::Vector3d(c.dimensions.x, c.dimensions.y, c.dimensions.z);
      const geometry_msgs::Pose& p = c.pose.pose;
      const double qn = std::sqrt(p.orientation.x * p.orientation.x + p.orientation.y * p.orientation.y +
                                  p.orientation.z * p.orientation.z + p.orientation.w * p.orientation.w);
      if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-3 || !std::isfinite(p.position.x) ||
          !std::isfinite(p.position.y) || !std::isfinite(p.position.z))
      {
        if (throttle_.pass("cuboids: bad pose"))
          NODELET_WARN("cuboids: id %u (%s): non-finite position or non-unit quaternion: ignored", c.id,
                       c.class_name.c_str());
        continue;
      }
      const Eigen::Isometry3d T_map_box = T * fromPoseMsg(p);
      o.position = T_map_box.translation();
      o.rotation = T_map_box.linear();
      std::array<double, 36> cov;
      std::copy(c.pose.covariance.begin(), c.pose.covariance.end(), cov.begin());
      const Eigen::Matrix3d pt = rotateBlock(cov, 0, r), rt = rotateBlock(cov, 3, r);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
        {
          o.covariance[i * 6 + k] = pt(i, k);
          o.covariance[(i + 3) * 6 + k + 3] = rt(i, k);
        }
      o.face = c.face;
      o.stamp = msg->header.stamp.toSec();
      const core::ObserveResult res = registry_->observe(o);
      if (!res.accepted)
      {
        if (throttle_.pass("cuboids: rejected " + res.problem))
          NODELET_WARN("cuboids: id %u (%s): %s: ignored", c.id, c.class_name.c_str(), res.problem.c_str());
        continue;
      }
      if (res.newly_confirmed) NODELET_INFO("enclosure %u (%s) confirmed", res.id, c.class_name.c_str());
    }
    last_stamp_ = msg->header.stamp;
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg)
  {
    // A full 640x480 insertion costs far more than a 30 Hz frame: insert at most every
    // ~cloud_insert_period seconds (stamp time) so the map never starves the rest of the manager.
    {
      boost::mutex::scoped_lock lock(cloud_rate_mutex_);
      if (!last_cloud_stamp_.isZero() && msg->header.stamp >= last_cloud_stamp_ &&
          (msg->header.stamp - last_cloud_stamp_).toSec() < cloud_insert_period_)
        return;
      last_cloud_stamp_ = msg->header.stamp;
    }
    core::CloudView view;
    const std::string problem = makeCloudView(*msg, &view);
    if (!problem.empty())
    {
      if (throttle_.pass("points: " + problem)) NODELET_WARN("points: %s: not inserted", problem.c_str());
      return;
    }
    Eigen::Isometry3d T;
    if (!lookup("points", msg->header, &T)) return;
    boost::mutex::scoped_lock lock(mutex_);
    const core::InsertStats s = map_->insertCloud(view, T);  // reads the message in place
    NODELET_DEBUG("points: %d points, %d endpoint voxels, %.1f ms", s.valid_points, s.endpoints, s.milliseconds);
  }

  void onPublish(const ros::TimerEvent&)
  {
    boost::mutex::scoped_lock lock(mutex_);
    const ros::Time now = ros::Time::now();
    registry_->expire((last_stamp_.isZero() ? now : last_stamp_).toSec());
    if (insert_enclosures_)
      for (const core::Enclosure& e : registry_->enclosures())
        if (e.confirmed) map_->insertBox(e.pose(), e.dimensions);
    publishEnclosures(now);
    publishVoxels(now);
    publishPath(now);
  }

  void publishEnclosures(const ros::Time& now)
  {
    CuboidArrayPtr out = boost::make_shared<CuboidArray>();
    out->header.frame_id = map_frame_;
    out->header.stamp = now;
    std::vector<geometry_msgs::TransformStamped> frames;
    for (const core::Enclosure& e : registry_->enclosures())
    {
      if (!e.confirmed) continue;
      Cuboid c;
      c.id = static_cast<std::uint16_t>(e.id);
      c.class_name = e.class_name;
      c.score = 1.0f;
      c.pose.pose = toPoseMsg(e.pose());
      std::copy(e.covariance.begin(), e.covariance.end(), c.pose.covariance.begin());
      c.dimensions.x = e.dimensions.x();
      c.dimensions.y = e.dimensions.y();
      c.dimensions.z = e.dimensions.z();
      c.face = e.mostSeenFace();
      c.dimensions_known = true;
      out->cuboids.push_back(c);
      geometry_msgs::TransformStamped t;
      t.header = out->header;
      t.child_frame_id = tf_prefix_ + std::to_string(e.id);
      t.transform.translation.x = e.position.x();
      t.transform.translation.y = e.position.y();
      t.transform.translation.z = e.position.z();
      t.transform.rotation = c.pose.pose.orientation;
      frames.push_back(t);
    }
    if (publish_tf_ && !frames.empty()) tf_broadcaster_->sendTransform(frames);
    if (enclosure_marker_pub_.getNumSubscribers() > 0)
    {
      visualization_msgs::MarkerArrayPtr markers = makeCuboidMarkers(*out, nullptr, "enclosure");
      const double res = map_->resolution();
      for (visualization_msgs::Marker& m : markers->markers)
      {
        if (m.type == visualization_msgs::Marker::CUBE)
        {
          // Opaque and one voxel larger: the enclosure's own occupied voxels (centres inside the box, so up
          // to half a voxel outside it) would otherwise hide it in the voxel map.
          m.scale.x += res;
          m.scale.y += res;
          m.scale.z += res;
          m.color.a = 1.0f;
        }
        else if (m.type == visualization_msgs::Marker::TEXT_VIEW_FACING)
        {
          // Labels with the registry's sightings, above the box (map z is up) instead of inside it.
          if (const core::Enclosure* e = registry_->find(static_cast<std::uint32_t>(m.id)))
          {
            m.text = e->class_name + " #" + std::to_string(e->id) + " (" + std::to_string(e->times_seen) + "x)";
            m.pose.position.z += 0.5 * e->dimensions.z() + 0.12;
          }
        }
      }
      enclosure_marker_pub_.publish(markers);
    }
    enclosure_pub_.publish(out);
  }

  void publishVoxels(const ros::Time& now)
  {
    const bool markers = voxel_marker_pub_.getNumSubscribers() > 0, cloud = voxel_cloud_pub_.getNumSubscribers() > 0;
#ifdef SP_HAVE_OCTOMAP_MSGS
    if (octomap_pub_.getNumSubscribers() > 0)
    {
      octomap_msgs::OctomapPtr m = boost::make_shared<octomap_msgs::Octomap>();
      m->header.frame_id = map_frame_;
      m->header.stamp = now;
      m->binary = true;
      m->id = "OcTree";
      m->resolution = map_->resolution();
      const std::string data = map_->toBinaryData();
      m->data.assign(data.begin(), data.end());
      octomap_pub_.publish(m);
    }
#endif
    if (!markers && !cloud) return;
    const std::vector<core::OccupiedVoxel> voxels = map_->occupiedVoxels();
    float zmin = 1e9f, zmax = -1e9f;
    for (const core::OccupiedVoxel& v : voxels)
    {
      zmin = std::min(zmin, v.centre.z());
      zmax = std::max(zmax, v.centre.z());
    }
    if (markers)
    {
      // One CUBE_LIST per tree depth, as octomap_server's occupied_cells_vis_array.
      visualization_msgs::MarkerArrayPtr out = boost::make_shared<visualization_msgs::MarkerArray>();
      const int depth = map_->treeDepth();
      out->markers.resize(depth + 1);
      for (int d = 0; d <= depth; ++d)
      {
        visualization_msgs::Marker& m = out->markers[d];
        m.header.frame_id = map_frame_;
        m.header.stamp = now;
        m.ns = "occupied_cells";
        m.id = d;
        m.type = visualization_msgs::Marker::CUBE_LIST;
        const double size = map_->resolution() * std::pow(2.0, depth - d);
        m.scale.x = m.scale.y = m.scale.z = size;
        m.pose.orientation.w = 1.0;
        m.color.a = 1.0;
      }
      // The confirmed enclosures are drawn as boxes (enclosure_markers): their voxels, and the surface voxels
      // within one voxel of them, would hide those boxes, so the marker view leaves them out.
      struct Hidden
      {
        Eigen::Isometry3d box_from_map;
        Eigen::Vector3d half;
      };
      std::vector<Hidden> hidden;
      if (hide_enclosure_voxels_)
        for (const core::Enclosure& e : registry_->enclosures())
          if (e.confirmed && e.dimensions.allFinite())
            hidden.push_back(Hidden{e.pose().inverse(), 0.5 * e.dimensions.array() + map_->resolution()});
      for (const core::OccupiedVoxel& v : voxels)
      {
        bool inside = false;
        for (const Hidden& h : hidden)
          inside = inside || ((h.box_from_map * v.centre.cast<double>()).cwiseAbs().array() <= h.half.array()).all();
        if (inside) continue;
        visualization_msgs::Marker& m = out->markers[std::min(std::max(v.depth, 0), depth)];
        geometry_msgs::Point p;
        p.x = v.centre.x();
        p.y = v.centre.y();
        p.z = v.centre.z();
        m.points.push_back(p);
        m.colors.push_back(heightColor(zmax > zmin ? (v.centre.z() - zmin) / (zmax - zmin) : 0.0));
      }
      for (visualization_msgs::Marker& m : out->markers)
        m.action = m.points.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
      voxel_marker_pub_.publish(out);
    }
    if (cloud)
    {
      sensor_msgs::PointCloud2Ptr pc = boost::make_shared<sensor_msgs::PointCloud2>();
      pc->header.frame_id = map_frame_;
      pc->header.stamp = now;
      sensor_msgs::PointCloud2Modifier mod(*pc);
      mod.setPointCloud2FieldsByString(1, "xyz");
      mod.resize(voxels.size());
      sensor_msgs::PointCloud2Iterator<float> x(*pc, "x"), y(*pc, "y"), z(*pc, "z");
      for (const core::OccupiedVoxel& v : voxels)
      {
        *x = v.centre.x();
        *y = v.centre.y();
        *z = v.centre.z();
        ++x;
        ++y;
        ++z;
      }
      voxel_cloud_pub_.publish(pc);
    }
  }

  bool makePath(std::uint32_t id, const core::InspectionPathRequest& req, nav_msgs::Path* path, std::string* face,
                std::string* error, const ros::Time& now)
  {
    const core::Enclosure* e = registry_->find(id);
    if (e == nullptr)
    {
      *error = "no enclosure " + std::to_string(id);
      return false;
    }
    const core::InspectionPath p = core::inspectionPath(*e, req);
    if (!p.ok())
    {
      *error = p.error;
      return false;
    }
    *face = p.face;
    path->header.frame_id = map_frame_;
    path->header.stamp = now;
    path->poses.clear();
    for (const Eigen::Isometry3d& t : p.poses)
    {
      geometry_msgs::PoseStamped s;
      s.header = path->header;
      s.pose = toPoseMsg(t);
      path->poses.push_back(s);
    }
    return true;
  }

  void publishPath(const ros::Time& now)
  {
    if (inspection_id_ <= 0) return;
    nav_msgs::PathPtr path = boost::make_shared<nav_msgs::Path>();
    std::string face, error;
    if (!makePath(static_cast<std::uint32_t>(inspection_id_), inspection_, path.get(), &face, &error, now))
    {
      if (throttle_.pass("inspection: " + error)) NODELET_WARN("inspection path: %s", error.c_str());
      return;
    }
    visualization_msgs::MarkerPtr m = boost::make_shared<visualization_msgs::Marker>();
    m->header = path->header;
    m->ns = "inspection_path";
    m->type = visualization_msgs::Marker::LINE_STRIP;
    m->pose.orientation.w = 1.0;
    m->scale.x = 0.02;
    m->color.r = 1.0;
    m->color.g = 0.0;
    m->color.b = 1.0;  // magenta: no class colour uses it
    m->color.a = 1.0;
    for (const geometry_msgs::PoseStamped& p : path->poses) m->points.push_back(p.pose.position);
    path_marker_pub_.publish(m);
    path_pub_.publish(path);
  }

  // ------------------------------------------------------------------------------------------ persistence
  bool save(const std::string& name, const std::string& why, std::string* message = nullptr)
  {
    boost::mutex::scoped_lock lock(mutex_);
    try
    {
      if (map_directory_.empty()) throw core::ConfigError("map_directory", "not set: nowhere to save");
      const core::SavedMapInfo info = core::saveMap(map_directory_, name, *map_, *registry_, map_frame_);
      const std::string m = why + " save: " + std::to_string(info.enclosures) + " enclosures, " +
                            std::to_string(info.octree_bytes) + " bytes of octree -> " + info.yaml_path;
      NODELET_DEBUG("%s", m.c_str());
      if (message) *message = m;
      return true;
    }
    catch (const std::exception& e)
    {
      const std::string m = why + " save of '" + name + "' failed: " + e.what();
      if (throttle_.pass(m)) NODELET_ERROR("%s", m.c_str());
      if (message) *message = m;
      return false;
    }
  }

  bool load(const std::string& name, std::string* message)
  {
    boost::mutex::scoped_lock lock(mutex_);
    try
    {
      if (map_directory_.empty()) throw core::ConfigError("map_directory", "not set: nowhere to load from");
      core::loadMap(map_directory_, name, map_.get(), registry_.get());
      *message = "loaded '" + name + "' from " + map_directory_ + ": " +
                 std::to_string(registry_->enclosures().size()) + " enclosures, " + std::to_string(map_->leafCount()) +
                 " leaves";
      return true;
    }
    catch (const std::exception& e)
    {
      *message = "cannot load '" + name + "': " + e.what() + " (current map unchanged)";
      return false;
    }
  }

  void onAutosave(const ros::TimerEvent&)
  {
    if (!autosave_blocked_) save(map_name_, "autosave");
  }

  bool onSave(SaveMap::Request& req, SaveMap::Response& res)
  {
    const std::string name = req.name.empty() ? map_name_ : req.name;
    const std::string bad = core::checkMapName(name);
    if (!bad.empty())
    {
      res.success = false;
      res.message = bad;
      NODELET_WARN("save_map rejected: %s", bad.c_str());
      return true;
    }
    res.success = save(name, "requested", &res.message);
    if (res.success)
    {
      res.path = map_directory_ + "/" + name + ".yaml";
      if (name == map_name_) autosave_blocked_ = false;
    }
    return true;
  }

  bool onLoad(LoadMap::Request& req, LoadMap::Response& res)
  {
    const std::string name = req.name.empty() ? map_name_ : req.name;
    res.success = load(name, &res.message);
    if (res.success)
    {
      NODELET_INFO("%s", res.message.c_str());
      boost::mutex::scoped_lock lock(mutex_);
      res.enclosures = static_cast<std::uint32_t>(registry_->enclosures().size());
      if (name == map_name_) autosave_blocked_ = false;
    }
    else
      NODELET_WARN("load_map: %s", res.message.c_str());
    return true;
  }

  bool onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
  {
    boost::mutex::scoped_lock lock(mutex_);
    map_->clear();
    registry_->clear();
    autosave_blocked_ = false;
    NODELET_INFO("map and registry reset");
    return true;
  }

  bool onClearBox(ClearBox::Request& req, ClearBox::Response& res)
  {
    const Eigen::Vector3d lo(req.min.x, req.min.y, req.min.z), hi(req.max.x, req.max.y, req.max.z);
    if (!lo.allFinite() || !hi.allFinite() || (lo.array() > hi.array()).any())
    {
      res.success = false;
      res.message = "min must be finite and <= max on every axis";
      return true;
    }
    boost::mutex::scoped_lock lock(mutex_);
    res.cleared_voxels = static_cast<std::uint32_t>(map_->clearBox(lo, hi));
    res.removed_enclosures = static_cast<std::uint32_t>(registry_->clearBox(lo, hi));
    res.success = true;
    return true;
  }

  bool onList(ListEnclosures::Request& req, ListEnclosures::Response& res)
  {
    boost::mutex::scoped_lock lock(mutex_);
    res.enclosures.header.frame_id = map_frame_;
    res.enclosures.header.stamp = ros::Time::now();
    for (const core::Enclosure& e : registry_->enclosures())
    {
      if (!e.confirmed && !req.include_tentative) continue;
      Enclosure m;
      m.id = e.id;
      m.class_name = e.class_name;
      m.pose.pose = toPoseMsg(e.pose());
      std::copy(e.covariance.begin(), e.covariance.end(), m.pose.covariance.begin());
      m.dimensions.x = e.dimensions.x();
      m.dimensions.y = e.dimensions.y();
      m.dimensions.z = e.dimensions.z();
      m.times_seen = static_cast<std::uint32_t>(e.times_seen);
      m.first_seen = ros::Time(std::max(0.0, e.first_seen));
      m.last_seen = ros::Time(std::max(0.0, e.last_seen));
      m.confirmed = e.confirmed;
      m.most_seen_face = e.mostSeenFace();
      res.enclosures.enclosures.push_back(m);
    }
    return true;
  }

  bool onGetPath(GetInspectionPath::Request& req, GetInspectionPath::Response& res)
  {
    core::InspectionPathRequest r = inspection_;
    r.face = req.face;
    if (req.standoff > 0.0) r.standoff = req.standoff;
    if (req.step > 0.0) r.step = req.step;
    boost::mutex::scoped_lock lock(mutex_);
    std::string error;
    res.success = makePath(req.id, r, &res.path, &res.face, &error, ros::Time::now());
    res.message = error;
    return true;
  }

  // Parameters
  std::string map_frame_, map_directory_, map_name_, tf_prefix_;
  double cloud_insert_period_ = 0.5;
  ros::Time last_cloud_stamp_;
  boost::mutex cloud_rate_mutex_;
  bool insert_cloud_ = true, insert_enclosures_ = true, load_on_start_ = true, autosave_on_shutdown_ = true;
  bool publish_tf_ = true, use_partial_ = false;
  double autosave_period_ = 30.0, publish_period_ = 1.0;
  bool hide_enclosure_voxels_ = true;  ///< occupied_cells_vis_array leaves out what the enclosure boxes show
  int queue_size_ = 10, inspection_id_ = 0;
  core::InspectionPathRequest inspection_;

  // State (guarded by mutex_)
  boost::mutex mutex_;
  std::unique_ptr<core::OccupancyMap> map_;
  std::unique_ptr<core::EnclosureRegistry> registry_;
  ros::Time last_stamp_;
  bool autosave_blocked_ = false;

  KeyedThrottle throttle_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  message_filters::Subscriber<CuboidArray> cuboid_sub_;
  message_filters::Subscriber<sensor_msgs::PointCloud2> cloud_sub_;
  std::unique_ptr<tf2_ros::MessageFilter<CuboidArray>> cuboid_filter_;
  std::unique_ptr<tf2_ros::MessageFilter<sensor_msgs::PointCloud2>> cloud_filter_;
  ros::Publisher voxel_marker_pub_, voxel_cloud_pub_, enclosure_pub_, enclosure_marker_pub_, path_pub_,
      path_marker_pub_;
#ifdef SP_HAVE_OCTOMAP_MSGS
  ros::Publisher octomap_pub_;
#endif
  std::vector<ros::ServiceServer> services_;
  ros::Timer publish_timer_, autosave_timer_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::EnclosureMapNodelet, nodelet::Nodelet)
