// SimulatedCamera: renders the simulated substation scene and publishes it like an RGB-D camera driver.
// Thin glue around core::SceneRenderer; see doc/simulated_camera.md.
//
// Threading: one ros::Timer on the nodelet's single-threaded queue does all the work, so no locking.
#include "substation_perception/common/config_error.h"
#include "substation_perception/io/camera_info_file.h"
#include "substation_perception/ros/common/conversions.h"
#include "substation_perception/ros/common/stage_health.h"
#include "substation_perception/ros/sim/sim_messages.h"
#include "substation_perception/ros/sim/sim_params.h"
#include "substation_perception/sim/equipment.h"
#include "substation_perception/sim/renderer.h"
#include "substation_perception/sim/segmentation.h"

#include <substation_perception/CuboidArray.h>
#include <substation_perception/InstanceSegmentation.h>
#include <substation_perception/ObjectDistanceArray.h>

#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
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
    // As realsense2_camera's aligned depth: 16UC1 millimetres (0 = no return) in the colour image's grid, the
    // cloud's depths (made only while subscribed).
    depth_pub_ = nh.advertise<sensor_msgs::Image>("aligned_depth_to_color/image_raw", 2);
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
    // Before the timer that counts in it.
    health_.reset(new StageHealth(getName(), "SimulatedCamera", readHealthThresholds(getPrivateNodeHandle())));
    health_reporter_.start(nh, getPrivateNodeHandle(), health_.get());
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

    const core::DepthNoiseModel noise = readDepthNoiseModel(pnh);
    degradation_ = readSegmentationDegradation(pnh);

    has_equipment_ = !core::equipmentObjects(scene).empty();
    pnh.param("equipment/masks", equipment_masks_, true);
    pnh.param("equipment/truth_stride", equipment_truth_stride_, 4);
    if (equipment_truth_stride_ < 1) throw core::ConfigError("~equipment/truth_stride", "must be >= 1");
    seed_ = static_cast<std::uint64_t>(seed);
    renderer_.reset(new core::SceneRenderer(scene, intrinsics_, noise, seed_));
  }

  void publishStaticTf()
  {
    if (publish_tf_) static_tf_.sendTransform(makeOpticalTransform(body_frame_, camera_frame_, ros::Time::now()));
  }

  void onTimer(const ros::TimerEvent&)
  {
    const ros::Time stamp = ros::Time::now();
    const HealthFrame health(health_.get(), stamp);  // a tick in, a frame out: the render's time
    // The pose is a function of the frame count, not of wall time, so a run is reproducible.
    const double t = static_cast<double>(frame_index_) / rate_ * time_scale_;
    const Eigen::Isometry3d T_map_cam = renderer_->scene().camera_path.poseAt(t);
    const int w = intrinsics_.width;
    const int h = intrinsics_.height;

    // Fresh messages every frame, filled in place and published as shared_ptr: zero copy in a manager.
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = camera_frame_;
    sensor_msgs::PointCloud2Ptr cloud = makeOrganizedCloud(header, w, h);
    sensor_msgs::ImagePtr image = makeRgbImage(header, w, h);
    InstanceSegmentationPtr seg = boost::make_shared<InstanceSegmentation>();
    seg->header = header;
    sensor_msgs::Image& labels = seg->labels;
    initLabelImage(header, w, h, &labels);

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

    if (publish_tf_)
      tf_.sendTransform(
          makeBodyTransforms(T_map_cam, renderer_->scene().floor_height, stamp, map_frame_, base_frame_, body_frame_));
    info_pub_.publish(makeCameraInfo(intrinsics_, cloud->header));
    if (depth_pub_.getNumSubscribers() > 0) depth_pub_.publish(makeDepthImage(*cloud));
    cloud_pub_.publish(cloud);
    image_pub_.publish(image);
    seg_pub_.publish(seg);
    if (gt_marker_pub_.getNumSubscribers() > 0) gt_marker_pub_.publish(makeGroundTruthMarkers(*gt_map));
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
      initLabelImage(header, intrinsics_.width, intrinsics_.height, &seg->labels);
      equipment_labels = reinterpret_cast<std::uint16_t*>(seg->labels.data.data());
    }
    const auto truth = core::splitEquipment(*renderer_, T_map_cam, labels, equipment_labels, equipment_truth_stride_);
    ObjectDistanceArrayPtr gt = boost::make_shared<ObjectDistanceArray>();
    gt->header = header;
    for (const auto& t : truth)
    {
      seg->detections.push_back(toDetectionMsg(t.detection));
      gt->objects.push_back(toGroundTruthDistanceMsg(t));
    }
    equipment_pub_.publish(seg);
    gt_distance_pub_.publish(gt);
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

  ros::Publisher cloud_pub_, image_pub_, info_pub_, depth_pub_, seg_pub_, gt_cam_pub_, gt_map_pub_, gt_marker_pub_;
  ros::Publisher equipment_pub_, gt_distance_pub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::Timer timer_;
  std::unique_ptr<StageHealth> health_;
  HealthReporter health_reporter_;
};

}  // namespace substation_perception

PLUGINLIB_EXPORT_CLASS(substation_perception::SimulatedCameraNodelet, nodelet::Nodelet)
