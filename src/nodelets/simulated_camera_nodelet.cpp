// SimulatedCamera: renders the simulated substation scene and publishes it like an RGB-D camera driver.
// Thin glue around core::SceneRenderer; see doc/simulated_camera.md.
//
// Threading: one ros::Timer on the nodelet's single-threaded queue does all the work, so no locking.
#include "substation_perception/io/camera_info_file.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/equipment.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/segmentation.h"
#include "substation_perception/ros/conversions.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>

#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>
#include <stdexcept>
#include <string>

namespace substation_perception
{
class SimulatedCameraNodelet : public nodelet::Nodelet
{
private:
  void onInit() override
  {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      configure(pnh);
    }
    catch (const std::exception& e)
    {
      // Throwing makes nodelet::Loader refuse this nodelet; the manager keeps running.
      NODELET_ERROR("SimulatedCamera not started: %s", e.what());
      throw std::runtime_error(std::string("SimulatedCamera: ") + e.what());
    }

    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("points", 2);
    image_pub_ = nh.advertise<sensor_msgs::Image>("color/image_raw", 2);
    info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("color/camera_info", 2);
    seg_pub_ = nh.advertise<InstanceSegmentation>("segmentation", 2);
    gt_cam_pub_ = nh.advertise<CuboidArray>("ground_truth/cuboids", 2);
    gt_map_pub_ = nh.advertise<CuboidArray>("ground_truth/cuboids_map", 2);
    gt_marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>("ground_truth/markers", 2);
    if (has_equipment_)
    {
      // Equipment for BoxDepth on its own topics, so the cuboid chain never sees it (doc/simulated_camera.md).
      equipment_pub_ = nh.advertise<InstanceSegmentation>("detections", 2);
      gt_distance_pub_ = nh.advertise<ObjectDistanceArray>("ground_truth/distances", 2);
    }

    publishStaticTf();
    timer_ = nh.createTimer(ros::Duration(1.0 / rate_), &SimulatedCameraNodelet::onTimer, this);
    NODELET_INFO("SimulatedCamera: scene '%s' (%zu enclosures, %zu objects), %dx%d at %.1f Hz, frame '%s'",
                 scene_file_.c_str(), renderer_->scene().enclosures().size(), renderer_->scene().objects.size(),
                 intrinsics_.width, intrinsics_.height, rate_, camera_frame_.c_str());
  }

  void configure(ros::NodeHandle& pnh)
  {
    if (!pnh.getParam("scene_file", scene_file_) || scene_file_.empty())
      throw core::ConfigError("~scene_file", "parameter is required (path of a scene YAML)");
    core::Scene scene = core::loadScene(scene_file_);

    std::string camera_info_file;
    pnh.param<std::string>("camera_info_file", camera_info_file, "");
    if (!camera_info_file.empty())
    {
      intrinsics_ = core::loadCameraInfoFile(camera_info_file);
    }
    else
    {
      pnh.param("width", intrinsics_.width, intrinsics_.width);
      pnh.param("height", intrinsics_.height, intrinsics_.height);
      pnh.param("fx", intrinsics_.fx, intrinsics_.fx);
      pnh.param("fy", intrinsics_.fy, intrinsics_.fy);
      pnh.param("cx", intrinsics_.cx, (intrinsics_.width - 1) / 2.0);
      pnh.param("cy", intrinsics_.cy, (intrinsics_.height - 1) / 2.0);
      const std::string problem = intrinsics_.validate();
      if (!problem.empty()) throw core::ConfigError("camera_info", problem);
    }

    pnh.param("rate", rate_, 30.0);
    if (!(rate_ > 0.0 && rate_ <= 1000.0)) throw core::ConfigError("~rate", "must be in (0, 1000] Hz");
    pnh.param("time_scale", time_scale_, 1.0);
    if (!(time_scale_ >= 0.0)) throw core::ConfigError("~time_scale", "must be >= 0");
    pnh.param<std::string>("frame_id", camera_frame_, "camera_color_optical_frame");
    pnh.param<std::string>("body_frame_id", body_frame_, "camera_link");
    pnh.param<std::string>("base_frame_id", base_frame_, "base_link");
    map_frame_ = scene.frame_id;
    pnh.param("publish_tf", publish_tf_, true);
    int seed = 1;
    pnh.param("seed", seed, 1);

    core::DepthNoiseModel noise;
    pnh.param("noise/enabled", noise.enabled, noise.enabled);
    pnh.param("noise/baseline", noise.baseline_m, noise.baseline_m);
    pnh.param("noise/disparity_sigma_px", noise.disparity_sigma_px, noise.disparity_sigma_px);
    pnh.param("noise/min_range", noise.min_range_m, noise.min_range_m);
    pnh.param("noise/max_range", noise.max_range_m, noise.max_range_m);
    pnh.param("noise/max_incidence_deg", noise.max_incidence_deg, noise.max_incidence_deg);
    pnh.param("noise/dropout_probability", noise.dropout_probability, noise.dropout_probability);
    pnh.param("noise/flying_pixel_probability", noise.flying_pixel_probability, noise.flying_pixel_probability);
    pnh.param("noise/edge_jump", noise.edge_jump_m, noise.edge_jump_m);

    pnh.param("segmentation/erode_px", degradation_.erode_px, 0);
    pnh.param("segmentation/dilate_px", degradation_.dilate_px, 0);
    pnh.param("segmentation/shift_u_px", degradation_.shift_u_px, 0);
    pnh.param("segmentation/shift_v_px", degradation_.shift_v_px, 0);
    pnh.param("segmentation/drop_probability", degradation_.drop_probability, 0.0);
    pnh.param("segmentation/false_positives", degradation_.false_positives, 0);
    const std::string seg_problem = degradation_.validate();
    if (!seg_problem.empty()) throw core::ConfigError("~segmentation", seg_problem);

    has_equipment_ = !core::equipmentObjects(scene).empty();
    pnh.param("equipment/masks", equipment_masks_, true);
    pnh.param("equipment/truth_stride", equipment_truth_stride_, 4);
    if (equipment_truth_stride_ < 1) throw core::ConfigError("~equipment/truth_stride", "must be >= 1");
    seed_ = static_cast<std::uint64_t>(seed);
    renderer_.reset(new core::SceneRenderer(scene, intrinsics_, noise, seed_));
  }

