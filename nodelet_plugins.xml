<library path="avatar_telemanip_nodelets">
  <class name="avatar_telemanip/StationPlant" type="avatar_telemanip::nodelets::StationPlantNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Simulated station (Simbody): two arms behind 1 kHz torque interfaces, wrist
      F/T sensors, hands or the simulated operator; real time (paced by the wall clock) or
      synchronized over /clock (sync: deterministic, with the link between the stations).</description>
  </class>
  <class name="avatar_telemanip/LinkRelay" type="avatar_telemanip::nodelets::LinkRelayNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The network between the stations in real time with a delay and drops: what one
      station sends the other passes a delay queue (sim.launch delay_ms, drop).</description>
  </class>
  <class name="avatar_telemanip/StationStop" type="avatar_telemanip::nodelets::StationStopNodelet"
         base_class_type="nodelet::Nodelet">
    <description>The stop a person can always reach, one per station: ~stop holds every arm of
      both stations until ~release (on each station that stopped); works with the link down.</description>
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
  <class name="avatar_telemanip/VrController" type="avatar_telemanip::nodelets::VrControllerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Operator mode 3 ("VR controller"): an rviz interactive marker per hand; the avatar
      hand follows the marker's relative motion while the mouse is held on it (a clutch), and a
      click or menu entry toggles a set open and closed hand pose. Publishes the hand pose commands
      and glove states of both sides at 1 kHz, as the operator station does.</description>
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
