<!-- DepthSegmenter: instance masks of the box-like objects in view from the organized cloud alone (no network,
     no training), named by catalog class; publishes the same InstanceSegmentation the chain, the map and BoxDepth
     read. Attach to the camera driver's manager (manager:=<its name> start_manager:=false) for zero copy.
     roslaunch substation_perception depth_segmenter.launch points:=/camera/depth_registered/points up_frame:=base_link -->
<launch>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="ns" default="perception"/>
  <arg name="points" default="/camera/points" doc="organized PointCloud2 (x y z FLOAT32)"/>
  <arg name="segmentation" default="depth_segmentation" doc="output topic (InstanceSegmentation), in ns"/>
  <arg name="depth_input" default="false" doc="read a depth image + camera_info instead of points"/>
  <arg name="depth" default="/camera/aligned_depth_to_color/image_raw" doc="depth_input: 16UC1 (mm) or 32FC1 (m)"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="depth_input: the depth image's camera_info"/>
  <arg name="catalog_file" default="$(find substation_perception)/config/catalog.yaml"/>
  <arg name="up_frame" default="" doc="a frame whose +z is up (map, odom, base_link): tells the floor from box tops"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"/>

  <group ns="$(arg ns)">
    <node pkg="nodelet" type="nodelet" name="depth_segmenter" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/DepthSegmenter /$(arg manager)">
      <remap from="points" to="$(arg points)"/>
      <remap from="depth" to="$(arg depth)"/>
      <remap from="camera_info" to="$(arg camera_info)"/>
      <remap from="segmentation" to="$(arg segmentation)"/>
      <remap from="segmentation_image" to="$(arg segmentation)_image"/>
      <param name="catalog_file" value="$(arg catalog_file)"/>
      <param name="up_frame" value="$(arg up_frame)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
    </node>
  </group>
</launch>
