<!-- BoxDepth: the distance of every detected object (transformers, breakers, disconnectors...) from the
     organized cloud, text markers and proximity alerts (doc/box_depth.md). Attach to your camera driver's
     manager with manager:=<its name> start_manager:=false so the cloud is shared, not copied.
     Outputs (namespace `ns`): distances, distance_markers, proximity_alerts. -->
<launch>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="ns" default="perception"/>
  <arg name="points" default="/camera/points" doc="organized PointCloud2 (x y z FLOAT32)"/>
  <arg name="detections" default="/camera/detections" doc="substation_perception/InstanceSegmentation (boxes, optional masks)"/>
  <arg name="depth_input" default="false" doc="read a depth image + camera_info instead of points"/>
  <arg name="depth" default="/camera/aligned_depth_to_color/image_raw" doc="depth_input: 16UC1 (mm) or 32FC1 (m)"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="depth_input: the depth image's camera_info"/>
  <arg name="method" default="robust" doc="robust | paper"/>
  <arg name="downsample" default="1"/>
  <arg name="use_masks" default="true"/>
  <arg name="alerts_file" default="$(find substation_perception)/config/proximity_alerts.yaml"
       doc="per-class clearances (~alerts/CLASS/clearance) and ~alert_hysteresis"/>
  <arg name="queue_size" default="10"/>
  <arg name="approximate_sync" default="false"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"/>

  <group ns="$(arg ns)">
    <remap from="points" to="$(arg points)"/>
    <remap from="detections" to="$(arg detections)"/>
    <remap from="depth" to="$(arg depth)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
    <node pkg="nodelet" type="nodelet" name="box_depth" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/BoxDepth /$(arg manager)">
      <rosparam command="load" file="$(arg alerts_file)"/>
      <param name="method" value="$(arg method)"/>
      <param name="downsample" value="$(arg downsample)"/>
      <param name="use_masks" value="$(arg use_masks)"/>
      <param name="queue_size" value="$(arg queue_size)"/>
      <param name="approximate_sync" value="$(arg approximate_sync)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
    </node>
  </group>
</launch>
