<!-- The suite on a robot's camera driver: the chain, BoxDepth and the map, fed the driver's conventional topics.
     roslaunch substation_perception robot.launch camera:=realsense manager:=camera/realsense2_camera_manager
     camera:=
       realsense         realsense2_camera with align_depth: aligned_depth_to_color/image_raw (16UC1) + color/camera_info
       realsense_points  realsense2_camera's ordered cloud (pointcloud.enable, ordered_pc: true): depth/color/points
       openni            openni2_launch / rgbd_launch: depth_registered/image_raw + depth_registered/camera_info
       openni_points     their registered cloud: depth_registered/points
       cloud             any organized cloud: points:=TOPIC
     manager:= the driver's nodelet manager (realsense2_camera: camera/realsense2_camera_manager; openni2_launch:
       camera/camera_nodelet_manager) with start_manager:=false: the frames are handed over as pointers, not copied.
     segmentation:= depth (the DepthSegmenter: no network, no training), onnx (InstanceSegmenter, model:=FILE.onnx),
       or topic (your own InstanceSegmentation: segmentation_topic:=TOPIC). The masks must be in the grid of the
       depth image or cloud: use aligned / registered depth.
     The map needs tf from map_frame to the camera's frame (doc/depth_images.md). -->
<launch>
  <arg name="camera" default="realsense" doc="realsense | realsense_points | openni | openni_points | cloud"/>
  <arg name="camera_ns" default="/camera" doc="the driver's namespace"/>
  <arg name="manager" default="perception_manager"/>
  <arg name="start_manager" default="true" doc="false: load into the driver's running manager (zero copy)"/>
  <arg name="respawn" default="true"
       doc="start a stage's loader, or the manager started here, again when it exits (a bond broken on a starved machine, a crash)"/>
  <arg name="respawn_delay" default="5" doc="seconds before a respawn: a manager refuses the reload until the old bond times out (4 s)"/>
  <arg name="num_worker_threads" default="0"
       doc="the manager's worker threads when it starts here (0: one a core; on 2 cores 4 is better: doc/reliability.md)"/>
  <arg name="malloc_mmap_threshold" default="0"
       doc="bytes, when the manager starts here: buffers this large get memory of their own from the system (glibc's MALLOC_MMAP_THRESHOLD_; 0: glibc's default; 1048576 holds the RSS flat: doc/reliability.md, Soak)"/>
  <arg name="points" default="$(arg camera_ns)/points" doc="camera:=cloud: the organized cloud"/>
  <arg name="segmentation" default="depth" doc="depth | onnx | topic"/>
  <arg name="segmentation_topic" default="$(arg camera_ns)/segmentation" doc="segmentation:=topic: its topic"/>
  <arg name="model" default="" doc="segmentation:=onnx: the ONNX model"/>
  <arg name="class_names_file" default="" doc="segmentation:=onnx: its class names"/>
  <arg name="catalog_file" default="$(find substation_perception)/config/catalog.yaml"/>
  <arg name="up_frame" default="" doc="a frame whose +z is up (base_link, odom, map): helps the DepthSegmenter and upright"/>
  <arg name="upright" default="false"
       doc="true for enclosures that stand upright (cabinets, switchgear) with up_frame set: far and near-cubic boxes"/>
  <arg name="approximate_sync" default="false" doc="true when the masks' and the depth's stamps differ slightly"/>
  <arg name="box_depth" default="false" doc="BoxDepth on detections:=TOPIC (an InstanceSegmentation of equipment)"/>
  <arg name="detections" default="$(arg camera_ns)/detections"/>
  <arg name="map" default="true" doc="the EnclosureMap (needs tf map_frame -> camera frame)"/>
  <arg name="map_frame" default="map"/>

  <!-- The driver's topics per preset. -->
  <arg name="depth_input" value="$(eval camera in ['realsense', 'openni'])"/>
  <arg if="$(eval camera == 'realsense')" name="depth" value="$(arg camera_ns)/aligned_depth_to_color/image_raw"/>
  <arg if="$(eval camera == 'realsense')" name="camera_info" value="$(arg camera_ns)/color/camera_info"/>
  <arg if="$(eval camera == 'openni')" name="depth" value="$(arg camera_ns)/depth_registered/image_raw"/>
  <arg if="$(eval camera == 'openni')" name="camera_info" value="$(arg camera_ns)/depth_registered/camera_info"/>
  <!-- Cloud presets read no depth image: these names are only remapped, never subscribed. -->
  <arg if="$(eval camera not in ['realsense', 'openni'])" name="depth" value="$(arg camera_ns)/depth/image_raw"/>
  <arg if="$(eval camera not in ['realsense', 'openni'])" name="camera_info" value="$(arg camera_ns)/depth/camera_info"/>
  <arg if="$(eval camera == 'realsense_points')" name="cloud" value="$(arg camera_ns)/depth/color/points"/>
  <arg if="$(eval camera == 'openni_points')" name="cloud" value="$(arg camera_ns)/depth_registered/points"/>
  <arg if="$(eval camera in ['realsense', 'openni', 'cloud'])" name="cloud" value="$(arg points)"/>
  <arg if="$(eval camera in ['realsense', 'realsense_points'])" name="image" value="$(arg camera_ns)/color/image_raw"/>
  <arg if="$(eval camera in ['openni', 'openni_points'])" name="image" value="$(arg camera_ns)/rgb/image_rect_color"/>
  <arg if="$(eval camera == 'cloud')" name="image" value="$(arg camera_ns)/color/image_raw"/>
  <arg if="$(eval segmentation == 'depth')" name="masks" value="/perception/depth_segmentation"/>
  <arg if="$(eval segmentation == 'onnx')" name="masks" value="/perception/network_segmentation"/>
  <arg if="$(eval segmentation == 'topic')" name="masks" value="$(arg segmentation_topic)"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"
        respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param if="$(eval int(num_worker_threads) > 0)" name="num_worker_threads" value="$(arg num_worker_threads)"/>
    <env if="$(eval int(malloc_mmap_threshold) > 0)" name="MALLOC_MMAP_THRESHOLD_" value="$(arg malloc_mmap_threshold)"/>
  </node>

  <include if="$(eval segmentation == 'depth')" file="$(find substation_perception)/launch/depth_segmenter.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="points" value="$(arg cloud)"/>
    <arg name="depth_input" value="$(arg depth_input)"/>
    <arg name="depth" value="$(arg depth)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="catalog_file" value="$(arg catalog_file)"/>
    <arg name="up_frame" value="$(arg up_frame)"/>
  </include>
  <include if="$(eval segmentation == 'onnx')" file="$(find substation_perception)/launch/instance_segmenter.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="class_names_file" value="$(arg class_names_file)"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="segmentation" value="network_segmentation"/>
  </include>

  <include file="$(find substation_perception)/launch/cuboid_fitting.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="points" value="$(arg cloud)"/>
    <arg name="segmentation" value="$(arg masks)"/>
    <arg name="depth_input" value="$(arg depth_input)"/>
    <arg name="depth" value="$(arg depth)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="catalog_file" value="$(arg catalog_file)"/>
    <arg name="approximate_sync" value="$(arg approximate_sync)"/>
    <arg name="upright" value="$(arg upright)"/>
    <arg name="up_frame" value="$(arg up_frame)"/>
  </include>

  <include if="$(arg box_depth)" file="$(find substation_perception)/launch/box_depth.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="points" value="$(arg cloud)"/>
    <arg name="detections" value="$(arg detections)"/>
    <arg name="depth_input" value="$(arg depth_input)"/>
    <arg name="depth" value="$(arg depth)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="approximate_sync" value="$(arg approximate_sync)"/>
  </include>

  <include if="$(arg map)" file="$(find substation_perception)/launch/enclosure_map.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="respawn_delay" value="$(arg respawn_delay)"/>
    <arg name="start_manager" value="false"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="points" value="$(arg cloud)"/>
    <arg name="depth_input" value="$(arg depth_input)"/>
    <arg name="depth" value="$(arg depth)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
  </include>
</launch>
