<launch>
  <!-- The avatar station: one nodelet manager with the avatar arm and hand controllers and, in simulation,
       the avatar plant; its robot description and robot_state_publisher. Runs alone on its own
       computer (ROS_MASTER_URI / ROS_IP as usual). -->
  <arg name="sim" default="true" doc="true: the simulated plant; false: hardware drivers provide the robot topics"/>
  <arg name="sync" default="false" doc="reserved: synchronized runs are the ROS-free harness"/>
  <arg name="manager" default="manager"/>
  <arg name="num_worker_threads" default="4"/>
  <arg name="output" default="screen"/>

  <include file="$(find avatar_telemanip)/launch/description.launch">
    <arg name="station" value="avatar"/>
  </include>

  <group ns="avatar">
    <rosparam command="load" ns="station" file="$(find avatar_telemanip)/config/stations/avatar.yaml"/>
    <rosparam command="load" file="$(find avatar_telemanip)/config/nodelets/avatar.yaml"/>
    <param name="plant/sync" value="$(arg sync)"/>

    <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="$(arg output)">
      <param name="num_worker_threads" value="$(arg num_worker_threads)"/>
    </node>
    <node if="$(arg sim)" pkg="nodelet" type="nodelet" name="plant" output="$(arg output)"
          args="load avatar_telemanip/StationPlant $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="left_arm" output="$(arg output)"
          args="load avatar_telemanip/AvatarArm $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="right_arm" output="$(arg output)"
          args="load avatar_telemanip/AvatarArm $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="left_hand" output="$(arg output)"
          args="load avatar_telemanip/AvatarHand $(arg manager)"/>
    <node pkg="nodelet" type="nodelet" name="right_hand" output="$(arg output)"
          args="load avatar_telemanip/AvatarHand $(arg manager)"/>
  </group>
</launch>