  void publishStaticTf()
  {
    if (!publish_tf_) return;
    // camera_link (x forward, y left, z up) -> optical frame (x right, y down, z forward), REP-103.
    geometry_msgs::TransformStamped t;
    t.header.stamp = ros::Time::now();
    t.header.frame_id = body_frame_;
    t.child_frame_id = camera_frame_;
    t.transform.rotation.x = -0.5;
    t.transform.rotation.y = 0.5;
    t.transform.rotation.z = -0.5;
    t.transform.rotation.w = 0.5;
    static_tf_.sendTransform(t);
  }

  void onTimer(const ros::TimerEvent&)
  {
    const ros::Time stamp = ros::Time::now();
    // The pose is a function of the frame count, not of wall time, so a run is reproducible.
    const double t = static_cast<double>(frame_index_) / rate_ * time_scale_;
    const Eigen::Isometry3d T_map_cam = renderer_->scene().camera_path.poseAt(t);
    const int w = intrinsics_.width;
    const int h = intrinsics_.height;
    const std::size_t n = static_cast<std::size_t>(w) * h;

    // Fresh messages every frame, filled in place and published as shared_ptr: zero copy in a manager.
    sensor_msgs::PointCloud2Ptr cloud = boost::make_shared<sensor_msgs::PointCloud2>();
    cloud->header.stamp = stamp;
    cloud->header.frame_id = camera_frame_;
    cloud->width = static_cast<uint32_t>(w);
    cloud->height = static_cast<uint32_t>(h);
    cloud->is_bigendian = false;
    cloud->is_dense = false;
    cloud->point_step = 16;
    cloud->row_step = cloud->point_step * cloud->width;
    const char* names[4] = {"x", "y", "z", "rgb"};
    for (int i = 0; i < 4; ++i)
    {
      sensor_msgs::PointField f;
      f.name = names[i];
      f.offset = static_cast<uint32_t>(4 * i);
      f.datatype = sensor_msgs::PointField::FLOAT32;
      f.count = 1;
      cloud->fields.push_back(f);
    }
    cloud->data.resize(n * cloud->point_step);

    sensor_msgs::ImagePtr image = boost::make_shared<sensor_msgs::Image>();
    image->header = cloud->header;
    image->width = cloud->width;
    image->height = cloud->height;
    image->encoding = sensor_msgs::image_encodings::RGB8;
    image->step = static_cast<uint32_t>(3 * w);
    image->data.resize(n * 3);

    InstanceSegmentationPtr seg = boost::make_shared<InstanceSegmentation>();
    seg->header = cloud->header;
    sensor_msgs::Image& labels = seg->labels;
    labels.header = cloud->header;
    labels.width = cloud->width;
    labels.height = cloud->height;
    labels.encoding = sensor_msgs::image_encodings::MONO16;
    labels.is_bigendian = false;
    labels.step = static_cast<uint32_t>(2 * w);
    labels.data.resize(n * 2);

    core::FrameBuffers buffers;
    buffers.points = reinterpret_cast<float*>(cloud->data.data());
    buffers.rgb = image->data.data();
    buffers.labels = reinterpret_cast<std::uint16_t*>(labels.data.data());
    renderer_->render(T_map_cam, frame_index_, buffers);

    // Before the enclosures' segmentation: takes the equipment ids out of the label image.
    if (has_equipment_) publishEquipment(T_map_cam, buffers.labels, cloud->header);
    const auto truth = renderer_->groundTruth(T_map_cam, buffers.labels);
    const std::vector<core::Detection2D> detections = core::makeSegmentation(
        buffers.labels, w, h, truth, degradation_, renderer_->scene().catalog, seed_, frame_index_);
    for (const auto& d : detections) seg->detections.push_back(toDetectionMsg(d));

    CuboidArrayPtr gt_cam = boost::make_shared<CuboidArray>();
    CuboidArrayPtr gt_map = boost::make_shared<CuboidArray>();
    gt_cam->header = cloud->header;
    gt_map->header.stamp = stamp;
    gt_map->header.frame_id = map_frame_;
    for (const auto& box : truth)
    {
      if (box.visible_pixels == 0) continue;  // ground truth of what the camera sees
      gt_cam->cuboids.push_back(toCuboidMsg(box, true));
      gt_map->cuboids.push_back(toCuboidMsg(box, false));
    }

    if (publish_tf_) publishTf(T_map_cam, stamp);
    info_pub_.publish(makeCameraInfo(cloud->header));
    cloud_pub_.publish(cloud);
    image_pub_.publish(image);
    seg_pub_.publish(seg);
    if (gt_marker_pub_.getNumSubscribers() > 0) gt_marker_pub_.publish(makeMarkers(*gt_map));
    gt_cam_pub_.publish(gt_cam);
    gt_map_pub_.publish(gt_map);
    ++frame_index_;
    NODELET_DEBUG_THROTTLE(5.0, "SimulatedCamera: frame %lu, %zu enclosures visible",
                           static_cast<unsigned long>(frame_index_), gt_cam->cuboids.size());
  }

