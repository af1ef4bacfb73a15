<launch>
  <!-- rviz with both stations side by side: a common "world" frame holds the avatar station
       1.2 m to its left (+y) and the operator station 1.2 m to its right (static transforms), so
       both robot models and the wrist F/T wrenches are drawn in one scene, seen from the front. -->
  <arg name="config" default="$(find avatar_telemanip)/config/avatar_telemanip.rviz"/>
  <arg name="mode" default="1" doc="the operator mode: 3 (VR controller) turns the operator station's model off and shows the VR markers (scripts/rviz_mode.py)"/>
  <node pkg="tf2_ros" type="static_transform_publisher" name="world_to_avatar"
        args="0 1.2 0 0 0 0 world avatar/world"/>
  <node pkg="tf2_ros" type="static_transform_publisher" name="world_to_operator"
        args="0 -1.2 0 0 0 0 world operator/world"/>
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)"
        launch-prefix="/usr/bin/python3 $(find avatar_telemanip)/scripts/rviz_mode.py --mode $(arg mode) --"/>
</launch>
