// The force element of the station's actors: the arms' motors, friction and joint stops, the
// finger servos and couplings, the simulated human, and the grasp welds. Simbody calls it at
// every dynamics evaluation; it applies the inputs held over the step.
#include "station_world.h"

namespace avatar_telemanip {
namespace plant {
namespace station_world {

namespace {

constexpr double kArmStopStiffness = 2000.0;  // [Nm/rad] hard stop beyond the joint range
constexpr double kArmStopDamping = 5.0;       // [Nms/rad] while moving into the stop

SimulatedHuman::Kinematics kinematicsOf(const MobilizedBody& body,
                                        const State& s,
                                        const Transform& X_B_frame) {
  SimulatedHuman::Kinematics k;
  const Transform X_G = body.getBodyTransform(s) * X_B_frame;
  k.pose.linear() = toEigen(X_G.R());
  k.pose.translation() = toEigen(X_G.p());
  k.linear_velocity = toEigen(body.findStationVelocityInGround(s, X_B_frame.p()));
  k.angular_velocity = toEigen(body.getBodyAngularVelocity(s));
  return k;
}

/// The arm's motor torques held over the step, less the joint friction, with the joint stops.
void applyArmJointTorques(const World& sim,
                          const ArmSim& arm,
                          const State& s,
                          SimTK::Vector& mobility_forces) {
  const ArmInterfaceParameters& p = arm.iface->parameters();
  Vector7d qd;
  for (int i = 0; i < kArmDof; ++i)
    qd[i] = s.getU()[arm.u[i]];
  Vector7d friction = Vector7d::Zero();
  if (p.friction_enabled)
    friction = p.friction.torque(qd);
  for (int i = 0; i < kArmDof; ++i) {
    const MobilizedBody& joint = sim.matter.getMobilizedBody(arm.joints[i]);
    const double q = joint.getOneQ(s, 0);
    const double tau =
        arm.tau_motor[i] - friction[i] +
        stopTorque(q, qd[i], arm.limit_lo[i], arm.limit_hi[i], kArmStopStiffness, kArmStopDamping);
    joint.applyOneMobilityForce(s, 0, tau, mobility_forces);
  }
}

/// The human's arm moves its hand toward the intended motion; the hand holds the glove through
/// the coupling's spring, which acts on both.
void applyHumanForces(const World& sim,
                      const ArmSim& arm,
                      const State& s,
                      SimTK::Vector_<SpatialVec>& body_forces) {
  const MobilizedBody& hand = sim.matter.getMobilizedBody(arm.human);
  const MobilizedBody& glove = sim.matter.getMobilizedBody(arm.distal);
  const SimulatedHuman::Kinematics h = kinematicsOf(hand, s, Transform());
  const SimulatedHuman::Kinematics g = kinematicsOf(glove, s, arm.X_sensor_hand);
  const Vector6d w_arm = sim.human.armWrench(h, arm.intended, sim.gravity);
  const Vector6d w_coupling = sim.human.couplingWrench(h, g);
  hand.applyBodyForce(s,
                      SpatialVec(toVec3(w_arm.tail<3>() + w_coupling.tail<3>()),
                                 toVec3(w_arm.head<3>() + w_coupling.head<3>())),
                      body_forces);
  glove.applyForceToBodyPoint(s, arm.X_sensor_hand.p(), toVec3(-w_coupling.head<3>()), body_forces);
  glove.applyBodyTorque(s, toVec3(-w_coupling.tail<3>()), body_forces);
}

class StationForces : public SimTK::Force::Custom::Implementation {
 public:
  explicit StationForces(const World* sim) : sim_(sim) {}

  void calcForce(const State& s,
                 SimTK::Vector_<SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>&,
                 SimTK::Vector& mobility_forces) const override {
    const World& sim = *sim_;
    ++sim.force_evaluations;
    for (int side = 0; side < kNumSides; ++side) {
      const ArmSim& arm = sim.arms[side];
      applyArmJointTorques(sim, arm, s, mobility_forces);
      sim.applyFingerForces(s, arm, mobility_forces);
      if (arm.human.isValid())
        applyHumanForces(sim, arm, s, body_forces);
    }
    sim.applyGraspWelds(s, body_forces);
  }
  SimTK::Real calcPotentialEnergy(const State&) const override { return 0.0; }

 private:
  const World* sim_;
};

}  // namespace

double stopTorque(double q, double u, double lo, double hi, double k, double d) {
  if (q < lo)
    return k * (lo - q) - (u < 0.0 ? d * u : 0.0);
  if (q > hi)
    return k * (hi - q) - (u > 0.0 ? d * u : 0.0);
  return 0.0;
}

void World::addStationForces() {
  SimTK::Force::Custom(forces, new StationForces(this));
}

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
