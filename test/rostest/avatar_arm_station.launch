<launch>
  <!-- The part of the avatar station (launch/avatar_station.launch, sim:=true) that the avatar arm
       rostests need: the robot description with robot_state_publisher (the hand's pose on tf), and
       one manager with the simulated plant and the AvatarArm nodelet of one side. -->
  <arg name="side" default="right"/>
  <arg name="output" default="log"/>
  <!-- The plant's ~inject_step_failure service (plant_step_failure.test). -->
  <arg name="fault_injection" default="false"/>
  <!-- The manager's launch-prefix. AVATAR_TELEMANIP_TEST_MANAGER_PREFIX, e.g. "chrt -r 80"
       (scripts/test.sh sets it where permitted): its 1 kHz loop at SCHED_RR, as on a station
       computer. -->
  <arg name="manager_prefix" default="$(optenv AVATAR_TELEMANIP_TEST_MANAGER_PREFIX)"/>
  <!-- The 1 kHz threads' scheduling (config/nodelets/avatar.yaml, real_time): fifo as launched,
       other for a test whose own publisher needs the cores. -->
  <arg name="real_time_policy" default="fifo"/>

  <include file="$(find avatar_telemanip)/launch/description.launch">
    <arg name="station" value="avatar"/>
  </include>

  <group ns="avatar">
    <rosparam command="load" ns="station"
              file="$(find avatar_telemanip)/config/stations/avatar.yaml"/>
    <rosparam command="load" file="$(find avatar_telemanip)/config/nodelets/avatar.yaml"/>
    <rosparam command="load" ns="controllers/tuned"
              file="$(find avatar_telemanip)/config/controllers/tuned.yaml"/>
    <param name="real_time/policy" value="$(arg real_time_policy)"/>
    <node pkg="nodelet" type="nodelet" name="manager" args="manager" output="$(arg output)"
          launch-prefix="$(arg manager_prefix)">
      <param name="num_worker_threads" value="4"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="plant" output="$(arg output)"
          args="load avatar_telemanip/StationPlant manager">
      <param name="fault_injection" value="$(arg fault_injection)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="$(arg side)_arm" output="$(arg output)"
          args="load avatar_telemanip/AvatarArm manager"/>
  </group>
</launch>
