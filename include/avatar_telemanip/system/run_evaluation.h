// One evaluated run (ROS-free): a record per arm and 1 kHz tick of what the paper's figures are
// computed from, and those figures: the mean translation error between the commanded hand (the
// operator's, in its torso frame) and the avatar's hand (in the avatar's torso frame), the error
// against a time shift of the command and the latency at its minimum (Table 4, Fig. 15), the
// prediction error (Fig. 8), the operator's effort (Fig. 9) and beta (Fig. 10). tools/teleop_sim
// records TeleopSystem's ticks; tools/evaluate_bag the ticks of a recorded run.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace system {

/// One tick of one arm.
struct TickSample {
  double t = 0.0;
  bool evaluated = false;  // scenario running and the avatar following
  Eigen::Vector3d command = Eigen::Vector3d::Zero();
  Eigen::Vector3d actual = Eigen::Vector3d::Zero();
  int avatar_state = 0;
  double beta = 1.0;
  Eigen::Vector3d amplitudes = Eigen::Vector3d::Zero();
  double effort_n = 0.0;
  double feedback_force_n = 0.0;
  Vector7d q_predicted = Vector7d::Zero();
  Vector7d q_measured = Vector7d::Zero();
  double alpha_avatar_min = 1.0;
  double contact_hand_n = 0.0;    // ground truth: contact force on the avatar hand
  double contact_arm_n = 0.0;     // ground truth: contact force on the avatar lower arm
  double estimate_force_n = 0.0;  // the avatar arm's own external-force estimate
  // Operator torque terms of Eq. (1) as applied [Nm] (norms over the joints).
  double tau_cmd_nm = 0.0, tau_f_nm = 0.0, tau_lo_nm = 0.0, tau_la_nm = 0.0;
  // Angle between the commanded and the measured avatar hand orientation [rad].
  double rotation_error_rad = 0.0;
  Vector7d operator_qd = Vector7d::Zero();  // operator arm joint velocities [rad/s]
  Vector7d avatar_qd = Vector7d::Zero();    // avatar arm joint velocities [rad/s]
};

struct ArmEvaluation {
  double mean_error_mm = std::numeric_limits<double>::quiet_NaN();
  double min_error_mm = std::numeric_limits<double>::quiet_NaN();
  int latency_ms = -1;
  std::vector<double> error_by_shift_mm;
  double max_prediction_error_rad = 0.0;
  double mean_effort_n = 0.0;
  double min_beta = 1.0;
  std::size_t evaluated = 0;
};

/// The figures of one arm: the error against every shift 0..max_shift ticks.
ArmEvaluation evaluateArm(const std::vector<TickSample>& samples, int max_shift);

/// Both arms' ticks as the plots read them (scripts/plot_teleop.py): one row per arm and tick.
/// Throws std::runtime_error when the file cannot be written.
void writeTickCsv(const std::string& path, const std::vector<TickSample>& left,
                  const std::vector<TickSample>& right);

}  // namespace system
}  // namespace avatar_telemanip
