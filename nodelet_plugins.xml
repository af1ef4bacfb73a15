<library path="avatar_telemanip_nodelets">
  <class name="avatar_telemanip/StationPlant" type="avatar_telemanip::nodelets::StationPlantNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Simulated station (Simbody): two arms behind 1 kHz torque interfaces, wrist
      F/T sensors, hands or the simulated operator; real-time mode paced by the wall clock.</description>
  </class>
  <class name="avatar_telemanip/AvatarArm" type="avatar_telemanip::nodelets::AvatarArmNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Avatar arm controller (Cartesian impedance toward the operator's hand pose) for
      one arm, answering each robot state.</description>
  </class>
  <class name="avatar_telemanip/OperatorArm" type="avatar_telemanip::nodelets::OperatorArmNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Operator arm torque controller (Eq. 1) for one arm, with force feedback from the
      avatar and the predictive avatar model.</description>
  </class>
  <class name="avatar_telemanip/AvatarHand" type="avatar_telemanip::nodelets::AvatarHandNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Avatar hand controller for one hand: maps the operator's glove readings onto the
      Schunk SVH / SIH channels, answers each hand state, and sends per-finger glove brakes from
      the motor currents.</description>
  </class>
  <class name="avatar_telemanip/OperatorHand" type="avatar_telemanip::nodelets::OperatorHandNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Operator side of one hand: forwards the glove readings to the avatar station and
      applies its brake states to the glove (released when they go stale).</description>
  </class>
  <class name="avatar_telemanip/LatencyPublisher" type="avatar_telemanip::nodelets::LatencyPublisher"
         base_class_type="nodelet::Nodelet">
    <description>Latency probe, sending side: publishes ArmState, HandPoseCommand and
      AvatarFeedback at 1 kHz from a steady-clock thread, stamped with the send time, and records
      the loop's period error (scripts/bench_ros.sh).</description>
  </class>
  <class name="avatar_telemanip/LatencySubscriber" type="avatar_telemanip::nodelets::LatencySubscriber"
         base_class_type="nodelet::Nodelet">
    <description>Latency probe, receiving side: records publish-to-callback latency of the three
      probe topics and writes median, p99 and max to a YAML file.</description>
  </class>
</library>
