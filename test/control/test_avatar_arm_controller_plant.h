// A small deterministic avatar arm for the avatar arm controller's tests: one Panda arm of
// avatar.urdf (link0 -> hand), gravity compensated by the robot (so gravity is left out), driven
// by the controller's torques and an optional external wrench at the hand:
//
//   s M(q) qdd = tau + J^T F_ext - s C(q, qd) qd - tau_friction(qd),   semi-implicit Euler at 1 ms,
//
// J the zero Jacobian at the hand, F_ext in the base frame. Two departures from the
// controller's model make the loop honest about what stiffness buys: the inertia scale s (the
// real arm and its hand are not exactly the model), and the joint friction identified by Gaz et
// al. 2019 (panda.yaml), which the controller does not compensate. Both are off by default.
// The robot's mode (ready, reflex) is set by the test; in a reflex the arm brakes to rest and
// ignores torques, as the Panda does.
// The full station simulator (contacts, hands, sensors, torque rate limits) is another component.
#pragma once

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/plant/arm_interface.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"
#include "avatar_telemanip/plant/urdf_chain.h"

namespace avatar_telemanip {
namespace avatar_test {

inline std::string avatarUrdfPath() {
  return std::string(AVATAR_TELEMANIP_URDF_DIR) + "/avatar.urdf";
}

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error("cannot read " + path);
  }
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The home configuration of one side from config/stations/avatar.yaml (the line `home: [...]`
/// after the side's key under `arms:`).
inline Vector7d homeFromStationYaml(const std::string& side) {
  std::ifstream in(std::string(AVATAR_TELEMANIP_SOURCE_DIR) + "/config/stations/avatar.yaml");
  std::string line;
  bool in_arms = false;
  bool in_side = false;
  while (std::getline(in, line)) {
    if (line.rfind("arms:", 0) == 0) {
      in_arms = true;
      continue;
    }
    if (in_arms && line.find("  " + side + ":") == 0) {
      in_side = true;
      continue;
    }
    const auto key = line.find("home:");
    if (in_side && key != std::string::npos) {
      const auto open = line.find('[', key);
      const auto close = line.find(']', open);
      std::stringstream values(line.substr(open + 1, close - open - 1));
      Vector7d q;
      for (int i = 0; i < kArmDof; ++i) {
        std::string item;
        std::getline(values, item, ',');
        q[i] = std::stod(item);
      }
      return q;
    }
  }
  throw std::runtime_error("no home for arm " + side + " in avatar.yaml");
}

/// One avatar arm: its model and the fixed frames the controller needs.
struct AvatarArm {
  std::unique_ptr<plant::ArmModel> model;
  Vector7d home_rad = Vector7d::Zero();
  Eigen::Isometry3d pose_torso_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d pose_hand_sensor = Eigen::Isometry3d::Identity();
};

inline AvatarArm loadAvatarArm(const std::string& side = "left") {
  const std::string xml = readFile(avatarUrdfPath());
  const std::string prefix = "avatar/" + side + "/";
  AvatarArm arm;
  arm.model = std::make_unique<plant::ArmModel>(xml, prefix + "link0", prefix + "hand");
  arm.home_rad = homeFromStationYaml(side);
  // Mount: both chains start at the URDF root, so torso -> link0 = (root -> torso)^-1 (root ->
  // link0).
  const plant::UrdfChain to_torso = plant::parseUrdfChain(xml, "avatar/torso", prefix + "hand");
  arm.pose_torso_base = to_torso.pose_root_base.inverse() * arm.model->chain().pose_root_base;
  const Vector7d zero = Vector7d::Zero();
  arm.model->setState(zero, zero, false);
  const Eigen::Isometry3d base_sensor =
      arm.model->linkPose(arm.model->linkIndex(prefix + "ft_sensor"));
  arm.pose_hand_sensor = arm.model->tipPose().inverse() * base_sensor;
  return arm;
}

/// Controller parameters for the arm (defaults otherwise).
inline control::AvatarArmParameters parametersFor(const AvatarArm& arm) {
  control::AvatarArmParameters p;
  p.pose_torso_base = arm.pose_torso_base;
  p.pose_hand_sensor = arm.pose_hand_sensor;
  p.nullspace_posture_rad = arm.home_rad;
  return p;
}

struct PlantDepartures {
  double inertia_scale = 1.0;  // [1] true inertia / model inertia
  bool friction = false;       // Gaz et al. joint friction
};

class AvatarTestPlant {
 public:
  AvatarTestPlant(const plant::ArmModel& model,
                  const Vector7d& q0_rad,
                  const PlantDepartures& departures = {})
      : model_(model.clone()), q_(q0_rad), departures_(departures) {
    realize();
  }

  /// One 1 ms step under the torque tau (gravity excluded) and an external wrench at the hand
  /// (base frame). In a reflex the torque is ignored and the arm brakes to rest.
  void step(const Vector7d& tau_nm, const Vector6d& external_wrench_in_base = Vector6d::Zero()) {
    Vector7d qdd;
    if (mode_ == plant::ArmMode::kReflex) {
      // Brakes: the velocity decays within a few ticks.
      qd_ *= 0.5;
      qdd.setZero();
    } else {
      Vector7d rhs = tau_nm - departures_.inertia_scale * coriolis_;
      rhs.noalias() += jacobian_.transpose() * external_wrench_in_base;
      if (departures_.friction) {
        rhs -= friction_.torque(qd_);
      }
      qdd = (departures_.inertia_scale * mass_).ldlt().solve(rhs);
      qd_ += qdd * kControlPeriodS;
    }
    q_ += qd_ * kControlPeriodS;
    last_qdd_ = qdd;
    stamp_ns_ += 1000000;
    realize();
  }

  plant::RobotState state() const {
    plant::RobotState s;
    s.stamp_ns = stamp_ns_;
    s.q_rad = q_;
    s.qd_rad_per_s = qd_;
    s.mode = mode_;
    s.reflex = reflex_;
    return s;
  }

  void setReflex(plant::ReflexReason reason) {
    mode_ = plant::ArmMode::kReflex;
    reflex_ = reason;
  }
  void recover() {
    mode_ = plant::ArmMode::kMoving;
    reflex_ = plant::ReflexReason::kNone;
  }

  Eigen::Isometry3d handPose() const { return model_->tipPose(); }  // base frame
  Vector6d handTwist() const { return jacobian_ * qd_; }            // base frame
  const Vector7d& q() const { return q_; }
  const Vector7d& qd() const { return qd_; }
  std::int64_t stampNs() const { return stamp_ns_; }
  const plant::ArmModel& model() const { return *model_; }

 private:
  void realize() {
    model_->setState(q_, qd_, false);
    model_->massMatrix(mass_);
    model_->coriolisTorques(coriolis_);
    model_->zeroJacobian(jacobian_);
  }

  std::unique_ptr<plant::ArmModel> model_;
  Vector7d q_;
  PlantDepartures departures_;
  plant::GazFriction friction_;
  Vector7d qd_ = Vector7d::Zero();
  Vector7d last_qdd_ = Vector7d::Zero();
  Matrix7d mass_ = Matrix7d::Identity();
  Vector7d coriolis_ = Vector7d::Zero();
  Jacobian6x7 jacobian_ = Jacobian6x7::Zero();
  std::int64_t stamp_ns_ = 1000000000;  // the robot clock starts at 1 s
  plant::ArmMode mode_ = plant::ArmMode::kMoving;
  plant::ReflexReason reflex_ = plant::ReflexReason::kNone;
};

/// A command for the pose of the hand in the torso frame.
inline control::PoseCommand makeCommand(const Eigen::Vector3d& position_torso_m,
                                        const Eigen::Quaterniond& orientation_torso,
                                        std::int64_t stamp_ns,
                                        std::uint64_t sequence,
                                        const char* publisher = "/operator") {
  control::PoseCommand c;
  c.position_torso_hand_m = position_torso_m;
  c.orientation_torso_hand = orientation_torso;
  c.frame_id = control::FixedName("torso");
  c.stamp_ns = stamp_ns;
  c.sequence = sequence;
  c.publisher_id = control::FixedName(publisher);
  c.publisher_count = 1;
  return c;
}

}  // namespace avatar_test
}  // namespace avatar_telemanip
