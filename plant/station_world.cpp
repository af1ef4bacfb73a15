// Building the station's Simbody world: gravity, the table, each arm with its end-effector, the
// human's hands, the objects and the force element, then the initial state and the integrator.
// build() takes the steps in the order that numbers Simbody's bodies, forces and surfaces.
#include "station_world.h"

#include <stdexcept>

namespace avatar_telemanip {
namespace plant {
namespace station_world {

Eigen::Isometry3d poseInAncestor(const urdf::ModelInterface& model,
                                 const std::string& ancestor,
                                 const std::string& link) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  std::string name = link;
  while (name != ancestor) {
    urdf::LinkConstSharedPtr l = model.getLink(name);
    if (!l)
      throw std::invalid_argument("StationSimulator: URDF has no link '" + name + "'");
    if (!l->parent_joint)
      throw std::invalid_argument("StationSimulator: link '" + link + "' is not below '" +
                                  ancestor + "'");
    x = toEigen(l->parent_joint->parent_to_joint_origin_transform) * x;
    name = l->parent_joint->parent_link_name;
  }
  return x;
}

void World::build() {
  config.validate();
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(config.urdf_xml);
  if (!model)
    throw std::invalid_argument("StationSimulator: the URDF does not parse");
  addGravity();
  X_world_torso = poseInAncestor(*model, model->getRoot()->name, config.station + "/torso");
  const SimTK::ContactMaterial material = stationMaterial(config.contact);
  contact.setTransitionVelocity(config.contact.transition_velocity_m_per_s);
  if (withContact() && config.table_enabled)
    addTable(material);
  for (int side = 0; side < kNumSides; ++side)
    addArm(side, *model, material);
  human = SimulatedHuman(config.human);
  addObjects();
  addStationForces();

  // The initial state: every body where the configuration puts it.
  system.realizeTopology();
  State state = system.getDefaultState();
  system.realizeModel(state);
  resolveSurfaceRoles();
  setHomeJoints(state);
  system.realize(state, Stage::Position);
  placeHumanHands(state);
  placeObjects(state);
  allocateWorkSpace(state);
  createIntegrator(state);
  startMeasuring();
}

std::string World::armPrefix(int side) const {
  return config.station + "/" + toString(static_cast<Side>(side)) + "/";
}

bool World::withContact() const {
  return config.kind == StationKind::kAvatar && config.contact.enabled;
}

void World::addGravity() {
  gravity = Eigen::Vector3d(0, 0, -config.gravity_m_per_s2);
  if (config.gravity_m_per_s2 > 0.0)
    SimTK::Force::Gravity(forces, matter, SimTK::UnitVec3(0, 0, -1), config.gravity_m_per_s2);
}

void World::addArm(int side,
                   const urdf::ModelInterface& model,
                   const SimTK::ContactMaterial& material) {
  const UrdfChain chain = addArmChain(side);
  // One clique per robot: its hand and its lower arm do not touch each other.
  const SimTK::ContactCliqueId clique = SimTK::ContactSurface::createNewContactClique();
  addEndEffector(side, model, clique, material);
  if (withContact())
    addArmLinkSurfaces(side, model, chain, clique, material);
  if (config.kind == StationKind::kOperator && config.human_attached)
    addHumanHand(side);
}

UrdfChain World::addArmChain(int side) {
  ArmSim& arm = arms[side];
  const std::string sp = armPrefix(side);
  UrdfChain chain = parseUrdfChain(config.urdf_xml, sp + "link0", sp + "ft_sensor");
  if (chain.dof() != kArmDof)
    throw std::invalid_argument("StationSimulator: the chain " + sp + "link0 -> " + sp +
                                "ft_sensor has " + std::to_string(chain.dof()) +
                                " movable joints, expected 7");
  arm.X_world_base = toSimTK(chain.pose_root_base);
  arm.chain = buildChainInMatter(matter, matter.Ground(), arm.X_world_base, chain);
  arm.joints = arm.chain.mobilizers;
  arm.sensor_body = arm.chain.tip_body;
  arm.X_sensorbody_sensor = arm.chain.tip_frame;
  for (int i = 0; i < kArmDof; ++i) {
    arm.X_BM.push_back(matter.getMobilizedBody(arm.joints[i]).getDefaultOutboardFrame());
    arm.link_bodies_for_gravity.push_back(arm.joints[i]);
    arm.limit_lo[i] = chain.joints[i].description.lower;
    arm.limit_hi[i] = chain.joints[i].description.upper;
  }
  arm.iface = std::make_unique<ArmInterface>(config.arm[side]);
  arm.ft = std::make_unique<FtSensorModel>(config.ft[side]);
  return chain;
}

void World::addHumanHand(int side) {
  const SimulatedHumanParameters& hp = config.human;
  SimTK::Body::Rigid body(SimTK::MassProperties(hp.hand_mass_kg, Vec3(0),
                                                SimTK::Inertia(hp.hand_rotational_inertia_kg_m2)));
  MobilizedBody::Free free(matter.Ground(), Transform(), body, Transform());
  arms[side].human = free.getMobilizedBodyIndex();
}

void World::setHomeJoints(State& state) {
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    for (int i = 0; i < kArmDof; ++i) {
      const MobilizedBody& joint = matter.getMobilizedBody(arm.joints[i]);
      joint.setOneQ(state, 0, config.home_q[side][i]);
      arm.u.push_back(joint.getFirstUIndex(state));
    }
    for (FingerChannel& f : arm.fingers)
      f.u_index = matter.getMobilizedBody(f.mobod).getFirstUIndex(state);
  }
}

std::array<Transform, kNumSides> World::gloveHandTransforms(const State& state) const {
  std::array<Transform, kNumSides> X_G_glove_hand;
  for (int side = 0; side < kNumSides; ++side)
    X_G_glove_hand[side] = matter.getMobilizedBody(arms[side].distal).getBodyTransform(state) *
                           arms[side].X_sensor_hand;
  return X_G_glove_hand;
}

void World::placeHumanHands(State& state) {
  const std::array<Transform, kNumSides> X_G_glove_hand = gloveHandTransforms(state);
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    if (arm.human.isValid()) {
      matter.getMobilizedBody(arm.human).setQToFitTransform(state, X_G_glove_hand[side]);
      arm.intended.pose = fromSimTK(X_G_glove_hand[side]);
    }
  }
}

void World::allocateWorkSpace(const State& state) {
  body_forces.resize(matter.getNumBodies());
  reactions.resize(matter.getNumBodies());
  mobility_forces.resize(state.getNU());
  residual.resize(state.getNU());
  generalized.resize(state.getNU());
  unit.resize(state.getNU());
  mass_column.resize(state.getNU());
}

void World::createIntegrator(const State& state) {
  if (config.integrator == StationSimulatorConfig::Integrator::kSemiExplicitEuler) {
    integrator = std::make_unique<SimTK::SemiExplicitEulerIntegrator>(system, kControlPeriodS);
  } else {
    auto integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system);
    integ->setAccuracy(config.integrator_accuracy);
    integ->setMaximumStepSize(kControlPeriodS);
    integrator = std::move(integ);
  }
  integrator->setAllowInterpolation(false);
  integrator->setReturnEveryInternalStep(false);
  integrator->initialize(state);
}

void World::startMeasuring() {
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    if (config.arm_load_from_end_effector)
      arm.iface->setLoad(arm.end_effector.mass_kg, arm.end_effector.com_in_body);
  }
  const State& s = integrator->getState();
  system.realize(s, Stage::Acceleration);
  preloadFingerServos(s);
  measureKinematics(s, false);
  measureDynamics(s);
}

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
