// The avatar hands: the hand description (config/hands/<hand>.yaml), the end-effector's bodies
// below the wrist sensor (a welded palm, a driven pin body per finger channel and, with
// finger_couplings, one per coupled joint), the hand's contact spheres, and the finger servos
// and coupled joints' linkages that drive those bodies.
#include "station_world.h"

#include "avatar_telemanip/plant/hand_description.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

void FingerServoParameters::validate() const {
  auto require = [](bool ok, const std::string& name, double v, const std::string& range) {
    station_world::requireInRange(ok, "FingerServoParameters", name, v, range);
  };
  require(kp_nm_per_rad > 0.0 && kp_nm_per_rad <= 100.0, "kp_nm_per_rad", kp_nm_per_rad,
          "(0, 100] Nm/rad");
  require(ki_nm_per_rad_s >= 0.0 && ki_nm_per_rad_s <= 1000.0, "ki_nm_per_rad_s", ki_nm_per_rad_s,
          "[0, 1000] Nm/(rad s)");
  require(kd_nm_s_per_rad >= 0.0 && kd_nm_s_per_rad <= 10.0, "kd_nm_s_per_rad", kd_nm_s_per_rad,
          "[0, 10] Nms/rad");
  require(torque_constant_nm_per_a > 0.0 && torque_constant_nm_per_a <= 100.0,
          "torque_constant_nm_per_a", torque_constant_nm_per_a, "(0, 100] Nm/A");
  require(rotor_inertia_kg_m2 >= 1e-6 && rotor_inertia_kg_m2 <= 1.0, "rotor_inertia_kg_m2",
          rotor_inertia_kg_m2, "[1e-6, 1] kg m^2");
  require(stop_stiffness_nm_per_rad >= 0.0 && stop_stiffness_nm_per_rad <= 1000.0,
          "stop_stiffness_nm_per_rad", stop_stiffness_nm_per_rad, "[0, 1000] Nm/rad");
  require(coupling_stiffness_nm_per_rad > 0.0 && coupling_stiffness_nm_per_rad <= 1000.0,
          "coupling_stiffness_nm_per_rad", coupling_stiffness_nm_per_rad, "(0, 1000] Nm/rad");
  require(coupling_damping_nm_s_per_rad >= 0.0 && coupling_damping_nm_s_per_rad <= 10.0,
          "coupling_damping_nm_s_per_rad", coupling_damping_nm_s_per_rad, "[0, 10] Nms/rad");
  require(coupling_inertia_kg_m2 >= 1e-6 && coupling_inertia_kg_m2 <= 1.0, "coupling_inertia_kg_m2",
          coupling_inertia_kg_m2, "[1e-6, 1] kg m^2");
}

namespace station_world {

namespace {

/// A rotation that turns z onto `axis` (unit).
Eigen::Matrix3d zOnto(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized())
      .toRotationMatrix();
}

// ---------------------------------------------------------------- mass accumulation

struct MassAccumulator {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();    // [kg m]
  Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();  // [kg m^2] about frame origin

