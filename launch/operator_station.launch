<launch>
  <!-- The operator station: one nodelet manager with the operator arm and hand controllers and, in
       simulation, the operator plant (arms, gloves, the simulated human); its robot description
       and robot_state_publisher. Runs alone on its own computer (ROS_MASTER_URI / ROS_IP). -->
  <arg name="sim" default="true" doc="true: the simulated plant; false: hardware drivers provide the robot topics"/>
  <arg name="sync" default="false" doc="true: synchronized over /clock (deterministic, faster than real time; use_sim_time)"/>
  <arg name="link_delay_ms" default="0" doc="one-way delay [ms] of what arrives from the other station (sync: ticks, at least 1; real time: a relay's delay queue)"/>
  <arg name="link_drop" default="0" doc="fraction [0, 1] of the messages from the other station that the link drops (deterministic per tick)"/>
  <arg name="publish_clock" default="true" doc="sync: this station's plant publishes /clock"/>
  <arg name="sync_timeout" default="1.0" doc="sync: wall-clock bound [s] after which a tick proceeds without a stalled input"/>
  <arg name="rt_link" value="$(eval not arg('sync') and (float(arg('link_delay_ms')) > 0 or float(arg('link_drop')) > 0))"/>
  <arg name="avatar_ns" value="$(eval '/operator/link' if arg('sync') or arg('rt_link') else '/avatar')"/>
  <arg name="scenario_start" default="4.0" doc="[s] simulated time of the scenario's t = 0 (the controllers tare their F/T sensors and fade in first)"/>
  <arg name="scenario" default="" doc="a name of config/scenarios/*.yaml (empty: none): the simulated human follows it from the plant's start"/>
  <arg name="mount" default="" doc="arm mount preset: initial or optimised (default: the station file's)"/>
  <arg name="mode" default="1" doc="operator mode of the user study: 1 force feedback on; 2 force feedback off; 3 VR controller (rviz interactive markers instead of the operator arms and gloves)"/>
  <arg name="vr" value="$(eval arg('mode') == 3)"/>
  <arg name="controller" default="" doc="the arm controllers' preset: tuned (the paper's laws with the package's additions) or paper (as published); empty: the station file's (config/stations/operator.yaml: controller)"/>
  <arg name="record" default="false" doc="record this station's contract topics, its arm states, diagnostics and tf into a bag (sim.launch record:=true records both stations in one)"/>
  <arg name="bag_prefix" default="$(env HOME)/.ros/avatar_telemanip_operator_$(arg scenario)" doc="the bag's path up to the date rosbag appends"/>
  <arg name="manager" default="manager"/>
  <arg name="manager_prefix" default="" doc="launch-prefix of the manager, e.g. 'taskset -c 1 chrt -r 80' (SCHED_RR on a core of its own, as a station computer runs its 1 kHz loops; SCHED_FIFO can hang roscpp's shutdown, doc/performance.md)"/>
  <arg name="num_worker_threads" default="4"/>
  <arg name="cpus" default="[]" doc="CPU affinity of the station's 1 kHz threads, e.g. [1] (empty: any CPU; config/nodelets/operator.yaml, real_time)"/>
  <arg name="real_time_policy" default="fifo" doc="scheduling of the 1 kHz threads: fifo, rr or other (SCHED_OTHER; where the process may not raise them, they run so and say why)"/>
  <arg name="output" default="screen"/>
  <!-- StationStop, see below; by default in real time, not synchronized (sim.launch says why) -->
  <arg name="station_stop" default="true" unless="$(arg sync)"/>
  <arg name="station_stop" default="false" if="$(arg sync)"/>

  <include file="$(find avatar_telemanip)/launch/description.launch">
    <arg name="station" value="operator"/>
    <arg name="mount" value="$(arg mount)"/>
  </include>

  <group ns="operator">
    <!-- The avatar's description and home: the predictive avatar model runs here. -->
    <param name="avatar_description"
           command="/usr/bin/python3 $(find avatar_telemanip)/scripts/make_urdf.py --station avatar"/>
    <rosparam command="load" ns="avatar_station" file="$(find avatar_telemanip)/config/stations/avatar.yaml"/>
    <rosparam command="load" ns="station" file="$(find avatar_telemanip)/config/stations/operator.yaml"/>
    <rosparam command="load" file="$(find avatar_telemanip)/config/nodelets/operator.yaml"/>
    <!-- The controller presets (config/controllers/), the one the arms run chosen by controller -->
    <rosparam command="load" ns="controllers/paper" file="$(find avatar_telemanip)/config/controllers/paper.yaml"/>
    <rosparam command="load" ns="controllers/tuned" file="$(find avatar_telemanip)/config/controllers/tuned.yaml"/>
    <param name="controller" value="$(arg controller)"/>
    <rosparam param="real_time/cpus" subst_value="true">$(arg cpus)</rosparam>
    <param name="real_time/policy" value="$(arg real_time_policy)"/>
    <param name="plant/sync" value="$(arg sync)"/>
    <!-- sync: the controllers' inputs on each nodelet's single-threaded queue, in queue order
         (include/avatar_telemanip/nodelets/input_queue.h); real time: a thread of their own. -->
    <param name="ordered_inputs" value="$(arg sync)"/>
    <param if="$(arg sync)" name="/use_sim_time" value="true"/>
    <param name="plant/link_delay_ms" value="$(arg link_delay_ms)"/>
    <param name="plant/link_drop" value="$(arg link_drop)"/>
    <param name="plant/publish_clock" value="$(arg publish_clock)"/>
    <param name="plant/sync_timeout" value="$(arg sync_timeout)"/>
    <!-- Where the controllers see the avatar station: directly, or through the link. -->
    <param name="left_arm/avatar_ns" value="$(arg avatar_ns)"/>
    <param name="right_arm/avatar_ns" value="$(arg avatar_ns)"/>
    <param name="left_hand/avatar_ns" value="$(arg avatar_ns)"/>
    <param name="right_hand/avatar_ns" value="$(arg avatar_ns)"/>
    <param name="plant/scenario" value="$(arg scenario)"/>
    <param name="plant/scenario_start" value="$(arg scenario_start)"/>

    <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="$(arg output)"
          launch-prefix="$(arg manager_prefix)">
      <!-- sync: one worker, so callbacks run in the order they were queued (deterministic). -->
      <param name="num_worker_threads" value="$(eval 1 if arg('sync') else arg('num_worker_threads'))"/>
    </node>
    <!-- The stop a person can always reach (station_stop, on by default): ~stop / ~release
         (std_srvs/Trigger) hold every arm of both stations, the link up or down (StationStop, a
         process of its own). With the 1 kHz path on the nodelets' own real-time threads it no
         longer disturbs the real-time VR peg-in-hole task (vr_peg_in_hole_task.test: 4 of 4 runs
         without an avatar stop; before, stops in 3 of 4 while the 1 kHz callbacks shared the
         manager's worker threads). -->
    <node if="$(arg station_stop)" pkg="nodelet" type="nodelet" name="station_stop"
          output="$(arg output)" args="standalone avatar_telemanip/StationStop">
      <param name="remote_ns" value="/avatar"/>
    </node>
    <group unless="$(arg vr)">
      <node if="$(arg sim)" pkg="nodelet" type="nodelet" name="plant" output="$(arg output)"
            args="load avatar_telemanip/StationPlant $(arg manager)"/>
      <!-- Real time with link delay or drop: what the avatar sends passes a delaying relay. -->
      <node if="$(arg rt_link)" pkg="nodelet" type="nodelet" name="link_relay" output="$(arg output)"
            args="load avatar_telemanip/LinkRelay $(arg manager)">
        <param name="direction" value="to_operator"/>
        <param name="delay_ms" value="$(arg link_delay_ms)"/>
        <param name="drop" value="$(arg link_drop)"/>
      </node>
      <!-- mode 2: the arms' force_feedback (dynamic_reconfigure, cfg/OperatorArm.cfg) starts off -->
      <param if="$(eval arg('mode') == 2)" name="left_arm/force_feedback" value="false"/>
      <param if="$(eval arg('mode') == 2)" name="right_arm/force_feedback" value="false"/>
      <node pkg="nodelet" type="nodelet" name="left_arm" output="$(arg output)" clear_params="true"
            args="load avatar_telemanip/OperatorArm $(arg manager)"/>
      <node pkg="nodelet" type="nodelet" name="right_arm" output="$(arg output)" clear_params="true"
            args="load avatar_telemanip/OperatorArm $(arg manager)"/>
      <node pkg="nodelet" type="nodelet" name="left_hand" output="$(arg output)"
            args="load avatar_telemanip/OperatorHand $(arg manager)"/>
      <node pkg="nodelet" type="nodelet" name="right_hand" output="$(arg output)"
            args="load avatar_telemanip/OperatorHand $(arg manager)"/>
    </group>
    <!-- mode 3: rviz is the controller (topics vr_controller/update, vr_controller/feedback) -->
    <node if="$(arg vr)" pkg="nodelet" type="nodelet" name="vr_controller" output="$(arg output)"
          args="load avatar_telemanip/VrController $(arg manager)"/>
  </group>
  <node if="$(arg record)" pkg="rosbag" type="record"
        launch-prefix="/bin/sh $(find avatar_telemanip)/scripts/real_time_prefix.sh 78" name="record_operator" output="$(arg output)"
        args="-o $(arg bag_prefix) --lz4
              /operator/left/arm_state /operator/right/arm_state
              /operator/left/telemetry /operator/right/telemetry
              $(arg avatar_ns)/left/hand_pose_command $(arg avatar_ns)/right/hand_pose_command
              $(arg avatar_ns)/left/feedback $(arg avatar_ns)/right/feedback
              /diagnostics /tf /tf_static"/>
</launch>
