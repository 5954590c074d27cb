<!-- Latency of the cuboid chain on the simulated bay at 30 Hz, from the cloud's publication (LatencyProbe, in the
     camera's manager) to the CuboidArray: all nodelets in one manager (zero copy), or (standalone:=true) every stage
     of the chain in a process of its own, so the cloud is serialised to each. With everything:=true (the default)
     the map and BoxDepth run beside the chain, in the manager or in processes of their own likewise. Run by
     bench/chain_latency, which prints the figures. -->
<launch>
  <arg name="standalone" default="false"/>
  <arg name="duration" default="20"/>
  <arg name="rate" default="30.0" doc="the camera's frame rate"/>
  <arg name="manager_prefix" default="" doc="launch-prefix of the manager (camera, probe; e.g. taskset -c 0)"/>
  <arg name="chain_prefix" default="" doc="launch-prefix of the chain's processes when standalone (bench/overload)"/>
  <arg name="catalog_file" default="$(find substation_perception)/config/catalog.yaml"/>
  <arg name="everything" default="true" doc="also the EnclosureMap and BoxDepth, as the demo runs them"/>
  <arg name="num_worker_threads" default="0" doc="the manager's worker threads (0: nodelet's default, one a core; the demo's 4)"/>
  <arg name="mode" value="standalone" if="$(arg standalone)"/>
  <arg name="mode" value="load" unless="$(arg standalone)"/>
  <arg name="manager" value="" if="$(arg standalone)"/>
  <arg name="manager" value="/perception_manager" unless="$(arg standalone)"/>

  <node pkg="nodelet" type="nodelet" name="perception_manager" args="manager" output="screen"
        launch-prefix="$(arg manager_prefix)">
    <param if="$(eval int(num_worker_threads) > 0)" name="num_worker_threads" value="$(arg num_worker_threads)"/>
  </node>
  <group ns="camera">
    <node pkg="nodelet" type="nodelet" name="simulated_camera"
          args="load substation_perception/SimulatedCamera /perception_manager">
      <param name="scene_file" value="$(find substation_perception)/config/scenes/substation_bay.yaml"/>
      <param name="rate" value="$(arg rate)"/>
    </node>
  </group>
  <group ns="perception">
    <remap from="points" to="/camera/points"/>
    <remap from="segmentation" to="/camera/segmentation"/>
    <node pkg="nodelet" type="nodelet" name="mask_crop" launch-prefix="$(arg chain_prefix)" args="$(arg mode) substation_perception/MaskCrop $(arg manager)">
      <param name="catalog_file" value="$(arg catalog_file)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="plane_segmentation" launch-prefix="$(arg chain_prefix)"
          args="$(arg mode) substation_perception/PlaneSegmentation $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="axis_search" launch-prefix="$(arg chain_prefix)" args="$(arg mode) substation_perception/AxisSearch $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="cuboid_pose" launch-prefix="$(arg chain_prefix)" args="$(arg mode) substation_perception/CuboidPose $(arg manager)">
      <param name="catalog_file" value="$(arg catalog_file)"/>
    </node>
    <node if="$(arg everything)" pkg="nodelet" type="nodelet" name="enclosure_map" launch-prefix="$(arg chain_prefix)"
          args="$(arg mode) substation_perception/EnclosureMap $(arg manager)"/>
    <node if="$(arg everything)" pkg="nodelet" type="nodelet" name="box_depth" launch-prefix="$(arg chain_prefix)"
          args="$(arg mode) substation_perception/BoxDepth $(arg manager)">
      <remap from="detections" to="/camera/detections"/>
      <rosparam command="load" file="$(find substation_perception)/config/proximity_alerts.yaml"/>
    </node>
  </group>
  <!-- Beside the camera in both modes: it sees each cloud as it is published. -->
  <node pkg="nodelet" type="nodelet" name="latency_probe" ns="perception"
        args="load substation_perception/LatencyProbe /perception_manager">
    <remap from="points" to="/camera/points"/>
  </node>
  <node pkg="substation_perception" type="demo_monitor" name="monitor" output="screen" required="true"
        launch-prefix="$(arg manager_prefix)">
    <param name="duration" value="$(arg duration)"/>
  </node>
</launch>