  static Eigen::Matrix3d shift(double m, const Eigen::Vector3d& c) {
    return m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
  void add(double m, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia_about_com) {
    mass += m;
    first_moment += m * com;
    inertia_origin += inertia_about_com + shift(m, com);
  }
  /// Adds a link's inertial placed at pose_frame_link.
  void addLink(const urdf::Link& link, const Eigen::Isometry3d& pose_frame_link) {
    if (!link.inertial || link.inertial->mass <= 0.0)
      return;
    const urdf::Inertial& in = *link.inertial;
    const Eigen::Isometry3d x = pose_frame_link * toEigen(in.origin);
    Eigen::Matrix3d i_local;
    i_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    add(in.mass, x.translation(), x.linear() * i_local * x.linear().transpose());
  }
  UrdfMassProperties result() const {
    UrdfMassProperties p;
    p.mass_kg = mass;
    if (mass > 0.0) {
      p.com_in_body = first_moment / mass;
      p.inertia_about_com = inertia_origin - shift(mass, p.com_in_body);
    }
    return p;
  }
  /// As result(), with a small mass where there is none: a massless part still needs a body.
  UrdfMassProperties bodyResult() const {
    UrdfMassProperties p = result();
    if (p.mass_kg <= 0.0) {
      p.mass_kg = 1e-3;
      p.inertia_about_com = 1e-8 * Eigen::Matrix3d::Identity();
    }
    return p;
  }
};

// ---------------------------------------------------------------- the hand description

/// An actuated channel of the hand file.
struct ChannelSpec {
  std::string name;
  double lower, upper, velocity, effort;
  std::vector<int> fingers;
  std::vector<int> brake_fingers;  // `brake_fingers` when given, else `fingers`
};

/// A coupled joint (`coupled` in the hand file): q = multiplier * q_channel + offset.
struct CouplingSpec {
  std::string channel_joint;  // full URDF joint name of its channel
  double multiplier = 1.0, offset = 0.0;
};

/// The hand file's channels keyed by their full URDF joint names (plant::HandDescription with
/// the arm's prefix).
struct HandDescription {
  std::map<std::string, ChannelSpec> channel_by_joint;    // full URDF joint name -> spec
  std::map<std::string, CouplingSpec> coupling_by_joint;  // full URDF joint name -> coupling
  std::vector<std::string> channel_order;
};

/// The channels of the side's hand from config/hands/<end_effector>.yaml (avatar; none when
/// the file does not exist); sp is the arm's URDF prefix.
HandDescription readHandDescription(const StationSimulatorConfig& config,
                                    int side,
                                    const std::string& sp) {
  HandDescription hand;
  if (config.kind != StationKind::kAvatar || config.end_effector[side].empty())
    return hand;
  const std::string hand_file =
      config.source_dir + "/config/hands/" + config.end_effector[side] + ".yaml";
  std::ifstream probe(hand_file);
  if (!probe)
    return hand;
  for (const HandChannelDescription& c : plant::readHandDescription(hand_file).channels) {
    ChannelSpec spec;
    spec.name = c.name;
    spec.lower = c.lower_rad;
    spec.upper = c.upper_rad;
    spec.velocity = c.velocity_rad_per_s;
    spec.effort = c.effort_nm;
    spec.fingers = c.fingers;
    spec.brake_fingers = c.brake_fingers;
    const std::string joint = sp + c.joint;
    hand.channel_by_joint[joint] = spec;
    hand.channel_order.push_back(joint);
    if (config.finger_couplings) {
      for (const HandCoupling& k : c.coupled) {
        CouplingSpec coupling;
        coupling.channel_joint = joint;
        coupling.multiplier = k.multiplier;
        coupling.offset = k.offset;
        hand.coupling_by_joint[sp + k.joint] = coupling;
      }
    }
  }
  return hand;
}

// ---------------------------------------------------------------- the end-effector's tree

/// A link below the sensor and the body it belongs to.
struct OwnedLink {
  urdf::LinkConstSharedPtr link;
  int owner;  // -1 the palm, else the index of its ChannelBuild
  Eigen::Isometry3d pose_owner_link;
};

/// A moving body of the end-effector: a channel's or a coupled joint's.
struct ChannelBuild {
  ChannelSpec spec;
  int parent_owner;
  Eigen::Isometry3d pose_parent_joint;  // joint frame in the parent owner's frame
  Eigen::Vector3d axis;                 // in the joint (= child link) frame
  MassAccumulator mass;
  std::string joint;     // full URDF joint name
  bool coupled = false;  // a coupled joint's body (not a channel)
  CouplingSpec coupling;
  int channel = -1;  // the build of its channel (itself for a channel)
};

struct EndEffectorTree {
  std::vector<OwnedLink> owned;
  std::vector<ChannelBuild> builds;
  std::map<std::string, int> build_of_joint;
};

// A coupling is simulated where it is a finger's own linkage: its joint lies below its
// channel's. The SVH's cross-finger couplings (palm_cup on the thumb's opposition, the index
// and ring spread on finger_spread) carry whole fingers on another finger's drive; they
// stay at zero as without couplings.
bool belowChannel(const std::vector<ChannelBuild>& all,
                  int owner,
                  const std::string& channel_joint) {
  for (int up = owner; up >= 0; up = all[static_cast<std::size_t>(up)].parent_owner)
    if (!all[static_cast<std::size_t>(up)].coupled &&
        all[static_cast<std::size_t>(up)].joint == channel_joint)
      return true;
  return false;
}

// Walks the subtree below the sensor: each link belongs to the palm (owner -1) or to the
// body of its nearest moving ancestor joint: a channel's joint, or with finger_couplings a
// coupled joint (a body of its own, coupled to its channel's below).
EndEffectorTree walkEndEffector(const urdf::ModelInterface& model,
                                const urdf::Link& sensor_link,
                                const HandDescription& hand) {
  EndEffectorTree tree;
  std::vector<OwnedLink>& owned = tree.owned;
  std::vector<ChannelBuild>& builds = tree.builds;
  std::vector<std::pair<urdf::LinkConstSharedPtr, std::pair<int, Eigen::Isometry3d>>> stack;
  for (const auto& child : sensor_link.child_links)
    stack.push_back(
        {child,
         {-1,
          toEigen(model.getLink(child->name)->parent_joint->parent_to_joint_origin_transform)}});
  while (!stack.empty()) {
    auto [link, owner_pose] = stack.back();
    stack.pop_back();
    owned.push_back({link, owner_pose.first, owner_pose.second});
    for (const auto& joint : link->child_joints) {
      urdf::LinkConstSharedPtr child = model.getLink(joint->child_link_name);
      const Eigen::Isometry3d pose_owner_joint =
          owner_pose.second * toEigen(joint->parent_to_joint_origin_transform);
      // A moving body of its own for the child: its links are owned by the new build.
      auto newBody = [&](ChannelBuild b) {
        b.joint = joint->name;
        b.parent_owner = owner_pose.first;
        b.pose_parent_joint = pose_owner_joint;
        b.axis = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z);
        tree.build_of_joint[joint->name] = static_cast<int>(builds.size());
        builds.push_back(b);
        stack.push_back(
            {child, {static_cast<int>(builds.size()) - 1, Eigen::Isometry3d::Identity()}});
      };
      auto it = hand.channel_by_joint.find(joint->name);
      if (it != hand.channel_by_joint.end()) {
        ChannelBuild b;
        b.spec = it->second;
        newBody(b);
      } else if (auto c = hand.coupling_by_joint.find(joint->name);
                 c != hand.coupling_by_joint.end() &&
                 belowChannel(builds, owner_pose.first, c->second.channel_joint)) {
        ChannelBuild b;
        b.coupled = true;
        b.coupling = c->second;
        b.spec = hand.channel_by_joint.at(c->second.channel_joint);
        newBody(b);
      } else {
        stack.push_back({child, {owner_pose.first, pose_owner_joint}});
      }
    }
  }
  return tree;
}

/// The build of each coupled body's channel; throws when a channel's joint is not in the tree.
void resolveChannels(EndEffectorTree& tree, const std::string& sp) {
  for (std::size_t b = 0; b < tree.builds.size(); ++b) {
    ChannelBuild& build = tree.builds[b];
    build.channel = static_cast<int>(b);
    if (build.coupled) {
      auto it = tree.build_of_joint.find(build.coupling.channel_joint);
      if (it == tree.build_of_joint.end() || tree.builds[it->second].coupled)
        throw std::invalid_argument("StationSimulator: hand channel joint '" +
                                    build.coupling.channel_joint + "' is not below " + sp +
                                    "ft_sensor in the URDF");
      build.channel = it->second;
    }
  }
}

/// Each build's mass and the palm's (the unmodelled load on the palm); end_effector takes the
/// mass properties of the whole end-effector in the sensor frame (fingers at zero).
MassAccumulator accumulateMasses(EndEffectorTree& tree,
                                 const StationSimulatorConfig::UnmodelledLoad& unmodelled,
                                 UrdfMassProperties& end_effector) {
  MassAccumulator palm_mass, total_mass;
  if (unmodelled.mass_kg > 0.0) {
    palm_mass.add(unmodelled.mass_kg, unmodelled.com_in_sensor_m, Eigen::Matrix3d::Zero());
    total_mass.add(unmodelled.mass_kg, unmodelled.com_in_sensor_m, Eigen::Matrix3d::Zero());
  }
  for (const OwnedLink& l : tree.owned) {
    if (l.owner < 0)
      palm_mass.addLink(*l.link, l.pose_owner_link);
    else
      tree.builds[l.owner].mass.addLink(*l.link, l.pose_owner_link);
  }
  std::vector<Eigen::Isometry3d> pose_sensor_owner(tree.builds.size());
  for (std::size_t b = 0; b < tree.builds.size(); ++b) {
    const int parent = tree.builds[b].parent_owner;
    pose_sensor_owner[b] =
        (parent < 0 ? Eigen::Isometry3d::Identity() : pose_sensor_owner[parent]) *
        tree.builds[b].pose_parent_joint;
  }
  for (const OwnedLink& l : tree.owned)
    total_mass.addLink(*l.link,
                       (l.owner < 0 ? Eigen::Isometry3d::Identity() : pose_sensor_owner[l.owner]) *
                           l.pose_owner_link);
  end_effector = total_mass.result();
  return palm_mass;
}

/// The end-effector's moving bodies and the channels they carry.
struct FingerBodies {
  std::vector<MobilizedBodyIndex> owner_body;  // by build
  std::vector<FingerChannel> ordered;          // the channels in the hand file's order
};

/// A pin body per build (channel or coupled joint) on its parent's body, the couplings, and the
/// channels in the hand file's order.
FingerBodies addFingerBodies(World& world,
                             ArmSim& arm,
                             const EndEffectorTree& tree,
                             const HandDescription& hand,
                             const std::string& sp) {
  const FingerServoParameters& servo = world.config.finger_servo;
  FingerBodies bodies;
  std::vector<MobilizedBodyIndex>& owner_body = bodies.owner_body;
  owner_body.resize(tree.builds.size());
  std::vector<FingerChannel> channel_of_build(tree.builds.size());
  for (std::size_t b = 0; b < tree.builds.size(); ++b) {
    const ChannelBuild& build = tree.builds[b];
    UrdfMassProperties mass = build.mass.bodyResult();
    // The drive's inertia reflected to the channel's joint; the linkage's to each coupled
    // joint.
    mass.inertia_about_com +=
        (build.coupled ? servo.coupling_inertia_kg_m2 : servo.rotor_inertia_kg_m2) *
        Eigen::Matrix3d::Identity();
    const MobilizedBodyIndex parent =
        build.parent_owner < 0 ? arm.distal : owner_body[build.parent_owner];
    Eigen::Isometry3d pose_parent_f = build.pose_parent_joint;
    pose_parent_f.linear() = pose_parent_f.linear() * zOnto(build.axis);
    Eigen::Isometry3d pose_body_m = Eigen::Isometry3d::Identity();
    pose_body_m.linear() = zOnto(build.axis);
    MobilizedBody::Pin pin(world.matter.updMobilizedBody(parent), toSimTK(pose_parent_f),
                           SimTK::Body::Rigid(toSimTK(mass)), toSimTK(pose_body_m));
    owner_body[b] = pin.getMobilizedBodyIndex();
    if (build.coupled) {
      pin.setDefaultAngle(build.coupling.offset);  // the channels start at 0
      continue;
    }
    FingerChannel f;
    f.name = build.spec.name;
    f.mobod = owner_body[b];
    f.lower = build.spec.lower;
    f.upper = build.spec.upper;
    f.velocity = build.spec.velocity;
    f.effort = build.spec.effort;
    f.fingers = build.spec.fingers;
    f.brake_fingers = build.spec.brake_fingers;
    f.thumb = std::find(f.fingers.begin(), f.fingers.end(), 0) != f.fingers.end();
    channel_of_build[b] = f;
  }
  // The couplings (held by the force element's elastic linkages).
  for (std::size_t b = 0; b < tree.builds.size(); ++b) {
    const ChannelBuild& build = tree.builds[b];
    if (!build.coupled)
      continue;
    arm.coupled.push_back({build.joint, owner_body[b],
                           owner_body[static_cast<std::size_t>(build.channel)],
                           build.coupling.multiplier, build.coupling.offset});
  }
  for (const std::string& joint : hand.channel_order) {
    auto it = tree.build_of_joint.find(joint);
    if (it == tree.build_of_joint.end())
      throw std::invalid_argument("StationSimulator: hand channel joint '" + joint +
                                  "' is not below " + sp + "ft_sensor in the URDF");
    bodies.ordered.push_back(channel_of_build[it->second]);
  }
  return bodies;
}

/// Contact surfaces of the end-effector (palm boxes and cylinders, finger tips).
void addHandSurfaces(World& world,
                     int side,
                     const EndEffectorTree& tree,
                     const FingerBodies& bodies,
                     SimTK::ContactCliqueId clique,
                     const SimTK::ContactMaterial& material) {
  const std::vector<OwnedLink>& owned = tree.owned;
  const std::vector<ChannelBuild>& builds = tree.builds;
  SurfaceRole palm_role;
  palm_role.part = Part::kPalm;
  palm_role.side = side;
  std::vector<SphereShape> spheres;
  for (const OwnedLink& l : owned) {
    // A finger body touches with the tip of its most distal phalanx only (with the
    // couplings: the most distal of its channel's bodies).
    const bool palm_link = l.owner < 0;
    bool distal_in_owner = true;
    for (const auto& child : l.link->child_links)
      for (const OwnedLink& other : owned)
        if (other.link == child && other.owner >= 0 && l.owner >= 0 &&
            builds[other.owner].channel == builds[l.owner].channel)
          distal_in_owner = false;
    if (!palm_link && !distal_in_owner)
      continue;
    spheres.clear();
    collisionSpheres(*l.link, l.pose_owner_link, !palm_link, spheres);
    for (const SphereShape& sph : spheres) {
      if (palm_link) {
        world.addContactSphere(world.arms[side].distal, sph.centre, sph.radius, clique, palm_role,
                               material);
      } else {
        SurfaceRole role;
        role.part = Part::kFinger;
        role.side = side;
        role.thumb =
            builds[l.owner].spec.fingers.size() == 1 && builds[l.owner].spec.fingers[0] == 0;
        // channel index in reporting order
        const MobilizedBodyIndex channel_body =
            bodies.owner_body[static_cast<std::size_t>(builds[l.owner].channel)];
        for (std::size_t k = 0; k < bodies.ordered.size(); ++k)
          if (bodies.ordered[k].mobod == channel_body)
            role.finger = static_cast<int>(k);
        world.addContactSphere(bodies.owner_body[l.owner], sph.centre, sph.radius, clique, role,
                               material);
      }
    }
  }
}

}  // namespace

