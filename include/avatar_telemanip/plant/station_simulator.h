// The Simbody world of one station (ROS-free): two Panda arms behind their simulated 1 kHz torque
// interfaces (ArmInterface), wrist F/T sensors (FtSensorModel), and
//  - avatar: the hands' driven fingers, a table and objects (vase, peg and hole part, puzzle
//    pieces) with compliant Hunt-Crossley contact between hands, lower arms, objects and table;
//  - operator: glove adapters held by the simulated human's hands (SimulatedHuman), which
//    follow a scripted intended motion (Scenario).
//
// Driving it: before each step() the driver hands over what the controllers answered for this
// tick (arm(side).setTorqueCommand(), setFingerTargets(), setGloveBrakes()); step() advances
// exactly 1 ms and then every output describes the new instant. Nothing reads a clock, so the
// same inputs give the same trajectory (deterministic), whether a nodelet paces it with the wall
// clock, a benchmark runs it flat out, or a synchronized harness steps it when inputs are there.
//
// Frames: the simulator's ground is the station's URDF root (`<station>/world`, z up, gravity
// -z). Each arm reports in its base (`<station>/<side>/link0`), the F/T sensor in
// `<station>/<side>/ft_sensor`, hand poses of the human in `<station>/torso`.
//
// Model choices:
//  - Arm chains from the URDF (parseUrdfChain / buildChainInMatter): link0 -> ft_sensor, the
//    sensor's whole mass on the arm side. Everything beyond the sensor's tool face (the
//    end-effector subtree) is one body welded at the sensor frame, so the weld's reaction is
//    the wrench the sensor measures (gravity, inertia and contact of the end-effector, fingers
//    included).
//  - Fingers (avatar): one driven pin body per actuated channel of config/hands/<hand>.yaml,
//    carrying the URDF links that the channel moves up to the next channel; joints coupled to
//    a channel stay at zero inside that body. Each channel is a position servo (PID, the
//    integral updated once per tick and limited so it cannot wind up beyond the effort),
//    torque = kp e + ki int(e) - kd qd with e = setpoint - q, the setpoint moving toward the
//    target at the channel's velocity limit, the torque limited to the channel's effort; motor
//    current = torque / torque constant, so squeezing an object raises the current.
//  - Contact: the URDF collision shapes of the forearm and wrist (link5 and beyond, the sensor),
//    the palm and the finger tips become spheres (a cylinder: a sphere at each end; a box: four
//    spheres of its half-thickness at the corners of its large face, or one for a small box; a
//    finger channel: the tip of its last phalanx), objects are clusters of spheres and the
//    table top is a half-space (infinite: it also stands under the table's edges).
//    CompliantContactSubsystem, Hunt-Crossley, with cliques so a robot does not touch itself.
//  - Grasp: when the thumb and another finger press an object (each above
//    grasp_contact_force_n), a stiff spring-damper (a soft weld) holds the object at its
//    current pose in the hand; it lets go when fewer than two fingers touch it.
//  - Integration: the station file chooses (`integrator:`) the fixed-step SemiExplicitEuler
//    (one dynamics evaluation per 1 ms tick; the avatar's) or SemiExplicitEuler2 (max step
//    1 ms, fixed accuracy, two evaluations per tick, about 2.1 x the cost; the operator's, whose
//    simulated human is tuned with it; the default here). A world that starts with bodies deep
//    inside one another is the fixed step's limit: with links 3-13 cm inside the table,
//    Simbody's contact forces came out non-finite on the 33rd tick and the step threw, where
//    SemiExplicitEuler2 went on. Inputs are held constant over the step
//    (zero-order hold, as the Panda's); friction, stops, finger servos and couplings act
//    continuously.
//  - Estimates and sensors: each step evaluates the dynamics once at its start with that step's
//    torques (the integrator reuses that evaluation); the torque-residual estimate, the sensor
//    mount's reaction, the finger currents and the contact forces come from it, so they
//    describe the step just taken, while q and qd describe its end.
//
// Threading: one thread drives a StationSimulator. Real time: the simulator's own code in
// step() allocates nothing (fixed-size Eigen, preallocated Simbody vectors); Simbody's contact
// tracker keeps its contact snapshots in maps of its own, which do allocate.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "avatar_telemanip/plant/arm_interface.h"
#include "avatar_telemanip/plant/ft_sensor_model.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/side.h"
#include "avatar_telemanip/plant/simulated_human.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace plant {

