// What the robots measure and estimate: the gravity model and mass matrix the arm's controller
// uses, the external torques and wrench its estimator sees in the dynamics of a tick, the wrist
// sensor's wrench, the finger currents and contact forces, and the joints at the end of a tick.
#include "station_world.h"

namespace avatar_telemanip {
namespace plant {
namespace station_world {

namespace {

/// The wrench at the hand that explains the arm's external torque estimate, in the arm's base
/// and in the hand frame; s realized through Position.
void estimateExternalWrench(const SimTK::SimbodyMatterSubsystem& matter,
                            const State& s,
                            ArmSim& arm) {
  // Zero Jacobian at the hand origin (world axes) from the joint axes.
  const MobilizedBody& distal = matter.getMobilizedBody(arm.distal);
  const Transform X_G_hand = distal.getBodyTransform(s) * arm.X_sensor_hand;
  const Eigen::Vector3d p_hand = toEigen(X_G_hand.p());
  Jacobian6x7 j_world;
  for (int i = 0; i < kArmDof; ++i) {
    const Transform X_G_M =
        matter.getMobilizedBody(arm.joints[i]).getBodyTransform(s) * arm.X_BM[i];
    const Eigen::Vector3d axis = toEigen(X_G_M.R().z().asVec3());
    j_world.block<3, 1>(0, i) = axis.cross(p_hand - toEigen(X_G_M.p()));
    j_world.block<3, 1>(3, i) = axis;
  }
  const Eigen::Matrix3d r_world_base = toEigen(arm.X_world_base.R());
  Jacobian6x7 j_base;
  j_base.topRows<3>().noalias() = r_world_base.transpose() * j_world.topRows<3>();
  j_base.bottomRows<3>().noalias() = r_world_base.transpose() * j_world.bottomRows<3>();
  // The wrench that explains tau_ext in the least-squares sense: F = (J J^T)^-1 J tau.
  Matrix6d jjt;
  jjt.noalias() = j_base * j_base.transpose();
  jjt.diagonal().array() += 1e-9;
  Vector6d j_tau;
  j_tau.noalias() = j_base * arm.tau_external;
  arm.wrench_external_in_base = jjt.ldlt().solve(j_tau);
  const Eigen::Matrix3d r_base_hand = r_world_base.transpose() * toEigen(X_G_hand.R());
  arm.wrench_external_in_hand.head<3>() =
      r_base_hand.transpose() * arm.wrench_external_in_base.head<3>();
  arm.wrench_external_in_hand.tail<3>() =
      r_base_hand.transpose() * arm.wrench_external_in_base.tail<3>();
}

}  // namespace

void World::computeGravityModel(const State& s) {
  // G(q): torques that hold the arm's links and the configured load against gravity.
  body_forces.setToZero();
  const Vec3 g = toVec3(gravity);
  for (const ArmSim& arm : arms) {
    for (MobilizedBodyIndex b : arm.link_bodies_for_gravity) {
      const MobilizedBody& body = matter.getMobilizedBody(b);
      const SimTK::MassProperties& mp = body.getBodyMassProperties(s);
      body.applyForceToBodyPoint(s, mp.getMassCenter(), mp.getMass() * g, body_forces);
    }
    const ArmInterfaceParameters& p = arm.iface->parameters();
    if (p.load_mass_kg > 0.0) {
      const MobilizedBody& body = matter.getMobilizedBody(arm.sensor_body);
      body.applyForceToBodyPoint(s, arm.X_sensorbody_sensor * toVec3(p.load_com_in_sensor_m),
                                 p.load_mass_kg * g, body_forces);
    }
  }
  matter.multiplyBySystemJacobianTranspose(s, body_forces, generalized);
  for (ArmSim& arm : arms)
    for (int i = 0; i < kArmDof; ++i)
      arm.gravity_model[i] = -generalized[arm.u[i]];
}

void World::computeMassMatrix(const State& s, int side, Matrix7d& m) {
  const ArmSim& arm = arms[side];
  for (int j = 0; j < kArmDof; ++j) {
    unit.setToZero();
    unit[arm.u[j]] = 1.0;
    matter.multiplyByM(s, unit, mass_column);
    for (int i = 0; i < kArmDof; ++i)
      m(i, j) = mass_column[arm.u[i]];
  }
}

void World::measureDynamics(const State& s) {
  // s is realized through Acceleration with the inputs of the tick being taken: the dynamics
  // of this tick, which the robot's estimator and the wrist sensors see.
  matter.calcMobilizerReactionForces(s, reactions);
  mobility_forces.setToZero();
  for (ArmSim& arm : arms) {
    Vector7d qd0;
    for (int i = 0; i < kArmDof; ++i)
      qd0[i] = s.getU()[arm.u[i]];
    Vector7d friction = Vector7d::Zero();
    if (arm.iface->parameters().friction_enabled)
      friction = arm.iface->parameters().friction.torque(qd0);
    for (int i = 0; i < kArmDof; ++i)
      mobility_forces[arm.u[i]] = arm.tau_motor[i] - friction[i];  // tau_J, link side
  }
  body_forces.setToZero();
  matter.calcResidualForceIgnoringConstraints(s, mobility_forces, body_forces, s.getUDot(),
                                              residual);
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    // The residual with only the link-side torques applied is g_true + f_ext; the robot's
    // model adds its gravity torques: f_ext + (g_true - g_model), exact when the load is right.
    for (int i = 0; i < kArmDof; ++i) {
      arm.tau_external[i] = residual[arm.u[i]] + arm.gravity_model[i];
      arm.qdd[i] = s.getUDot()[arm.u[i]];
    }
    estimateExternalWrench(matter, s, arm);

    // Wrist sensor: what the end-effector exerts on the sensor = -(reaction on the distal body
    // at its mobilizer frame M, which is the sensor frame).
    const SpatialVec& reaction = reactions[arm.distal];
    const SimTK::Rotation& r_g_sensor = matter.getMobilizedBody(arm.distal).getBodyRotation(s);
    const Vec3 force_s = ~r_g_sensor * (-reaction[1]);
    const Vec3 moment_s = ~r_g_sensor * (-reaction[0]);
    arm.true_sensor_wrench << force_s[0], force_s[1], force_s[2], moment_s[0], moment_s[1],
        moment_s[2];

    // Finger channels: the servo torque of this tick and the motor current behind it.
    measureFingerServos(s, arm);
    arm.hand_contact_force.setZero();
    arm.link_contact_force.setZero();
  }
  accountContactForces(s);
}

void World::measureKinematics(const State& s, bool end_tick) {
  // s is the state at the end of the tick, realized through Velocity.
  computeGravityModel(s);
  for (ArmSim& arm : arms) {
    ArmMeasurement m;
    for (int i = 0; i < kArmDof; ++i) {
      m.q[i] = matter.getMobilizedBody(arm.joints[i]).getOneQ(s, 0);
      m.qd[i] = s.getU()[arm.u[i]];
    }
    arm.q = m.q;
    arm.qd = m.qd;
    if (arm.iface->parameters().friction_enabled)
      m.tau_friction = arm.iface->parameters().friction.torque(m.qd);
    m.tau_external = arm.tau_external;
    m.wrench_external_in_base = arm.wrench_external_in_base;
    m.wrench_external_in_hand = arm.wrench_external_in_hand;
    const Transform X_G_hand =
        matter.getMobilizedBody(arm.distal).getBodyTransform(s) * arm.X_sensor_hand;
    m.pose_base_hand = fromSimTK(~arm.X_world_base * X_G_hand);
    if (end_tick) {
      arm.iface->endTick(m);
      arm.ft_ready = arm.ft->update(arm.true_sensor_wrench);
    } else {
      arm.iface->reset(m);
      arm.ft_ready = false;
    }
    for (std::size_t k = 0; k < arm.fingers.size(); ++k) {
      FingerChannel& f = arm.fingers[k];
      const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
      f.state.position_rad = body.getOneQ(s, 0);
      f.state.velocity_rad_per_s = body.getOneU(s, 0);
      arm.finger_states[k] = f.state;
    }
  }
}

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
