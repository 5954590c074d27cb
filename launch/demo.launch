<!-- The demo: the simulated substation through the whole chain, all nodelets in one manager.
     roslaunch substation_perception demo.launch [scene:=cabinet_row|equipment_yard] [rviz:=false] -->
<launch>
  <arg name="scene" default="substation_bay"/>
  <arg name="rate" default="30.0"/>
  <arg name="rviz" default="true"/>
  <arg name="rviz_config" default="$(find substation_perception)/rviz/demo.rviz"/>
  <arg name="monitor" default="false" doc="print what the chain saw (headless demo)"/>
  <arg name="monitor_duration" default="20"/>
  <arg name="manager" default="perception_manager"/>
  <arg name="box_depth" default="true" doc="also run BoxDepth on the scene's equipment"/>

  <include file="$(find substation_perception)/launch/simulated_camera.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="rate" value="$(arg rate)"/>
  </include>

  <include file="$(find substation_perception)/launch/cuboid_fitting.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
  </include>

  <!-- Distances of the scene's equipment (scene:=equipment_yard shows all six classes). -->
  <include if="$(arg box_depth)" file="$(find substation_perception)/launch/box_depth.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
  </include>

  <!-- camera -> chain -> map: the lasting OctoMap and enclosure registry (rviz/substation_map.rviz shows it) -->
  <include file="$(find substation_perception)/launch/enclosure_map.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="start_manager" value="false"/>
    <arg name="inspection_id" value="1"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>

  <node if="$(arg monitor)" pkg="substation_perception" type="demo_monitor" name="demo_monitor" output="screen"
        required="true">
    <param name="duration" value="$(arg monitor_duration)"/>
  </node>
</launch>
