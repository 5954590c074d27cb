<!-- The simulated substation RGB-D camera as a nodelet, in a manager of your choice.
     Topics (in namespace `camera`): points, color/image_raw, color/camera_info, segmentation,
     ground_truth/cuboids (camera frame), ground_truth/cuboids_map, ground_truth/markers. -->
<launch>
  <arg name="manager" default="perception_manager" doc="nodelet manager to load into"/>
  <arg name="start_manager" default="true" doc="start the manager here (false: attach to a running one)"/>
  <arg name="respawn" default="false" doc="start a loader (or this manager) again when it exits: a bond broken on a starved machine, a crash"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="scene" default="substation_bay" doc="a scene in config/scenes/ (single_box, cabinet_row, substation_bay)"/>
  <arg name="scene_file" default="$(find substation_perception)/config/scenes/$(arg scene).yaml"/>
  <arg name="rate" default="30.0"/>
  <arg name="seed" default="1"/>
  <arg name="camera_info_file" default="" doc="camera_info YAML; empty = D435i-like 640x480 defaults"/>
  <arg name="erode_px" default="0"/>
  <arg name="shift_u_px" default="0"/>
  <arg name="drop_probability" default="0.0"/>
  <arg name="false_positives" default="0"/>
  <arg name="num_worker_threads" default="0" doc="the manager's worker threads (0: nodelet's default, one a core)"/>
  <arg name="malloc_mmap_threshold" default="0"
       doc="bytes: the manager's buffers this large get memory of their own from the system (glibc's MALLOC_MMAP_THRESHOLD_; 0: glibc's default; doc/reliability.md, Soak)"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
        output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param if="$(eval int(num_worker_threads) > 0)" name="num_worker_threads" value="$(arg num_worker_threads)"/>
    <env if="$(eval int(malloc_mmap_threshold) > 0)" name="MALLOC_MMAP_THRESHOLD_" value="$(arg malloc_mmap_threshold)"/>
  </node>

  <group ns="camera">
    <node pkg="nodelet" type="nodelet" name="simulated_camera"
          args="load substation_perception/SimulatedCamera /$(arg manager)" output="screen" respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="scene_file" value="$(arg scene_file)"/>
      <param name="rate" value="$(arg rate)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="camera_info_file" value="$(arg camera_info_file)"/>
      <param name="segmentation/erode_px" value="$(arg erode_px)"/>
      <param name="segmentation/shift_u_px" value="$(arg shift_u_px)"/>
      <param name="segmentation/drop_probability" value="$(arg drop_probability)"/>
      <param name="segmentation/false_positives" value="$(arg false_positives)"/>
    </node>
  </group>
</launch>
