<library path="lib/libsubstation_perception_nodelets">
  <class name="substation_perception/SimulatedCamera" type="substation_perception::SimulatedCameraNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Ray-casts a simulated substation scene: organized cloud, colour, camera_info, segmentation, ground truth, tf.</description>
  </class>
</library>
