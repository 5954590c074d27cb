<!-- The cuboid-fitting chain as four nodelets (MaskCrop -> PlaneSegmentation -> AxisSearch -> CuboidPose)
     plus the FitCuboids service, all in one manager. Attach to your camera driver's manager with
     manager:=<its name> start_manager:=false so the cloud is shared, not copied.
     Outputs (namespace `ns`): segments, faces, rectangles, cuboids, cuboid_markers, tf cuboid_<id>,
     service fit_cuboids. -->
<launch>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="ns" default="perception"/>
  <arg name="points" default="/camera/points" doc="organized PointCloud2 (x y z FLOAT32)"/>
  <arg name="segmentation" default="/camera/segmentation" doc="substation_perception/InstanceSegmentation"/>
  <arg name="depth_input" default="false" doc="read a depth image + camera_info instead of points"/>
  <arg name="depth" default="/camera/aligned_depth_to_color/image_raw" doc="depth_input: 16UC1 (mm) or 32FC1 (m)"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="depth_input: the depth image's camera_info"/>
  <arg name="catalog_file" default="$(find substation_perception)/config/catalog.yaml"/>
  <arg name="queue_size" default="10"/>
  <arg name="approximate_sync" default="false" doc="true when cloud and segmentation stamps differ slightly"/>
  <arg name="publish_tf" default="true"/>
  <arg name="upright" default="false"
       doc="the enclosures stand upright (catalog z = height along up): faces matched and poses levelled with up"/>
  <arg name="up_frame" default="" doc="upright: a level frame (map, odom, base_footprint) whose +z is up; empty: the camera held level"/>
  <arg name="service" default="true" doc="also offer the whole chain as the fit_cuboids service"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"/>

  <group ns="$(arg ns)">
    <remap from="points" to="$(arg points)"/>
    <remap from="segmentation" to="$(arg segmentation)"/>
    <remap from="depth" to="$(arg depth)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>

    <node pkg="nodelet" type="nodelet" name="mask_crop" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/MaskCrop /$(arg manager)">
      <param name="catalog_file" value="$(arg catalog_file)"/>
      <param name="queue_size" value="$(arg queue_size)"/>
      <param name="approximate_sync" value="$(arg approximate_sync)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="plane_segmentation" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/PlaneSegmentation /$(arg manager)">
      <param name="upright" value="$(arg upright)"/>
      <param name="up_frame" value="$(arg up_frame)"/>
      <param name="queue_size" value="$(arg queue_size)"/>
      <param name="approximate_sync" value="$(arg approximate_sync)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="axis_search" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/AxisSearch /$(arg manager)">
      <param name="queue_size" value="$(arg queue_size)"/>
      <param name="approximate_sync" value="$(arg approximate_sync)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="cuboid_pose" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/CuboidPose /$(arg manager)">
      <param name="catalog_file" value="$(arg catalog_file)"/>
      <param name="publish_tf" value="$(arg publish_tf)"/>
      <param name="upright" value="$(arg upright)"/>
      <param name="up_frame" value="$(arg up_frame)"/>
      <param name="queue_size" value="$(arg queue_size)"/>
    </node>
    <node if="$(arg service)" pkg="nodelet" type="nodelet" name="fit_cuboids_server" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"
          output="screen" args="load substation_perception/FitCuboidsServer /$(arg manager)">
      <param name="catalog_file" value="$(arg catalog_file)"/>
      <param name="upright" value="$(arg upright)"/>
      <param name="up_frame" value="$(arg up_frame)"/>
    </node>
  </group>
</launch>