// ---------------------------------------------------------------- building the end-effector

void World::addEndEffector(int side,
                           const urdf::ModelInterface& model,
                           SimTK::ContactCliqueId clique,
                           const SimTK::ContactMaterial& material) {
  ArmSim& arm = arms[side];
  const std::string sp = armPrefix(side);
  urdf::LinkConstSharedPtr sensor_link = model.getLink(sp + "ft_sensor");
  if (!sensor_link)
    throw std::invalid_argument("StationSimulator: no link " + sp + "ft_sensor");
  arm.X_sensor_hand = toSimTK(poseInAncestor(model, sp + "ft_sensor", sp + "hand"));

  const HandDescription hand = readHandDescription(config, side, sp);
  EndEffectorTree tree = walkEndEffector(model, *sensor_link, hand);
  resolveChannels(tree, sp);
  const MassAccumulator palm_mass =
      accumulateMasses(tree, config.unmodelled_load[side], arm.end_effector);
  SimTK::Body::Rigid palm_body(toSimTK(palm_mass.bodyResult()));
  MobilizedBody::Weld distal(matter.updMobilizedBody(arm.sensor_body), arm.X_sensorbody_sensor,
                             palm_body, Transform());
  arm.distal = distal.getMobilizedBodyIndex();

  const FingerBodies bodies = addFingerBodies(*this, arm, tree, hand, sp);
  if (withContact())
    addHandSurfaces(*this, side, tree, bodies, clique, material);
  arm.fingers = bodies.ordered;
  for (const FingerChannel& f : arm.fingers) {
    arm.finger_names.push_back(f.name);
    arm.finger_fingers.push_back(f.brake_fingers);
  }
  arm.finger_states.resize(arm.fingers.size());
}