enum class StationKind { kAvatar, kOperator };

/// A free object of the avatar world: a rigid body whose contact shape is a set of spheres.
struct WorldObject {
  struct Sphere {
    Eigen::Vector3d centre_in_object = Eigen::Vector3d::Zero();  // [m]
    double radius_m = 0.01;                                      // [m]
  };
  std::string name;
  double mass_kg = 0.1;                                      // [kg]
  Eigen::Vector3d com_in_object = Eigen::Vector3d::Zero();   // [m]
  Eigen::Vector3d inertia_diagonal_kg_m2{1e-4, 1e-4, 1e-4};  // [kg m^2] about the com
  std::vector<Sphere> spheres;
  Eigen::Isometry3d pose_torso_object = Eigen::Isometry3d::Identity();  // initial pose
  /// Hunt-Crossley dissipation of the object's surfaces [s/m]; negative: the station's
  /// (ContactParameters::dissipation_s_per_m). Simbody combines the two surfaces' values of a
  /// contact weighted by their stiffness.
  double dissipation_s_per_m = -1.0;
  /// Hunt-Crossley stiffness of its surfaces [Pa]; negative: the station's.
  double stiffness_pa = -1.0;
  /// Static and dynamic friction coefficients of its surfaces; negative: the station's. Simbody
  /// combines the two surfaces' values of a contact as 2 mu1 mu2 / (mu1 + mu2).
  double static_friction = -1.0;
  double dynamic_friction = -1.0;
  bool fixed = false;     // welded to the world where it is placed (a partner's hand)
  bool optional = false;  // only in the world when a scenario places it
};

/// The paper's objects with their default places on the table (avatar torso frame): a metal
/// vase (about 1 kg, Fig. 6), an aluminium bar and a printed part with a hole (the user
/// study's peg-in-hole), three puzzle pieces, and the optional ones, only where a scenario
/// places them: a stand that holds the bar upright (peg-in-hole) and a partner's hand held
/// still in front of the avatar (the high five and the handshake).
std::vector<WorldObject> defaultWorldObjects();

struct ContactParameters {
  bool enabled = true;  // avatar: contact surfaces on hands, lower arms, objects and table
  // Hunt-Crossley material (Simbody ContactMaterial: a modulus-like stiffness, not N/m).
  double stiffness_pa = 2e7;         // [Pa]  hands, arms, objects
  double dissipation_s_per_m = 1.0;  // [s/m] Hunt-Crossley c
  double static_friction = 0.9;
  double dynamic_friction = 0.7;
  double viscous_friction = 0.0;
  double transition_velocity_m_per_s = 0.01;  // [m/s] stiction transition
  /// First link of the arm whose shapes take part in contact (the forearm: link5).
  int first_contact_link = 5;
  // Grasp (soft weld): engages when the thumb and another finger each press an object harder
  // than this, holds it at the pose it had then.
  bool grasp_enabled = true;
  double grasp_contact_force_n = 0.5;  // [N]
  double grasp_frequency_hz = 25.0;    // [Hz] of the object on the weld spring
  double grasp_damping_ratio = 0.7;
  int grasp_release_ticks = 20;  // [ticks] with < 2 fingers before release

  void validate() const;
};

struct FingerServoParameters {
  double kp_nm_per_rad = 2.0;               // [Nm/rad]
  double ki_nm_per_rad_s = 20.0;            // [Nm/(rad s)] integral action: no sag under load
  double kd_nm_s_per_rad = 0.02;            // [Nms/rad]
  double torque_constant_nm_per_a = 0.5;    // [Nm/A] joint torque per motor current
  double rotor_inertia_kg_m2 = 2e-4;        // [kg m^2] reflected drive inertia about the joint
  double stop_stiffness_nm_per_rad = 20.0;  // [Nm/rad] at the channel's limits
  /// The linkage of a coupled joint to its channel (with finger_couplings): a torsion spring
  /// and damper on q_coupled - multiplier * q_channel - offset, and the linkage's inertia
  /// reflected to the coupled joint. The semi-explicit step of 1 ms bounds them: the linkage
  /// rings at about 120 Hz with a damping ratio of about 0.4 (measured limits of a stable step
  /// with 2e-5 kg m^2: damping below about 0.03 Nms/rad at 20 Nm/rad); a 1 N tip load on a
  /// 25 mm lever bends it by 2.5 mrad. With the drive's full inertia on every coupled joint the
  /// channels' servos, carrying several times their inertia, fell into a 4 Hz limit cycle.
  double coupling_stiffness_nm_per_rad = 10.0;  // [Nm/rad]
  double coupling_damping_nm_s_per_rad = 0.01;  // [Nms/rad]
  double coupling_inertia_kg_m2 = 2e-5;         // [kg m^2] about each coupled joint

