// The Simbody world behind StationSimulator (private to plant/): the records of the arms, finger
// channels, grasps and contact surfaces, and the World that owns the Simbody system. Its parts
// live in the files of their concept:
//  - station_world.cpp: building the world, one step per function;
//  - hand_model.cpp: the hand description, the end-effector's bodies and the finger servos;
//  - contact_surfaces.cpp: contact spheres, materials, surface roles and the forces by role;
//  - world_objects.cpp: the objects' defaults, their placement and their bodies;
//  - grasp_weld.cpp: the soft weld that holds a grasped object;
//  - station_forces.cpp: the force element of the station's actors;
//  - station_measurements.cpp: what the robots' estimators and sensors see;
//  - station_config.cpp: the station file and the configuration's checks.
// The order in which these add bodies, forces and contact surfaces to Simbody numbers them, and
// so fixes the trajectory: build() keeps it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Simbody.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/plant/urdf_chain.h"

namespace avatar_telemanip {
namespace plant {
namespace station_world {

using SimTK::MobilizedBody;
using SimTK::MobilizedBodyIndex;
using SimTK::SpatialVec;
using SimTK::Stage;
using SimTK::State;
using SimTK::Transform;
using SimTK::Vec3;

// ---------------------------------------------------------------- small conversions

inline Vec3 toVec3(const Eigen::Vector3d& v) {
  return Vec3(v[0], v[1], v[2]);
}
inline Eigen::Vector3d toEigen(const Vec3& v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}
inline Eigen::Matrix3d toEigen(const SimTK::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      m(i, j) = r[i][j];
  return m;
}
inline Eigen::Isometry3d toEigen(const urdf::Pose& pose) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  x.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return x;
}

/// Pose of `link` in `ancestor` with every joint at zero; throws if not below it.
Eigen::Isometry3d poseInAncestor(const urdf::ModelInterface& model,
                                 const std::string& ancestor,
                                 const std::string& link);

/// A YAML file; throws std::invalid_argument naming the file when it cannot be read.
YAML::Node loadYaml(const std::string& path);

/// A parameter check: unless ok, throws std::invalid_argument "<owner>.<name> = <value> outside
/// <range>".
void requireInRange(bool ok,
                    const char* owner,
                    const std::string& name,
                    double value,
                    const std::string& range);

/// A joint stop: a spring of stiffness k beyond [lo, hi], damped by d while moving into it [Nm].
double stopTorque(double q, double u, double lo, double hi, double k, double d);

// ---------------------------------------------------------------- contact surfaces

enum class Part { kNone, kArmLink, kPalm, kFinger, kObject, kTable };

/// What a contact surface belongs to (by ContactSurfaceIndex).
struct SurfaceRole {
  Part part = Part::kNone;
  int side = -1;    // arm owner
  int finger = -1;  // channel index
  bool thumb = false;
  int object = -1;
  int link = -1;  // arm link number (5, 6, 7; 8 for the sensor mount)
};

struct SphereShape {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // [m] in the body frame
  double radius = 0.0;                               // [m]
};

/// Spheres standing for a link's URDF collision shapes (placed at pose_body_link). With
/// tip_only, a cylinder gives only its sphere at the +z end (finger tips).
void collisionSpheres(const urdf::Link& link,
                      const Eigen::Isometry3d& pose_body_link,
                      bool tip_only,
                      std::vector<SphereShape>& out);

/// The station's Hunt-Crossley material (hands, arms, table).
SimTK::ContactMaterial stationMaterial(const ContactParameters& cp);
/// An object's material: its own values where it gives them, else the station's.
SimTK::ContactMaterial objectMaterial(const WorldObject& object, const ContactParameters& cp);

// ---------------------------------------------------------------- arms, fingers, grasps

struct FingerChannel {
  std::string name;
  MobilizedBodyIndex mobod;
  SimTK::UIndex u_index;
  double lower = 0.0, upper = 0.0;  // [rad]
  double velocity = 1.0;            // [rad/s]
  double effort = 1.0;              // [Nm]
  std::vector<int> fingers;         // the finger(s) the channel moves
  std::vector<int> brake_fingers;   // the glove brake(s) its current drives
  bool thumb = false;
  double target = 0.0;    // commanded [rad]
  double setpoint = 0.0;  // rate-limited toward target [rad]
  double integral = 0.0;  // ki * int(setpoint - q) dt [Nm], within +-effort
  FingerChannelState state;

