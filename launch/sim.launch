<launch>
  <!-- Both stations in simulation on one master: in real time (paced by the wall clock, for
       rviz), or synchronized (sync:=true: /clock advances 1 ms when every input of the step is
       there; the avatar plant publishes it; deterministic and faster than real time), with the
       link's delay and drop per direction. -->
  <arg name="rviz" default="false"/>
  <arg name="sync" default="false" doc="true: synchronized over /clock (deterministic, faster than real time); false: real time"/>
  <arg name="delay_ms" default="0" doc="one-way link delay [ms], both directions (up to 30 ms as the paper tested)"/>
  <arg name="delay_to_avatar_ms" default="$(arg delay_ms)" doc="operator -> avatar [ms]"/>
  <arg name="delay_to_operator_ms" default="$(arg delay_ms)" doc="avatar -> operator [ms]"/>
  <arg name="drop" default="0" doc="fraction [0, 1] of the link's messages dropped, both directions"/>
  <arg name="drop_to_avatar" default="$(arg drop)"/>
  <arg name="drop_to_operator" default="$(arg drop)"/>
  <arg name="sync_timeout" default="1.0" doc="sync: wall-clock bound [s] after which a tick proceeds without a stalled input"/>
  <arg name="mount" default="" doc="operator arm mount preset: initial or optimised"/>
  <arg name="scenario" default="" doc="a name of config/scenarios/*.yaml (empty: none): the simulated human follows it, the avatar world holds its objects"/>
  <arg name="scenario_start" default="4.0" doc="[s] simulated time of the scenario's t = 0 (after the controllers' F/T tare and fade-in)"/>
  <arg name="mode" default="1" doc="operator mode: 1 force feedback on; 2 off; 3 VR controller (rviz interactive markers; real time)"/>
  <arg name="controller" default="" doc="the arm controllers' preset of both stations: tuned or paper (config/controllers/); empty: the station files'"/>
  <arg name="output" default="screen"/>
  <arg name="record" default="false" doc="record both station contracts, the arm states, the operator telemetry, diagnostics and tf into a bag (evaluate_bag reads it)"/>
  <arg name="bag_prefix" default="$(env HOME)/.ros/avatar_telemanip_$(arg scenario)" doc="the bag's path up to the date rosbag appends (PREFIX_YYYY-MM-DD-HH-MM-SS.bag)"/>
  <!-- Each station's StationStop (~stop, ~release): by default in real time. Not in the
       synchronized simulation by default: with it, 2 of 7 synchronized runs of sim_sync.test did
       not repeat (the arm trajectories differed from tick 725 or 2699 by up to 5e-5 rad), without
       it 4 of 4 did; why is not understood yet. -->
  <arg name="station_stop" default="true" unless="$(arg sync)"/>
  <arg name="station_stop" default="false" if="$(arg sync)"/>
  <!-- Both stations on one computer: each station's 1 kHz threads on a core of their own (a
       wake-up across cores costs an inter-processor interrupt, dear on a virtual machine). -->
  <arg name="avatar_cpus" default="[1]" doc="CPU affinity of the avatar station's 1 kHz threads ([]: any)"/>
  <arg name="operator_cpus" default="[0]" doc="CPU affinity of the operator station's 1 kHz threads ([]: any)"/>
  <arg name="real_time_policy" default="fifo" doc="fifo, rr or other: the 1 kHz threads' scheduling"/>
  <arg name="avatar_prefix" default="" doc="launch-prefix of the avatar's manager, e.g. 'taskset -c 1 chrt -r 80'"/>
  <arg name="operator_prefix" default="" doc="launch-prefix of the operator's manager, e.g. 'taskset -c 0 chrt -r 80'"/>

  <include file="$(find avatar_telemanip)/launch/avatar_station.launch">
    <arg name="sync" value="$(arg sync)"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="scenario_start" value="$(arg scenario_start)"/>
    <arg name="link_delay_ms" value="$(arg delay_to_avatar_ms)"/>
    <arg name="link_drop" value="$(arg drop_to_avatar)"/>
    <arg name="publish_clock" value="true"/>
    <arg name="manager_prefix" value="$(arg avatar_prefix)"/>
    <arg name="cpus" value="$(arg avatar_cpus)"/>
    <arg name="real_time_policy" value="$(arg real_time_policy)"/>
    <arg name="sync_timeout" value="$(arg sync_timeout)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="station_stop" value="$(arg station_stop)"/>
  </include>
  <include file="$(find avatar_telemanip)/launch/operator_station.launch">
    <arg name="sync" value="$(arg sync)"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="scenario_start" value="$(arg scenario_start)"/>
    <arg name="link_delay_ms" value="$(arg delay_to_operator_ms)"/>
    <arg name="link_drop" value="$(arg drop_to_operator)"/>
    <arg name="publish_clock" value="false"/>
    <arg name="manager_prefix" value="$(arg operator_prefix)"/>
    <arg name="cpus" value="$(arg operator_cpus)"/>
    <arg name="real_time_policy" value="$(arg real_time_policy)"/>
    <arg name="sync_timeout" value="$(arg sync_timeout)"/>
    <arg name="mount" value="$(arg mount)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="station_stop" value="$(arg station_stop)"/>
  </include>
  <include if="$(arg rviz)" file="$(find avatar_telemanip)/launch/rviz.launch">
    <arg name="mode" value="$(arg mode)"/>
  </include>
  <node if="$(arg record)" pkg="rosbag" type="record"
        launch-prefix="/bin/sh $(find avatar_telemanip)/scripts/real_time_prefix.sh 78" name="record" output="$(arg output)"
        args="-o $(arg bag_prefix) --lz4
              /avatar/left/feedback /avatar/right/feedback
              /avatar/left/hand_pose_command /avatar/right/hand_pose_command
              /avatar/left/arm_state /avatar/right/arm_state
              /operator/left/arm_state /operator/right/arm_state
              /operator/left/telemetry /operator/right/telemetry
              /avatar/left/finger_brakes /avatar/right/finger_brakes
              /diagnostics /tf /tf_static"/>
</launch>