  void validate() const;
};

struct StationSimulatorConfig {
  StationKind kind = StationKind::kAvatar;
  std::string station = "avatar";            // URDF prefix
  std::string urdf_xml;                      // the station URDF (avatar.urdf / operator.urdf)
  std::string source_dir;                    // package source root (config/stations, config/hands)
  std::array<Vector7d, kNumSides> home_q{};  // [rad] initial joints (from the station file)
  std::array<std::string, kNumSides> end_effector{};  // from the station file
  /// The box each arm's hand commands are held to, in the torso frame [m] (the station file's
  /// arms.<side>.workspace {min, max}; read for the avatar's controllers). Without one: a box
  /// holding every pose a Panda reaches.
  std::array<Eigen::Vector3d, kNumSides> workspace_min_m{Eigen::Vector3d::Constant(-2.0),
                                                         Eigen::Vector3d::Constant(-2.0)};
  std::array<Eigen::Vector3d, kNumSides> workspace_max_m{Eigen::Vector3d::Constant(2.0),
                                                         Eigen::Vector3d::Constant(2.0)};
  // Avatar table top (station world frame): centre of the top face and size [m].
  Eigen::Vector3d table_top_centre{0.65, 0.0, 0.75};
  Eigen::Vector3d table_size{0.70, 1.20, 0.04};
  bool table_enabled = true;

  std::array<ArmInterfaceParameters, kNumSides> arm{};
  /// Each arm's configured load is the true end-effector mass and centre of mass (as after a
  /// perfect F/T calibration); false keeps arm[side].load_*.
  bool arm_load_from_end_effector = true;
  std::array<FtSensorParameters, kNumSides> ft{};
  /// What a real robot carries beyond its F/T sensor that its URDF does not (a cable loom, an
  /// adapter's screws): a point mass [kg], [0, 5], at a point of the sensor frame [m], within
  /// 0.5 m. It is part of the simulated end-effector (endEffectorMassKg(), the sensor's reading)
  /// but not of the URDF that the controllers' models and the start-up tare read; the F/T
  /// calibration (tools/ft_calibrate) identifies it. None by default.
  struct UnmodelledLoad {
    double mass_kg = 0.0;
    Eigen::Vector3d com_in_sensor_m = Eigen::Vector3d::Zero();
  };
  std::array<UnmodelledLoad, kNumSides> unmodelled_load{};
  ContactParameters contact;
  FingerServoParameters finger_servo;
  /// The hands' coupled joints (`coupled` in config/hands/<hand>.yaml, the URDF's <mimic>).
  /// false: each actuated channel moves its links as one rigid body, the coupled joints inside
  /// it held at zero (a finger whose outer joint is coupled stays straight there). true: each
  /// coupled joint moves a body of its own, held on q = multiplier * q_channel + offset by a
  /// stiff elastic linkage (FingerServoParameters::coupling_*), so the fingers curl as the
  /// hand's linkages make them; the channel's drive carries the load of the whole finger
  /// (station file: finger_couplings). Simulated are a finger's own linkages, the coupled
  /// joints below their channel's joint; the others (the SVH's palm_cup and index and ring
  /// spread, the SIH's little finger) carry whole fingers on another finger's drive and stay
  /// fixed as without couplings. A force element, not Simbody constraints: coordinate couplers
  /// for the hands' couplings made the avatar station's step 9 times slower.
  bool finger_couplings = false;
  SimulatedHumanParameters human;
  bool human_attached = true;        // operator: the human holds the gloves
  std::vector<WorldObject> objects;  // avatar: free objects