  /// The servo's drive torque at q [rad], u [rad/s]: PID on setpoint - q, within +-effort [Nm].
  double servoTorque(const FingerServoParameters& servo, double q, double u) const;
  /// One tick of the servo's inputs: the setpoint moves toward the target at the channel's
  /// velocity limit, the integral takes the error of the last measured position.
  void advanceServo(const FingerServoParameters& servo);
};

struct Grasp {
  bool active = false;
  int side = -1;
  Transform X_palm_object;
  int low_contact_ticks = 0;
  double stiffness = 0.0, damping = 0.0;  // [N/m], [Ns/m]
  // Per principal axis of the object (its frame's axes): the stiffness of the largest inertia
  // at grasp_frequency_hz on every axis, and on each axis the damping of grasp_damping_ratio for
  // that axis' own inertia. The damping of the largest inertia on every axis made a slender
  // object's step unstable about its long axis (the bar: 27 times its axial inertia, c dt / I = 6
  // on the 1 ms semi-explicit step; NaN within ticks of the grasp).
  Vec3 rot_stiffness{0.0}, rot_damping{0.0};  // [Nm/rad], [Nms/rad]
};

/// The weld's spring and damper for an object (released).
Grasp graspFor(const WorldObject& object, const ContactParameters& cp);

struct ArmSim {
  MatterChain chain;
  std::vector<MobilizedBodyIndex> joints;  // 7
  std::vector<SimTK::UIndex> u;            // 7
  std::vector<Transform> X_BM;             // joint frame on each moving body
  std::vector<MobilizedBodyIndex> link_bodies_for_gravity;
  MobilizedBodyIndex sensor_body;  // link7 body, carries the sensor frame
  Transform X_sensorbody_sensor;
  MobilizedBodyIndex distal;  // end-effector, frame = sensor frame
  Transform X_sensor_hand;
  Transform X_world_base;
  std::unique_ptr<ArmInterface> iface;
  std::unique_ptr<FtSensorModel> ft;
  Vector7d tau_motor = Vector7d::Zero();      // held over the step
  Vector7d gravity_model = Vector7d::Zero();  // at the current state
  Vector7d q = Vector7d::Zero(), qd = Vector7d::Zero();
  Vector6d true_sensor_wrench = Vector6d::Zero();
  Vector7d tau_external = Vector7d::Zero();  // estimate of the last dynamics
  Vector7d qdd = Vector7d::Zero();           // [rad/s^2] of the last dynamics
  Vector6d wrench_external_in_base = Vector6d::Zero();
  Vector6d wrench_external_in_hand = Vector6d::Zero();
  bool ft_ready = false;
  UrdfMassProperties end_effector;
  std::vector<FingerChannel> fingers;
  struct Coupled {
    std::string name;
    MobilizedBodyIndex body, channel_body;
    double multiplier = 1.0, offset = 0.0;
  };
  std::vector<Coupled> coupled;  // with finger_couplings
  std::vector<std::string> finger_names;
  std::vector<std::vector<int>> finger_fingers;
  std::vector<FingerChannelState> finger_states;
  // operator
  MobilizedBodyIndex human;
  SimulatedHuman::Kinematics intended;
  std::array<bool, kNumFingers> brakes{};
  Eigen::Vector3d hand_contact_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d link_contact_force = Eigen::Vector3d::Zero();
  Vector7d limit_lo = Vector7d::Zero(), limit_hi = Vector7d::Zero();
};

// ---------------------------------------------------------------- the world

struct World {
  StationSimulatorConfig config;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::ContactTrackerSubsystem tracker{system};
  SimTK::CompliantContactSubsystem contact{system, tracker};
  std::unique_ptr<SimTK::Integrator> integrator;
  std::array<ArmSim, kNumSides> arms;
  SimulatedHuman human{SimulatedHumanParameters()};
  const Scenario* scenario = nullptr;
  double scenario_start_s = 0.0;  // [s] simulator time of the scenario's t = 0
  Eigen::Isometry3d X_world_torso = Eigen::Isometry3d::Identity();
  std::vector<MobilizedBodyIndex> objects;
  std::vector<Grasp> grasps;
  std::vector<SurfaceRole> roles;              // by ContactSurfaceIndex
  mutable std::int64_t force_evaluations = 0;  // StationForces::calcForce calls
  std::int64_t tick = 0;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  // Surfaces are numbered by the tracker in the order bodies and surfaces are added; the build
  // keeps their roles by (body, ordinal) and resolves them after realizeTopology().
  std::vector<std::pair<std::pair<MobilizedBodyIndex, int>, SurfaceRole>> pending_roles;

