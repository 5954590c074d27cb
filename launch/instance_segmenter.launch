<!-- InstanceSegmenter: an ONNX instance-segmentation (or detection) network run with OpenCV DNN on the colour image:
     segmentation = MONO16 labels in the image's grid + one Detection per instance (doc/instance_segmenter.md).
     Attach to the camera driver's manager with manager:=<its name> start_manager:=false so the image is shared.
     Output (namespace `ns`): segmentation. -->
<launch>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="ns" default="perception"/>
  <arg name="image" default="/camera/color/image_raw" doc="sensor_msgs/Image, rgb8, bgr8 or mono8"/>
  <arg name="segmentation" default="segmentation" doc="output topic (InstanceSegmentation), in ns"/>
  <arg name="model" default="" doc="required: the .onnx file (YOLOv5-seg/det, YOLOX; YOLOv8/YOLO11 need OpenCV >= 4.7)"/>
  <arg name="class_names_file" default="" doc="one name a line, or a YOLO data.yaml (empty: class_K)"/>
  <arg name="layout" default="auto" doc="auto | yolov8_seg | yolov8_det | yolov5_seg | yolov5_det | yolox"/>
  <arg name="input_width" default="640"/>
  <arg name="input_height" default="640"/>
  <arg name="score_threshold" default="0.25"/>
  <arg name="nms_threshold" default="0.45"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"/>

  <group ns="$(arg ns)">
    <remap from="image" to="$(arg image)"/>
    <remap from="segmentation" to="$(arg segmentation)"/>
    <remap from="segmentation_image" to="$(arg segmentation)_image"/>
    <node pkg="nodelet" type="nodelet" name="instance_segmenter" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/InstanceSegmenter /$(arg manager)">
      <param name="model" value="$(arg model)"/>
      <param name="class_names_file" value="$(arg class_names_file)"/>
      <param name="layout" value="$(arg layout)"/>
      <param name="input_width" value="$(arg input_width)"/>
      <param name="input_height" value="$(arg input_height)"/>
      <param name="score_threshold" value="$(arg score_threshold)"/>
      <param name="nms_threshold" value="$(arg nms_threshold)"/>
    </node>
  </group>
</launch>