  enum class Integrator { kSemiExplicitEuler2, kSemiExplicitEuler };
  /// The station files' names of the integrators ("semi_explicit_euler2",
  /// "semi_explicit_euler"); parseIntegrator throws std::invalid_argument naming the allowed
  /// ones.
  static const char* integratorName(Integrator integrator);
  static Integrator parseIntegrator(const std::string& name);
  Integrator integrator = Integrator::kSemiExplicitEuler2;
  double integrator_accuracy = 1e-2;  // relative accuracy (SemiExplicitEuler2)
  double gravity_m_per_s2 = 9.81;     // [m/s^2]

  /// Reads the station file config/stations/<station>.yaml (home joints, end-effectors, table)
  /// and the URDF; objects default to defaultWorldObjects() (avatar). The F/T sensors get
  /// different noise seeds per side; each arm's configured load is the true end-effector mass
  /// and centre of mass (as after a perfect calibration).
  static StationSimulatorConfig load(StationKind kind,
                                     const std::string& source_dir,
                                     const std::string& urdf_path);
  /// Places the scenario's objects: when the scenario names objects, the world holds exactly
  /// those (from defaultWorldObjects()), at the scenario's poses.
  void applyScenario(const Scenario& scenario);
  /// Adds these objects (from defaultWorldObjects(), by name) at these poses to the world, e.g.
  /// the optional ones of several scenarios cycled in one world. Throws std::invalid_argument
  /// naming an object that is unknown or already in the world.
  void addObjects(const std::vector<ScenarioObject>& objects);
  void validate() const;
};

/// One actuated finger channel as the hand reports it.
struct FingerChannelState {
  double position_rad = 0.0;        // [rad]
  double velocity_rad_per_s = 0.0;  // [rad/s]
  double target_rad = 0.0;          // [rad]
  double current_a = 0.0;           // [A] motor current, signed (positive closes)
  double effort_nm = 0.0;           // [Nm] drive torque
};

class StationSimulator {
 public:
  explicit StationSimulator(const StationSimulatorConfig& config);
  ~StationSimulator();
  StationSimulator(const StationSimulator&) = delete;
  StationSimulator& operator=(const StationSimulator&) = delete;

  const StationSimulatorConfig& config() const;

  // --- inputs for the coming step -----------------------------------------------------------
  /// The arm's torque interface: setTorqueCommand(), recover(), setLoad().
  ArmInterface& arm(Side side);
  /// Finger channel targets [rad] in the order of the hand's channels (avatar). Refused (false)
  /// when the size is wrong or a value is non-finite; values are clamped to the limits.
  bool setFingerTargets(Side side, const Eigen::Ref<const Eigen::VectorXd>& targets_rad);
  /// Glove brakes per finger (operator): a braked finger of the human does not close further.
  void setGloveBrakes(Side side, const std::array<bool, kNumFingers>& brakes);
  /// The operator's intended motion (operator station); nullptr: the human stays where it is.
  /// The scenario's t = 0 is the simulator time start_time_s [s] (before it, the human holds the
  /// first keyframe). The scenario must outlive the simulator or the next call.
  void setScenario(const Scenario* scenario, double start_time_s = 0.0);

  /// Advances exactly one tick (kControlPeriodS).
  void step();

  // --- outputs: the state after the last step -----------------------------------------------
  std::int64_t tick() const;
  double timeS() const;
  const ArmState& armState(Side side) const;
  /// True when the F/T sensor published a sample on the last step (every other tick).
  bool ftSampleReady(Side side) const;
  /// Latest raw F/T sample (sensor frame, bias, noise and mounted weight included) [N, Nm].
  const Vector6d& ftSample(Side side) const;
  const FtSensorModel& ftSensor(Side side) const;
  /// Finger channels of the hand (avatar; empty for the operator).
  const std::vector<std::string>& fingerChannelNames(Side side) const;
  const std::vector<FingerChannelState>& fingerChannels(Side side) const;
  /// Finger(s) (thumb, index, middle, ring, pinky) whose glove brake each channel's current
  /// drives: the hand file's `brake_fingers` where given, else its `fingers` (may be empty).
  const std::vector<std::vector<int>>& fingerChannelFingers(Side side) const;
  /// Glove readings and brakes of the simulated human (operator).
  GloveReadings gloveReadings(Side side) const;
  const SimulatedHuman& human() const;

