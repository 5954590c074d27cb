<!-- The EnclosureMap nodelet: cuboids (+ points) + tf -> OctoMap and enclosure registry in `map_frame`.
     Attach to the chain's manager (manager:=<name> start_manager:=false) so the cloud is shared, not copied.
     Outputs (namespace `ns`): occupied_cells_vis_array, octomap_point_cloud_centers, enclosures, enclosure_markers,
     inspection_path, inspection_path_marker, tf enclosure_<id>; services enclosure_map/{save_map, load_map, reset,
     clear_bbx, list_enclosures, get_inspection_path}. See doc/enclosure_map.md. -->
<launch>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="ns" default="perception"/>
  <arg name="cuboids" default="/perception/cuboids" doc="substation_perception/CuboidArray (camera frame)"/>
  <arg name="points" default="/camera/points" doc="organized PointCloud2 for the octree"/>
  <arg name="depth_input" default="false" doc="build the octree from a depth image + camera_info instead"/>
  <arg name="depth" default="/camera/aligned_depth_to_color/image_raw" doc="depth_input: 16UC1 (mm) or 32FC1 (m)"/>
  <arg name="camera_info" default="/camera/color/camera_info" doc="depth_input: the depth image's camera_info"/>
  <arg name="map_frame" default="map"/>
  <arg name="resolution" default="0.05"/>
  <arg name="max_range" default="5.0"/>
  <arg name="insert_cloud" default="true"/>
  <arg name="map_directory" default="" doc="where maps are saved and loaded; empty: nothing is saved"/>
  <arg name="map_name" default="map"/>
  <arg name="autosave_period" default="30.0"/>
  <arg name="confirm_sightings" default="5"/>
  <arg name="inspection_id" default="0" doc="enclosure whose inspection path is published (0: none)"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"/>

  <group ns="$(arg ns)">
    <node pkg="nodelet" type="nodelet" name="enclosure_map" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" output="screen"
          args="load substation_perception/EnclosureMap /$(arg manager)">
      <remap from="cuboids" to="$(arg cuboids)"/>
      <remap from="points" to="$(arg points)"/>
      <remap from="depth" to="$(arg depth)"/>
      <remap from="camera_info" to="$(arg camera_info)"/>
      <param name="depth_input" value="$(arg depth_input)"/>
      <param name="map_frame" value="$(arg map_frame)"/>
      <param name="resolution" value="$(arg resolution)"/>
      <param name="sensor_model/max_range" value="$(arg max_range)"/>
      <param name="insert_cloud" value="$(arg insert_cloud)"/>
      <param name="map_directory" value="$(arg map_directory)"/>
      <param name="map_name" value="$(arg map_name)"/>
      <param name="autosave_period" value="$(arg autosave_period)"/>
      <param name="confirm_sightings" value="$(arg confirm_sightings)"/>
      <param name="inspection_id" value="$(arg inspection_id)"/>
    </node>
  </group>
</launch>
