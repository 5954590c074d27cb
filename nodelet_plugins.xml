<library path="lib/libsubstation_perception_nodelets">
  <class name="substation_perception/SimulatedCamera" type="substation_perception::SimulatedCameraNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Ray-casts a simulated substation scene: organized cloud, colour, camera_info, segmentation, ground truth, tf.</description>
  </class>
  <class name="substation_perception/MaskCrop" type="substation_perception::MaskCropNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points + segmentation -> segments: organized indices per instance after erosion and depth gating.</description>
  </class>
  <class name="substation_perception/PlaneSegmentation" type="substation_perception::PlaneSegmentationNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points + segments -> faces: up to three near-orthogonal RANSAC planes per segment.</description>
  </class>
  <class name="substation_perception/AxisSearch" type="substation_perception::AxisSearchNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points + faces -> rectangles: minimum-area rectangle, axes, 5 key points per face.</description>
  </class>
  <class name="substation_perception/CuboidPose" type="substation_perception::CuboidPoseNodelet"
         base_class_type="nodelet::Nodelet">
    <description>rectangles + catalog -> cuboids: visible face, 6-DoF pose with covariance, markers, tf.</description>
  </class>
  <class name="substation_perception/FitCuboidsServer" type="substation_perception::FitCuboidsServerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The whole cuboid chain as the FitCuboids service.</description>
  </class>
  <class name="substation_perception/BoxDepth" type="substation_perception::BoxDepthNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points + detections -> per-object distance (robust or the paper's method), text markers, proximity alerts.</description>
  </class>
  <class name="substation_perception/EnclosureMap" type="substation_perception::EnclosureMapNodelet"
         base_class_type="nodelet::Nodelet">
    <description>cuboids (+ points) + tf -> OctoMap and lasting enclosure registry in map, markers, tf, inspection path, save/load.</description>
  </class>
  <class name="substation_perception/DepthSegmenter" type="substation_perception::DepthSegmenterNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points -> segmentation: box-like objects from depth alone (no network), named by catalog class.</description>
  </class>
  <class name="substation_perception/InstanceSegmenter" type="substation_perception::InstanceSegmenterNodelet"
         base_class_type="nodelet::Nodelet">
    <description>image -> segmentation: an ONNX instance-segmentation or detection network (YOLOv8/v5, YOLOX layouts) run with OpenCV DNN.</description>
  </class>
  <class name="substation_perception/LatencyProbe" type="substation_perception::LatencyProbeNodelet"
         base_class_type="nodelet::Nodelet">
    <description>points + cuboids / distances -> /diagnostics: latency from the cloud's arrival to its results (p50, p99), clouds with no result.</description>
  </class>
</library>