  // Preallocated work space.
  SimTK::Vector_<SpatialVec> body_forces;
  SimTK::Vector_<SpatialVec> reactions;
  SimTK::Vector mobility_forces, residual, generalized, unit, mass_column;
  // Per object per side: finger channels pressing it this tick.
  std::vector<std::array<int, kNumSides>> finger_contacts;
  std::vector<std::array<bool, kNumSides>> thumb_contacts;
  std::vector<std::array<std::uint32_t, kNumSides>> finger_contact_mask;

  explicit World(const StationSimulatorConfig& c) : config(c) {}

  // --- building (station_world.cpp unless another file is named)
  void build();
  /// "<station>/<side>/", the prefix of an arm's URDF names.
  std::string armPrefix(int side) const;
  /// The avatar's contact surfaces on hands, lower arms and table are wanted.
  bool withContact() const;
  void addGravity();
  /// The arm's chain link0 -> ft_sensor, its interface and its F/T sensor; returns the chain.
  UrdfChain addArmChain(int side);
  /// The arm: its chain, its end-effector and, with contact, its contact surfaces.
  void addArm(int side, const urdf::ModelInterface& model, const SimTK::ContactMaterial& material);
  /// The end-effector below the sensor: palm and finger bodies, finger channels, couplings and,
  /// with contact, the hand's contact surfaces (hand_model.cpp).
  void addEndEffector(int side,
                      const urdf::ModelInterface& model,
                      SimTK::ContactCliqueId clique,
                      const SimTK::ContactMaterial& material);
  /// The simulated human's hand of that side (operator), a free body.
  void addHumanHand(int side);
  /// Adds a contact sphere to a body and keeps its role for resolveSurfaceRoles()
  /// (contact_surfaces.cpp).
  void addContactSphere(MobilizedBodyIndex body,
                        const Eigen::Vector3d& centre,
                        double radius,
                        SimTK::ContactCliqueId clique,
                        const SurfaceRole& role,
                        const SimTK::ContactMaterial& material);
  /// The table top as a half-space (contact_surfaces.cpp).
  void addTable(const SimTK::ContactMaterial& material);
  /// The sensor's and the lower arm links' contact spheres (contact_surfaces.cpp).
  void addArmLinkSurfaces(int side,
                          const urdf::ModelInterface& model,
                          const UrdfChain& chain,
                          SimTK::ContactCliqueId clique,
                          const SimTK::ContactMaterial& material);
  /// The objects' bodies, contact spheres and grasp welds (world_objects.cpp).
  void addObjects();
  /// The force element of the station's actors (station_forces.cpp).
  void addStationForces();
  /// After realizeTopology(): the roles by ContactSurfaceIndex (contact_surfaces.cpp).
  void resolveSurfaceRoles();
  /// The arms' joints at home; the joints' and finger channels' velocity indices.
  void setHomeJoints(State& state);
  /// Each side's glove (the hand frame at the end-effector) in ground; state realized through
  /// Position.
  std::array<Transform, kNumSides> gloveHandTransforms(const State& state) const;
  /// The human's hands where they hold the gloves, and intending to stay there.
  void placeHumanHands(State& state);
  /// The free objects at their configured poses (world_objects.cpp).
  void placeObjects(State& state);
  void allocateWorkSpace(const State& state);
  void createIntegrator(const State& state);
  /// The configured loads, the finger servos preloaded and the first measurements.
  void startMeasuring();
  /// The finger servos' integrators preloaded with the weight their fingers hold
  /// (hand_model.cpp); s realized through Acceleration.
  void preloadFingerServos(const State& s);

  // --- running (station_measurements.cpp unless another file is named)
  /// The finger servos and the couplings' elastic linkages of one arm (hand_model.cpp).
  void applyFingerForces(const State& s, const ArmSim& arm, SimTK::Vector& mobility_forces) const;
  /// The active grasps' soft welds between palm and object (grasp_weld.cpp).
  void applyGraspWelds(const State& s, SimTK::Vector_<SpatialVec>& body_forces) const;
  void computeGravityModel(const State& s);
  void computeMassMatrix(const State& s, int side, Matrix7d& m);
  void measureDynamics(const State& s);
  void measureKinematics(const State& s, bool end_tick);
  /// The finger channels' drive torques and motor currents of this tick (hand_model.cpp).
  void measureFingerServos(const State& s, ArmSim& arm);
  /// The contact forces of this tick summed by role: on each hand and lower arm, and which
  /// fingers press each object (contact_surfaces.cpp).
  void accountContactForces(const State& s);
  /// Engages and releases the grasp welds from the fingers' contacts (grasp_weld.cpp).
  void updateGrasps(const State& s);
  /// A contact surface's name: "left/link6", "right/palm", an object's name, "table"
  /// (contact_surfaces.cpp).
  std::string surfaceName(const SurfaceRole& role) const;
};

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
