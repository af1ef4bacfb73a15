<library path="avatar_telemanip_rviz">
  <class name="avatar_telemanip/TuningPanel" type="avatar_telemanip::rviz_plugins::TuningPanel"
         base_class_type="rviz::Panel">
    <description>Tuning of the arm controllers live (their dynamic_reconfigure servers: the
      avatar's stiffness and damping, the operator's gains, limit thresholds and observer), the
      value in force and the controller's refusals, each arm's status from /diagnostics, and the
      avatar arm's resume.</description>
  </class>
</library>