  // --- ground truth (tests, evaluation) -------------------------------------------------------
  /// The wrench across the sensor mount that Simbody computes (sensor frame) [N, Nm].
  const Vector6d& trueSensorWrench(Side side) const;
  /// Sum of all contact forces on the end-effector (palm and fingers) [N], world axes.
  Eigen::Vector3d handContactForceInWorld(Side side) const;
  /// Sum of contact forces on the arm links (lower arm) [N], world axes.
  Eigen::Vector3d armLinkContactForceInWorld(Side side) const;
  /// Mass [kg] and centre of mass (sensor frame) [m] of everything beyond the sensor.
  double endEffectorMassKg(Side side) const;
  Eigen::Vector3d endEffectorComInSensor(Side side) const;
  /// Pose of the hand frame / sensor frame in the arm base; the arm base in the station world.
  Eigen::Isometry3d poseBaseHand(Side side) const;
  Eigen::Isometry3d poseBaseSensor(Side side) const;
  Eigen::Isometry3d poseWorldBase(Side side) const;
  Eigen::Isometry3d poseWorldTorso() const;
  /// Joint accelerations [rad/s^2] of the last step's dynamics: at the state that step started
  /// from (the previous outputs' q, qd), with that step's motor torques.
  Vector7d jointAccelerations(Side side) const;
  /// Simbody's mass matrix of the arm's 7 joints at the current state.
  Matrix7d armMassMatrix(Side side) const;
  /// The contacts of the current state, each between two named surfaces ("left/link6",
  /// "right/palm", "right/finger2", "right/thumb", an object's name, "table") with the force
  /// on the first [N, world axes] (diagnostics; allocates).
  struct ContactRecord {
    std::string first, second;
    Eigen::Vector3d force_on_first_world = Eigen::Vector3d::Zero();
  };
  std::vector<ContactRecord> activeContacts() const;
  /// The active contacts by pair of surfaces with their summed force, those of at least
  /// min_force_n: "left/link6-table 104.6 N, right/palm-vase 3.2 N" ("none"; allocates).
  std::string contactSummary(double min_force_n = 1.0) const;
  /// Number of contact surfaces (spheres and the table's half-space).
  int contactSurfaceCount() const;
  /// The integrator's work since construction: steps taken, steps attempted (a rejected step is
  /// retried with a smaller one) and evaluations of the forces, each one a full dynamics
  /// evaluation of the station's world (contact and the articulated-body pass); per tick they
  /// say what a tick costs (SemiExplicitEuler: 1, SemiExplicitEuler2: 2 per accepted step).
  struct IntegratorStatistics {
    std::int64_t steps_taken = 0;
    std::int64_t steps_attempted = 0;
    std::int64_t force_evaluations = 0;
  };
  IntegratorStatistics integratorStatistics() const;
  /// Objects (avatar): names, world poses, and which hand holds each (-1 none, else Side).
  int objectCount() const;
  const std::string& objectName(int index) const;
  Eigen::Isometry3d objectPoseInWorld(int index) const;
  int objectGraspedBy(int index) const;
  /// The avatar hand's finger-tip contact spheres (one per finger channel, in reporting order):
  /// centre in the station world [m] and radius [m]; empty without contact. Allocates (tests,
  /// diagnostics).
  struct FingerTip {
    int channel = -1;
    bool thumb = false;
    Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
    double radius_m = 0.0;
  };
  std::vector<FingerTip> fingerTipsInWorld(Side side) const;
  /// With finger_couplings: each coupled hand joint of that side, its angle in the simulation
  /// and the angle its coupling line gives for its channel's angle [rad] (empty otherwise).
  struct CoupledJoint {
    std::string name;  // full URDF joint name
    double q_rad = 0.0;
    double q_line_rad = 0.0;  // multiplier * q_channel + offset
  };
  std::vector<CoupledJoint> coupledJoints(Side side) const;
  /// The human's hand body (operator): its pose in the station world.
  Eigen::Isometry3d humanHandPoseInWorld(Side side) const;
  /// Puts an object at a world pose, at rest or moving with velocity_world (linear [m/s] of
  /// the object's frame origin, then angular [rad/s], world axes) (tests; before or between
  /// steps).
  void setObjectPoseInWorld(int index,
                            const Eigen::Isometry3d& pose_world_object,
                            const Vector6d& velocity_world = Vector6d::Zero());
  /// Sets both arms' joints at rest and holds them there (tests; resets the interfaces).
  void resetArms(const std::array<Vector7d, kNumSides>& q);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace plant
}  // namespace avatar_telemanip
