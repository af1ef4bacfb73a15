// The avatar arm's goal limiter (ROS-free, allocation-free): what keeps a runaway goal (a
// tracking glitch, a re-targeting publisher, a stream of steps just below the jump threshold)
// from being handed to the impedance as it comes.
//
// Each tick the goal the controller computed (the latest command, the extrapolated command or
// the fade's pose) is the limiter's target. Translation and rotation are limited alike and
// independently, each by a channel:
//  - passing: while the target moves by at most max_speed * dt per tick the goal is the target,
//    bit for bit (the operator's own motion is never altered);
//  - catching up: a target that moved faster is followed on a path whose speed is at most
//    catch_up_speed and whose acceleration is at most catch_up_acceleration: toward the target
//    at the speed from which it can still brake (the discrete form of sqrt(2 a |e|)), plus the
//    target's own velocity, so a moving target is caught and not only trailed. The target's
//    velocity is the caller's (the commands' differentiated twist, which is zero for steps and
//    streams of steps faster than a hand) bounded by max_speed; the path's speed is at most
//    catch_up_speed plus the target's speed, and never above max_speed. The channel passes again once the goal is within catch_tolerance of the target and
//    moves with it (relative speed below one tick of acceleration); the remaining tolerance is
//    then taken in one step.
// The catch-up bounds are lower than the passing ones: the operator's own hand may move at up
// to max_speed, but a path the goal is put on must be one the arm follows without a reflex from
// any pose. On the simulated avatar, a 0.2 m step taken at 1.0 m/s and 10 m/s^2 (the hand
// peaking at 0.92 m/s) stopped the right arm on the joint-velocity reflex from its home; at
// 0.7 m/s and 10 m/s^2 it did not (0.78 m/s peak), nor at 0.5 m/s and 5 m/s^2 (0.52 m/s, the
// hand within 5 mm of the goal after 0.46 s; test_avatar_goal_bounds).
// max_acceleration and max_angular_acceleration bound the catch-up accelerations from above.
// Rotation: the error is the rotation vector of R_target R_goal^T (base frame), the goal turns
// by exp(delta) on the left.
//
// While a channel catches up, its velocity and acceleration are the goal's true motion and are
// what the controller feeds forward (both within the bounds by construction).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

struct GoalLimiterParameters {
  /// The Panda's Cartesian limits are 1.7 m/s, 13 m/s^2, 2.5 rad/s, 25 rad/s^2 (the robot refuses
  /// a Cartesian command beyond them); the defaults stay below them.
  double max_speed_m_per_s = 1.5;                     // [m/s], (0, 1.7]
  double max_acceleration_m_per_s2 = 13.0;            // [m/s^2], (0, 13]
  double max_angular_speed_rad_per_s = 2.5;           // [rad/s], (0, 2.5]
  double max_angular_acceleration_rad_per_s2 = 25.0;  // [rad/s^2], (0, 25]
  double catch_up_speed_m_per_s = 0.5;                // [m/s], (0, max_speed]
  double catch_up_acceleration_m_per_s2 = 5.0;        // [m/s^2], (0, max_acceleration]
  double catch_up_angular_speed_rad_per_s = 1.0;      // [rad/s], (0, max_angular_speed]
  double catch_up_angular_acceleration_rad_per_s2 = 10.0;  // [rad/s^2], (0, max_ang. acc.]
  double catch_tolerance_m = 1e-4;                    // [m], (0, 0.01]
  double catch_tolerance_rad = 1e-3;                  // [rad], (0, 0.1]

  /// Throws std::invalid_argument naming the field and its range.
  void validate() const;
};

class GoalLimiter {
 public:
  /// Throws std::invalid_argument for bad parameters.
  explicit GoalLimiter(const GoalLimiterParameters& parameters);

  /// Puts the goal where it is told, at rest, passing.
  void reset(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& orientation);

  /// One tick of dt_s (> 0) toward the target, which moves with target_twist [m/s; rad/s] (base
  /// frame). Returns true when either channel caught up this tick (the goal differs from the
  /// target). A non-finite target leaves the goal where it was; a non-finite twist counts as 0.
  bool update(const Eigen::Vector3d& target_position_m,
              const Eigen::Quaterniond& target_orientation, const Vector6d& target_twist,
              double dt_s);

  const Eigen::Vector3d& position() const { return position_m_; }
  const Eigen::Quaterniond& orientation() const { return orientation_; }
  bool translationLimited() const { return translation_.catching_up; }
  bool rotationLimited() const { return rotation_.catching_up; }
  /// The goal's motion of the last tick [m/s; rad/s], [m/s^2; rad/s^2] (base frame).
  Vector6d twist() const;
  Vector6d acceleration() const;
  const GoalLimiterParameters& parameters() const { return parameters_; }

 private:
  struct Channel {
    double pass_speed = 0.0;        // a target moving faster is caught up
    double max_speed = 0.0;         // of the catch-up path
    double max_acceleration = 0.0;  // of the catch-up path
    double tolerance = 0.0;
    bool catching_up = false;
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
    Eigen::Vector3d residual = Eigen::Vector3d::Zero();  // target minus goal after the last tick

    void reset();
    /// error: target minus goal before this tick; returns the goal's displacement.
    Eigen::Vector3d step(const Eigen::Vector3d& error, const Eigen::Vector3d& target_velocity,
                         double dt_s);
  };

  GoalLimiterParameters parameters_;
  Channel translation_;
  Channel rotation_;
  Eigen::Vector3d position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
};

}  // namespace control
}  // namespace avatar_telemanip
