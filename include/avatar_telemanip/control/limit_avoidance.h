// Joint position and velocity limit avoidance, Eq. (5)-(7) of the paper (ROS-free).
//
// Per joint i:
//   d_p = distance to the nearer position limit [rad] (negative beyond it),
//   d_v = max_velocity - |qd| [rad/s] (negative above the limit),
//   tau_position = gamma_p (1/d_p - 1/t_p) for d_p < t_p, else 0, pushing away from that limit,
//   tau_velocity = gamma_v (1/d_v - 1/t_v) for d_v < t_v, else 0, opposing the velocity,
//   tau = tau_position + tau_velocity                                       (Eq. (6))
//   alpha = max(0, min(1, 2 min(d_p / t_p, d_v / t_v) - 1))                   (Eq. (7))
// The hyperbolic terms are continuous (zero) at the thresholds and grow without bound toward
// the limit; each term, and their sum, is clamped to +-max_torque_nm, and a distance <= 0 gives
// the clamp (never inf). alpha falls linearly from 1 at the threshold to 0 halfway to the limit.
//
// The same class serves the operator's own joints (tau_lo) and the predicted avatar joints
// (tau_la_model of Eq. (8)), with that arm's limits.
#pragma once

#include <cmath>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

// Default gains, for a Panda moved by a person holding it at the hand:
//  - joints 1-4 carry the hand 0.3-0.8 m from their axes, so a comfortable hand force of
//    10-20 N is 3-15 Nm there. gamma_p = 0.5 Nm rad gives 2.9 Nm halfway into the zone (5 deg,
//    clearly felt, easily overcome) and reaches the 10 Nm clamp 2 deg before the limit: a person
//    pushing moderately is stopped there. gamma_v = 1.0 Nm rad/s gives 1.4 Nm halfway into the
//    velocity zone and 8.6 Nm at 0.1 rad/s below the limit, a brake felt before the robot's own
//    velocity reflex.
//  - joints 5-7 are turned by the wrist (1-3 Nm): a fifth of those gains.
//  - max_torque_nm = 10 Nm stays below the wrist joints' 12 Nm effort limit; the robot's
//    1000 Nm/s torque-rate limit builds it in 10 ms, and alpha (Eq. (7)) has already removed
//    the assistance tau_cmd by then, so the sensor loop does not fight the barrier.
struct LimitAvoidanceParams {
  double position_threshold_rad = 10.0 * M_PI / 180.0;        // t_p [rad], paper 10 deg; (0, 1]
  double velocity_threshold_rad_per_s = 40.0 * M_PI / 180.0;  // t_v [rad/s], 40 deg/s; (0, 10]
  Vector7d position_gain =                                    // gamma_p [Nm rad], >= 0
      (Vector7d() << 0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.1).finished();
  Vector7d velocity_gain =  // gamma_v [Nm rad/s], >= 0
      (Vector7d() << 1.0, 1.0, 1.0, 1.0, 0.2, 0.2, 0.2).finished();
  double max_torque_nm = 10.0;  // [Nm] clamp of each term and of their sum per joint, > 0

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

struct LimitAvoidanceOutput {
  Vector7d torque_nm = Vector7d::Zero();                    // tau_lo, Eq. (6) [Nm]
  Vector7d alpha = Vector7d::Zero();                        // Eq. (7), [0, 1]
  Vector7d position_distance_rad = Vector7d::Zero();        // d_p [rad]
  Vector7d velocity_distance_rad_per_s = Vector7d::Zero();  // d_v [rad/s]
};

class LimitAvoidance {
 public:
  /// Throws std::invalid_argument if the parameters are invalid, a limit is non-finite,
  /// upper - lower <= 2 t_p for a joint (the term would never be off), or a velocity limit is
  /// not above t_v. The message names the joint (1-based, as on the Panda).
  LimitAvoidance(const LimitAvoidanceParams& params,
                 const Vector7d& lower_rad,
                 const Vector7d& upper_rad,
                 const Vector7d& max_velocity_rad_per_s);

  /// Computes torques and alpha for joint positions q [rad] and velocities qd [rad/s].
  /// velocity_share in [0, 1] weighs the velocity part: its torque is scaled by it, and in
  /// Eq. (7) the velocity distance counts as d_v s + t_v (1 - s) (0: the position part alone;
  /// for a predicted arm that is not moving with the prediction). Returns false if q or qd has a
  /// non-finite element: then torque 0 and alpha 0 (no operator assistance), distances 0.
  /// Allocation-free.
  bool compute(const Vector7d& q,
               const Vector7d& qd,
               LimitAvoidanceOutput& out,
               double velocity_share = 1.0) const;

  /// Applies new parameters (throws std::invalid_argument first, changing nothing).
  void setParams(const LimitAvoidanceParams& params);

  const LimitAvoidanceParams& params() const { return params_; }
  const Vector7d& lowerRad() const { return lower_rad_; }
  const Vector7d& upperRad() const { return upper_rad_; }
  const Vector7d& maxVelocityRadPerS() const { return max_velocity_rad_per_s_; }

 private:
  void checkLimits(const LimitAvoidanceParams& params) const;

  LimitAvoidanceParams params_;
  Vector7d lower_rad_;
  Vector7d upper_rad_;
  Vector7d max_velocity_rad_per_s_;
};

}  // namespace control
}  // namespace avatar_telemanip