void World::preloadFingerServos(const State& s) {
  // The finger servos start holding their fingers' weight (their integrators preloaded), so the
  // hand's centre of mass is where the configured load says from the first tick on.
  body_forces.setToZero();
  const Vec3 g = toVec3(gravity);
  for (SimTK::MobilizedBodyIndex b(1); b < matter.getNumBodies(); ++b) {
    const MobilizedBody& body = matter.getMobilizedBody(b);
    const SimTK::MassProperties& mp = body.getBodyMassProperties(s);
    body.applyForceToBodyPoint(s, mp.getMassCenter(), mp.getMass() * g, body_forces);
  }
  matter.multiplyBySystemJacobianTranspose(s, body_forces, generalized);
  for (ArmSim& arm : arms)
    for (FingerChannel& f : arm.fingers)
      f.integral = std::max(-f.effort, std::min(f.effort, -generalized[f.u_index]));
}

// ---------------------------------------------------------------- the finger servos

double FingerChannel::servoTorque(const FingerServoParameters& servo, double q, double u) const {
  const double tau = servo.kp_nm_per_rad * (setpoint - q) + integral - servo.kd_nm_s_per_rad * u;
  return std::max(-effort, std::min(effort, tau));
}

void FingerChannel::advanceServo(const FingerServoParameters& servo) {
  const double max_step = velocity * kControlPeriodS;
  setpoint += std::max(-max_step, std::min(max_step, target - setpoint));
  integral += servo.ki_nm_per_rad_s * (setpoint - state.position_rad) * kControlPeriodS;
  integral = std::max(-effort, std::min(effort, integral));
}