  /// Equipment detections (label image of its own unless ~equipment/masks is false) and true distances.
  void publishEquipment(const Eigen::Isometry3d& T_map_cam, std::uint16_t* labels, const std_msgs::Header& header)
  {
    InstanceSegmentationPtr seg = boost::make_shared<InstanceSegmentation>();
    seg->header = header;
    std::uint16_t* equipment_labels = nullptr;
    if (equipment_masks_)
    {
      sensor_msgs::Image& image = seg->labels;
      image.header = header;
      image.width = static_cast<uint32_t>(intrinsics_.width);
      image.height = static_cast<uint32_t>(intrinsics_.height);
      image.encoding = sensor_msgs::image_encodings::MONO16;
      image.step = image.width * 2;
      image.data.resize(static_cast<std::size_t>(image.step) * image.height);
      equipment_labels = reinterpret_cast<std::uint16_t*>(image.data.data());
    }
    const auto truth = core::splitEquipment(*renderer_, T_map_cam, labels, equipment_labels, equipment_truth_stride_);
    ObjectDistanceArrayPtr gt = boost::make_shared<ObjectDistanceArray>();
    gt->header = header;
    for (const auto& t : truth)
    {
      seg->detections.push_back(toDetectionMsg(t.detection));
      ObjectDistance o;
      o.id = t.detection.id;
      o.class_name = t.detection.class_name;
      o.score = 1.0f;
      o.position.x = t.centroid.x();
      o.position.y = t.centroid.y();
      o.position.z = t.centroid.z();
      o.distance = static_cast<float>(t.distance);
      o.n_points = static_cast<uint32_t>(t.visible_pixels);
      o.method = "ground_truth";
      o.status = "ok";
      o.valid = t.distance > 0.0;
      gt->objects.push_back(o);
    }
    equipment_pub_.publish(seg);
    gt_distance_pub_.publish(gt);
  }

