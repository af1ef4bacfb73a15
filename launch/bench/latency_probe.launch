<launch>
  <!-- Message latency, publish to callback, of the 1 kHz messages (LatencyPublisher ->
       LatencySubscriber), and the period error of the publisher's 1 kHz steady-clock loop.
       two_managers:=false: both nodelets in one manager (intra-process, zero-copy);
       two_managers:=true: one manager each, connected over `transport` (tcp_nodelay or udp).
       Each nodelet writes its YAML summary into out_dir after warmup + samples (1 kHz).
       Run by scripts/bench_ros.sh. -->
  <arg name="two_managers" default="false"/>
  <arg name="transport" default="tcp_nodelay" doc="tcp_nodelay | tcp | udp (between managers)"/>
  <arg name="samples" default="10000" doc="recorded ticks / messages per topic [1 ms each]"/>
  <arg name="warmup" default="500" doc="ticks / messages skipped after connecting"/>
  <arg name="out_dir" default="/tmp"/>
  <arg name="output" default="log"/>
  <arg name="publisher_prefix" default=""
       doc="launch-prefix of the publisher's manager, e.g. 'taskset -c 1 chrt -f 80'"/>
  <arg name="subscriber_prefix" default="" doc="the same for the subscriber's own manager"/>

  <group ns="bench">
    <node pkg="nodelet" type="nodelet" name="publisher_manager" args="manager"
          output="$(arg output)" launch-prefix="$(arg publisher_prefix)"/>
    <node if="$(arg two_managers)" pkg="nodelet" type="nodelet" name="subscriber_manager"
          args="manager" output="$(arg output)" launch-prefix="$(arg subscriber_prefix)"/>

    <node pkg="nodelet" type="nodelet" name="latency_publisher"
          args="load avatar_telemanip/LatencyPublisher publisher_manager" output="$(arg output)">
      <param name="rate_hz" value="1000.0"/>
      <param name="warmup" value="$(arg warmup)"/>
      <param name="samples" value="$(arg samples)"/>
      <param name="output" value="$(arg out_dir)/publisher.yaml"/>
    </node>
    <arg name="subscriber_manager"
         value="$(eval 'subscriber_manager' if arg('two_managers') in (True, 'true') else 'publisher_manager')"/>
    <node pkg="nodelet" type="nodelet" name="latency_subscriber"
          args="load avatar_telemanip/LatencySubscriber $(arg subscriber_manager)"
          output="$(arg output)">
      <param name="transport" value="$(arg transport)"/>
      <param name="warmup" value="$(arg warmup)"/>
      <param name="samples" value="$(arg samples)"/>
      <param name="output" value="$(arg out_dir)/subscriber.yaml"/>
    </node>
  </group>
</launch>