void World::applyFingerForces(const State& s,
                              const ArmSim& arm,
                              SimTK::Vector& mobility_forces) const {
  const FingerServoParameters& servo = config.finger_servo;
  for (const FingerChannel& f : arm.fingers) {
    const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
    const double q = body.getOneQ(s, 0);
    const double u = body.getOneU(s, 0);
    double tau = f.servoTorque(servo, q, u);
    tau += stopTorque(q, u, f.lower, f.upper, servo.stop_stiffness_nm_per_rad, 0.0);
    body.applyOneMobilityForce(s, 0, tau, mobility_forces);
  }
  // The linkages of the coupled joints, elastic: energy k/2 e^2 with e = q_c - m q_ch - c;
  // the channel's joint carries m times the reaction (its drive feels the finger's load).
  for (const ArmSim::Coupled& c : arm.coupled) {
    const MobilizedBody& body = matter.getMobilizedBody(c.body);
    const MobilizedBody& channel = matter.getMobilizedBody(c.channel_body);
    const double e = body.getOneQ(s, 0) - c.multiplier * channel.getOneQ(s, 0) - c.offset;
    const double ed = body.getOneU(s, 0) - c.multiplier * channel.getOneU(s, 0);
    const double tau =
        -servo.coupling_stiffness_nm_per_rad * e - servo.coupling_damping_nm_s_per_rad * ed;
    body.applyOneMobilityForce(s, 0, tau, mobility_forces);
    channel.applyOneMobilityForce(s, 0, -c.multiplier * tau, mobility_forces);
  }
}

void World::measureFingerServos(const State& s, ArmSim& arm) {
  const FingerServoParameters& servo = config.finger_servo;
  for (FingerChannel& f : arm.fingers) {
    const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
    const double q = body.getOneQ(s, 0), u = body.getOneU(s, 0);
    const double tau = f.servoTorque(servo, q, u);
    f.state.target_rad = f.target;
    f.state.effort_nm = tau;
    f.state.current_a = tau / servo.torque_constant_nm_per_a;
  }
}

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