  sensor_msgs::CameraInfoPtr makeCameraInfo(const std_msgs::Header& header) const
  {
    sensor_msgs::CameraInfoPtr info = boost::make_shared<sensor_msgs::CameraInfo>();
    info->header = header;
    info->width = static_cast<uint32_t>(intrinsics_.width);
    info->height = static_cast<uint32_t>(intrinsics_.height);
    info->distortion_model = "plumb_bob";
    info->D.assign(5, 0.0);
    info->K = {intrinsics_.fx, 0.0, intrinsics_.cx, 0.0, intrinsics_.fy, intrinsics_.cy, 0.0, 0.0, 1.0};
    info->R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    info->P = {intrinsics_.fx, 0.0, intrinsics_.cx, 0.0, 0.0, intrinsics_.fy, intrinsics_.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
    return info;
  }

  void publishTf(const Eigen::Isometry3d& T_map_optical, const ros::Time& stamp)
  {
    // map -> base_link (on the floor under the camera, yaw only) -> camera_link (height, pitch, roll).
    Eigen::Isometry3d T_body_optical = Eigen::Isometry3d::Identity();
    T_body_optical.linear() = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5).toRotationMatrix();
    const Eigen::Isometry3d T_map_body = T_map_optical * T_body_optical.inverse();
    const Eigen::Vector3d forward = T_map_body.linear().col(0);
    const double yaw = std::atan2(forward.y(), forward.x());
    Eigen::Isometry3d T_map_base = Eigen::Isometry3d::Identity();
    T_map_base.translation() =
        Eigen::Vector3d(T_map_body.translation().x(), T_map_body.translation().y(), renderer_->scene().floor_height);
    T_map_base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();

    geometry_msgs::TransformStamped base = tf2::eigenToTransform(T_map_base);
    base.header.stamp = stamp;
    base.header.frame_id = map_frame_;
    base.child_frame_id = base_frame_;
    geometry_msgs::TransformStamped body = tf2::eigenToTransform(T_map_base.inverse() * T_map_body);
    body.header.stamp = stamp;
    body.header.frame_id = base_frame_;
    body.child_frame_id = body_frame_;
    tf_.sendTransform({base, body});
  }

  visualization_msgs::MarkerArrayPtr makeMarkers(const CuboidArray& gt) const
  {
    visualization_msgs::MarkerArrayPtr markers = boost::make_shared<visualization_msgs::MarkerArray>();
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    markers->markers.push_back(clear);
    for (const Cuboid& c : gt.cuboids)
    {
      visualization_msgs::Marker m;
      m.header = gt.header;
      m.ns = "ground_truth";
      m.id = c.id;
      m.type = visualization_msgs::Marker::CUBE;
      m.pose = c.pose.pose;
      m.scale = c.dimensions;
      m.color.r = 0.1f;
      m.color.g = 0.9f;
      m.color.b = 0.2f;
      m.color.a = 0.35f;
      markers->markers.push_back(m);
      m.ns = "ground_truth_labels";
      m.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
      m.text = c.class_name + " " + std::to_string(c.id);
      m.pose.position.z += c.dimensions.z / 2.0 + 0.15;
      m.scale.x = m.scale.y = 0.0;
      m.scale.z = 0.12;
      m.color.r = m.color.g = m.color.b = m.color.a = 1.0f;
      markers->markers.push_back(m);
    }
    return markers;
  }

  std::string scene_file_;
  core::CameraIntrinsics intrinsics_;
  core::SegmentationDegradation degradation_;
  std::unique_ptr<core::SceneRenderer> renderer_;
  std::uint64_t seed_ = 1;
  std::uint64_t frame_index_ = 0;
  double rate_ = 30.0;
  double time_scale_ = 1.0;
  bool publish_tf_ = true;
  bool has_equipment_ = false;
  bool equipment_masks_ = true;
  int equipment_truth_stride_ = 4;
  std::string camera_frame_, body_frame_, base_frame_, map_frame_;

  ros::Publisher cloud_pub_, image_pub_, info_pub_, seg_pub_, gt_cam_pub_, gt_map_pub_, gt_marker_pub_;
  ros::Publisher equipment_pub_, gt_distance_pub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::Timer timer_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::SimulatedCameraNodelet, nodelet::Nodelet)
