<!-- The demo: the simulated substation through the whole chain, all nodelets in one manager.
     roslaunch substation_perception demo.launch [scene:=cabinet_row|equipment_yard] [rviz:=false]
       [segmentation:=truth|depth|onnx model:=FILE.onnx class_names_file:=FILE] -->
<launch>
  <arg name="scene" default="substation_bay"/>
  <arg name="rate" default="30.0"/>
  <arg name="rviz" default="true"/>
  <arg name="rviz_config" default="$(find substation_perception)/rviz/demo.rviz"/>
  <arg name="monitor" default="false" doc="print what the chain saw (headless demo)"/>
  <arg name="monitor_duration" default="20"/>
  <arg name="manager" default="perception_manager"/>
  <!-- nodelet hands a callback to an idle worker thread, else to the one with the fewest waiting: with one thread a
       core (nodelet's default) on 2 cores a stage's 0.5 ms frame waits behind the camera's 13 ms render and is
       superseded (doc/reliability.md, "Latency and overload"). -->
  <arg name="num_worker_threads" default="4" doc="the manager's worker threads (0: nodelet's default, one a core)"/>
  <arg name="malloc_mmap_threshold" default="1048576"
       doc="bytes: the manager's buffers this large (clouds, images) get memory of their own from the system, handed back when freed (glibc's MALLOC_MMAP_THRESHOLD_; 0: glibc's default, whose threshold rises to the clouds' size: doc/reliability.md, Soak)"/>
  <arg name="respawn" default="false"
       doc="start a stage's loader, or the manager, again when it exits (a bond broken on a starved machine; doc/reliability.md)"/>
  <arg name="respawn_delay" default="5"/>
  <arg name="box_depth" default="true" doc="also run BoxDepth on the scene's equipment"/>
  <arg name="map_directory" default="" doc="where the map is saved (autosave) and loaded at start; empty: not saved"/>
  <arg name="autosave_period" default="30.0"/>
  <arg name="latency_probe" default="true" doc="the chain's latency from the cloud's arrival on /diagnostics"/>
  <arg name="segmentation" default="truth"
       doc="where the chain's masks come from: truth (the simulator's), depth (DepthSegmenter), onnx (InstanceSegmenter)"/>
  <arg name="model" default="" doc="segmentation:=onnx: the ONNX model"/>
  <arg name="class_names_file" default="" doc="segmentation:=onnx: its class names (one a line, or data.yaml)"/>
  <arg if="$(eval segmentation == 'truth')" name="masks" value="/camera/segmentation"/>
  <arg if="$(eval segmentation == 'depth')" name="masks" value="/perception/depth_segmentation"/>
  <arg if="$(eval segmentation == 'onnx')" name="masks" value="/perception/network_segmentation"/>

  <include file="$(find substation_perception)/launch/simulated_camera.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="num_worker_threads" value="$(arg num_worker_threads)"/>
    <arg name="malloc_mmap_threshold" value="$(arg malloc_mmap_threshold)"/>
  </include>

  <!-- The chain's masks from a front end of the suite instead of the simulator's ground truth. -->
  <include if="$(eval segmentation == 'depth')" file="$(find substation_perception)/launch/depth_segmenter.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="up_frame" value="map"/>
  </include>
  <include if="$(eval segmentation == 'onnx')" file="$(find substation_perception)/launch/instance_segmenter.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="class_names_file" value="$(arg class_names_file)"/>
    <arg name="image" value="/camera/color/image_raw"/>
    <arg name="segmentation" value="network_segmentation"/>
  </include>

  <include file="$(find substation_perception)/launch/cuboid_fitting.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="segmentation" value="$(arg masks)"/>
    <arg name="upright" value="true"/>
    <arg name="up_frame" value="map"/>
  </include>

  <!-- Distances of the scene's equipment (scene:=equipment_yard shows all six classes). -->
  <include if="$(arg box_depth)" file="$(find substation_perception)/launch/box_depth.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
  </include>

  <!-- camera -> chain -> map: the lasting OctoMap and enclosure registry (rviz/substation_map.rviz shows it) -->
  <include file="$(find substation_perception)/launch/enclosure_map.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="inspection_id" value="1"/>
    <arg name="map_directory" value="$(arg map_directory)"/>
    <arg name="autosave_period" value="$(arg autosave_period)"/>
  </include>

  <!-- Latency from the cloud's arrival in the manager to the cuboids and distances of the same stamp (p50, p99). -->
  <node if="$(arg latency_probe)" pkg="nodelet" type="nodelet" name="latency_probe" ns="perception"
        args="load substation_perception/LatencyProbe /$(arg manager)" respawn="$(arg respawn)"
        respawn_delay="$(arg respawn_delay)">
    <remap from="points" to="/camera/points"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>

  <node if="$(arg monitor)" pkg="substation_perception" type="demo_monitor" name="demo_monitor" output="screen"
        required="true">
    <param name="duration" value="$(arg monitor_duration)"/>
    <!-- the accuracy against the ground truth only where the chain's masks are the simulator's -->
    <param name="masks_from_ground_truth" value="$(eval segmentation == 'truth')"/>
  </node>
</launch>
