// StationSimulator's public interface over the Simbody world of station_world.h.
#include "avatar_telemanip/plant/station_simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "station_world.h"

namespace avatar_telemanip {
namespace plant {

using station_world::ArmSim;
using station_world::FingerChannel;
using station_world::Grasp;
using station_world::MobilizedBody;
using station_world::Part;
using station_world::SpatialVec;
using station_world::Stage;
using station_world::State;
using station_world::SurfaceRole;
using station_world::toEigen;
using station_world::Transform;
using station_world::Vec3;
using station_world::World;

struct StationSimulator::Impl : World {
  using World::World;
};

StationSimulator::StationSimulator(const StationSimulatorConfig& config)
    : impl_(std::make_unique<Impl>(config)) {
  impl_->build();
}

StationSimulator::~StationSimulator() = default;

const StationSimulatorConfig& StationSimulator::config() const {
  return impl_->config;
}

ArmInterface& StationSimulator::arm(Side side) {
  return *impl_->arms[static_cast<int>(side)].iface;
}

bool StationSimulator::setFingerTargets(Side side,
                                        const Eigen::Ref<const Eigen::VectorXd>& targets) {
  ArmSim& arm = impl_->arms[static_cast<int>(side)];
  if (targets.size() != static_cast<Eigen::Index>(arm.fingers.size()) || !targets.allFinite())
    return false;
  for (std::size_t k = 0; k < arm.fingers.size(); ++k) {
    FingerChannel& f = arm.fingers[k];
    f.target = std::max(f.lower, std::min(f.upper, targets[static_cast<Eigen::Index>(k)]));
  }
  return true;
}

void StationSimulator::setGloveBrakes(Side side, const std::array<bool, kNumFingers>& brakes) {
  impl_->arms[static_cast<int>(side)].brakes = brakes;
}

void StationSimulator::setScenario(const Scenario* scenario, double start_time_s) {
  if (!std::isfinite(start_time_s))
    throw std::invalid_argument("StationSimulator::setScenario: start_time_s is not finite");
  impl_->scenario = scenario;
  impl_->scenario_start_s = start_time_s;
}

void StationSimulator::step() {
  Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  const double t = sim.tick * kControlPeriodS;
  // 1. The robots turn the commands of this tick into motor torques.
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    Matrix7d mass;
    const Matrix7d* mass_ptr = nullptr;
    if (arm.iface->braking()) {
      sim.computeMassMatrix(s, side, mass);
      mass_ptr = &mass;
    }
    arm.tau_motor = arm.iface->beginTick(arm.q, arm.qd, arm.gravity_model, mass_ptr);
    for (FingerChannel& f : arm.fingers)
      f.advanceServo(sim.config.finger_servo);
    // 2. The operator's intention for this tick.
    if (arm.human.isValid() && sim.scenario != nullptr) {
      const IntendedHand intended =
          sim.scenario->sample(static_cast<Side>(side), t - sim.scenario_start_s);
      if (intended.scripted) {
        arm.intended.pose = sim.X_world_torso * intended.pose_torso_hand;
        arm.intended.linear_velocity =
            sim.X_world_torso.linear() * intended.linear_velocity_in_torso;
        arm.intended.angular_velocity =
            sim.X_world_torso.linear() * intended.angular_velocity_in_torso;
        sim.human.updateFingers(static_cast<Side>(side), intended.finger_closure, arm.brakes,
                                kControlPeriodS);
      }
    }
  }
  sim.updateGrasps(s);
  // 3. The dynamics of this tick (the inputs above changed, so the cached dynamics are stale):
  //    what the estimator and the sensors see; the integrator reuses this evaluation.
  sim.integrator->updAdvancedState().invalidateAllCacheAtOrAbove(Stage::Dynamics);
  sim.system.realize(sim.integrator->getAdvancedState(), Stage::Acceleration);
  sim.measureDynamics(sim.integrator->getAdvancedState());
  // 4. Physics for one tick.
  const double t_next = (sim.tick + 1) * kControlPeriodS;
  while (sim.integrator->getTime() < t_next - 1e-12) {
    const SimTK::Integrator::SuccessfulStepStatus status = sim.integrator->stepTo(t_next);
    if (status == SimTK::Integrator::EndOfSimulation)
      throw std::runtime_error("StationSimulator: the integrator ended the simulation");
  }
  ++sim.tick;
  const State& after = sim.integrator->getState();
  sim.system.realize(after, Stage::Velocity);
  // 5. The robots measure.
  sim.measureKinematics(after, true);
}

std::int64_t StationSimulator::tick() const {
  return impl_->tick;
}
double StationSimulator::timeS() const {
  return impl_->tick * kControlPeriodS;
}
const ArmState& StationSimulator::armState(Side side) const {
  return impl_->arms[static_cast<int>(side)].iface->state();
}
bool StationSimulator::ftSampleReady(Side side) const {
  return impl_->arms[static_cast<int>(side)].ft_ready;
}
const Vector6d& StationSimulator::ftSample(Side side) const {
  return impl_->arms[static_cast<int>(side)].ft->sample();
}
const FtSensorModel& StationSimulator::ftSensor(Side side) const {
  return *impl_->arms[static_cast<int>(side)].ft;
}
const std::vector<std::string>& StationSimulator::fingerChannelNames(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_names;
}
const std::vector<FingerChannelState>& StationSimulator::fingerChannels(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_states;
}
const std::vector<std::vector<int>>& StationSimulator::fingerChannelFingers(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_fingers;
}
GloveReadings StationSimulator::gloveReadings(Side side) const {
  return impl_->human.gloveReadings(side);
}
const SimulatedHuman& StationSimulator::human() const {
  return impl_->human;
}
const Vector6d& StationSimulator::trueSensorWrench(Side side) const {
  return impl_->arms[static_cast<int>(side)].true_sensor_wrench;
}
Eigen::Vector3d StationSimulator::handContactForceInWorld(Side side) const {
  return impl_->arms[static_cast<int>(side)].hand_contact_force;
}
Eigen::Vector3d StationSimulator::armLinkContactForceInWorld(Side side) const {
  return impl_->arms[static_cast<int>(side)].link_contact_force;
}
double StationSimulator::endEffectorMassKg(Side side) const {
  return impl_->arms[static_cast<int>(side)].end_effector.mass_kg;
}
Eigen::Vector3d StationSimulator::endEffectorComInSensor(Side side) const {
  return impl_->arms[static_cast<int>(side)].end_effector.com_in_body;
}
Eigen::Isometry3d StationSimulator::poseBaseHand(Side side) const {
  return armState(side).pose_base_hand;
}
Eigen::Isometry3d StationSimulator::poseBaseSensor(Side side) const {
  const ArmSim& arm = impl_->arms[static_cast<int>(side)];
  const State& s = impl_->integrator->getState();
  return fromSimTK(~arm.X_world_base *
                   impl_->matter.getMobilizedBody(arm.distal).getBodyTransform(s));
}
Eigen::Isometry3d StationSimulator::poseWorldBase(Side side) const {
  return fromSimTK(impl_->arms[static_cast<int>(side)].X_world_base);
}
Eigen::Isometry3d StationSimulator::poseWorldTorso() const {
  return impl_->X_world_torso;
}
Vector7d StationSimulator::jointAccelerations(Side side) const {
  return impl_->arms[static_cast<int>(side)].qdd;
}
Matrix7d StationSimulator::armMassMatrix(Side side) const {
  Matrix7d m;
  impl_->computeMassMatrix(impl_->integrator->getState(), static_cast<int>(side), m);
  return m;
}
std::vector<StationSimulator::ContactRecord> StationSimulator::activeContacts() const {
  std::vector<ContactRecord> out;
  const World& w = *impl_;
  if (w.tracker.getNumSurfaces() == 0)
    return out;
  const State& s = w.integrator->getState();
  w.system.realize(s, SimTK::Stage::Dynamics);
  const SimTK::ContactSnapshot& snapshot = w.tracker.getActiveContacts(s);
  const int n = w.contact.getNumContactForces(s);
  for (int i = 0; i < n; ++i) {
    const SimTK::ContactForce& cf = w.contact.getContactForce(s, i);
    const SimTK::Contact& c = snapshot.getContactById(cf.getContactId());
    ContactRecord r;
    r.first = w.surfaceName(w.roles[c.getSurface1()]);
    r.second = w.surfaceName(w.roles[c.getSurface2()]);
    r.force_on_first_world = -toEigen(cf.getForceOnSurface2()[1]);
    out.push_back(r);
  }
  return out;
}
std::string StationSimulator::contactSummary(double min_force_n) const {
  std::vector<std::pair<std::string, Eigen::Vector3d>> pairs;  // first-second, summed force
  for (const ContactRecord& r : activeContacts()) {
    const std::string key = r.first + "-" + r.second;
    auto it = std::find_if(
        pairs.begin(), pairs.end(),
        [&](const std::pair<std::string, Eigen::Vector3d>& p) { return p.first == key; });
    if (it == pairs.end())
      pairs.emplace_back(key, r.force_on_first_world);
    else
      it->second += r.force_on_first_world;
  }
  std::string out;
  for (const auto& p : pairs) {
    if (p.second.norm() < min_force_n)
      continue;
    char force[32];
    std::snprintf(force, sizeof(force), " %.1f N", p.second.norm());
    out += (out.empty() ? "" : ", ") + p.first + force;
  }
  return out.empty() ? std::string("none") : out;
}
int StationSimulator::contactSurfaceCount() const {
  return impl_->tracker.getNumSurfaces();
}
StationSimulator::IntegratorStatistics StationSimulator::integratorStatistics() const {
  IntegratorStatistics st;
  st.steps_taken = impl_->integrator->getNumStepsTaken();
  st.steps_attempted = impl_->integrator->getNumStepsAttempted();
  st.force_evaluations = impl_->force_evaluations;
  return st;
}
int StationSimulator::objectCount() const {
  return static_cast<int>(impl_->objects.size());
}
const std::string& StationSimulator::objectName(int index) const {
  return impl_->config.objects.at(static_cast<std::size_t>(index)).name;
}
Eigen::Isometry3d StationSimulator::objectPoseInWorld(int index) const {
  return fromSimTK(
      impl_->matter.getMobilizedBody(impl_->objects.at(static_cast<std::size_t>(index)))
          .getBodyTransform(impl_->integrator->getState()));
}
int StationSimulator::objectGraspedBy(int index) const {
  const Grasp& g = impl_->grasps.at(static_cast<std::size_t>(index));
  return g.active ? g.side : -1;
}
std::vector<StationSimulator::FingerTip> StationSimulator::fingerTipsInWorld(Side side) const {
  const Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  std::vector<FingerTip> tips;
  for (int i = 0; i < static_cast<int>(sim.roles.size()); ++i) {
    const SurfaceRole& role = sim.roles[static_cast<std::size_t>(i)];
    if (role.part != Part::kFinger || role.side != static_cast<int>(side))
      continue;
    const SimTK::ContactSurfaceIndex index(i);
    const SimTK::ContactGeometry& geometry = sim.tracker.getContactSurface(index).getShape();
    if (!SimTK::ContactGeometry::Sphere::isInstance(geometry))
      continue;
    const SimTK::MobilizedBody& body = sim.tracker.getMobilizedBody(index);
    const SimTK::Vec3 centre =
        body.getBodyTransform(s) * sim.tracker.getContactSurfaceTransform(index).p();
    FingerTip tip;
    tip.channel = role.finger;
    tip.thumb = role.thumb;
    tip.centre_world = Eigen::Vector3d(centre[0], centre[1], centre[2]);
    tip.radius_m = SimTK::ContactGeometry::Sphere::getAs(geometry).getRadius();
    tips.push_back(tip);
  }
  return tips;
}
std::vector<StationSimulator::CoupledJoint> StationSimulator::coupledJoints(Side side) const {
  const Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  std::vector<CoupledJoint> out;
  for (const auto& c : sim.arms[static_cast<int>(side)].coupled) {
    CoupledJoint j;
    j.name = c.name;
    j.q_rad = sim.matter.getMobilizedBody(c.body).getOneQ(s, SimTK::MobilizerQIndex(0));
    j.q_line_rad =
        c.multiplier *
            sim.matter.getMobilizedBody(c.channel_body).getOneQ(s, SimTK::MobilizerQIndex(0)) +
        c.offset;
    out.push_back(j);
  }
  return out;
}
Eigen::Isometry3d StationSimulator::humanHandPoseInWorld(Side side) const {
  const ArmSim& arm = impl_->arms[static_cast<int>(side)];
  if (!arm.human.isValid())
    return Eigen::Isometry3d::Identity();
  return fromSimTK(
      impl_->matter.getMobilizedBody(arm.human).getBodyTransform(impl_->integrator->getState()));
}

void StationSimulator::setObjectPoseInWorld(int index,
                                            const Eigen::Isometry3d& pose,
                                            const Vector6d& velocity_world) {
  if (!pose.matrix().allFinite() || !velocity_world.allFinite())
    throw std::invalid_argument(
        "StationSimulator::setObjectPoseInWorld: non-finite pose or velocity");
  Impl& sim = *impl_;
  const WorldObject& object = sim.config.objects.at(static_cast<std::size_t>(index));
  if (object.fixed)
    throw std::invalid_argument("StationSimulator::setObjectPoseInWorld: '" + object.name +
                                "' is fixed where the world was built");
  State& s = sim.integrator->updAdvancedState();
  const MobilizedBody& body =
      sim.matter.getMobilizedBody(sim.objects.at(static_cast<std::size_t>(index)));
  body.setQToFitTransform(s, toSimTK(pose));
  body.setUToFitVelocity(s,
                         SpatialVec(Vec3(velocity_world[3], velocity_world[4], velocity_world[5]),
                                    Vec3(velocity_world[0], velocity_world[1], velocity_world[2])));
  sim.integrator->reinitialize(Stage::Position, false);
  sim.system.realize(sim.integrator->getState(), Stage::Acceleration);
  sim.measureKinematics(sim.integrator->getState(), false);
  sim.measureDynamics(sim.integrator->getState());
}

void StationSimulator::resetArms(const std::array<Vector7d, kNumSides>& q) {
  Impl& sim = *impl_;
  State& s = sim.integrator->updAdvancedState();
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    for (int i = 0; i < kArmDof; ++i) {
      const MobilizedBody& joint = sim.matter.getMobilizedBody(arm.joints[i]);
      joint.setOneQ(s, 0, q[side][i]);
      joint.setOneU(s, 0, 0.0);
    }
    arm.tau_motor.setZero();
  }
  sim.system.realize(s, Stage::Position);
  const std::array<Transform, kNumSides> X_G_glove_hand = sim.gloveHandTransforms(s);
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    if (arm.human.isValid()) {
      const MobilizedBody& hand = sim.matter.getMobilizedBody(arm.human);
      hand.setQToFitTransform(s, X_G_glove_hand[side]);
      hand.setUToFitVelocity(s, SpatialVec(Vec3(0), Vec3(0)));
      arm.intended = SimulatedHuman::Kinematics();
      arm.intended.pose = fromSimTK(X_G_glove_hand[side]);
    }
  }
  sim.integrator->reinitialize(Stage::Position, false);
  const State& after = sim.integrator->getState();
  sim.system.realize(after, Stage::Acceleration);
  sim.measureKinematics(after, false);
  sim.measureDynamics(after);
  for (int side = 0; side < kNumSides; ++side)
    sim.arms[side].ft->reset();
}

}  // namespace plant
}  // namespace avatar_telemanip
