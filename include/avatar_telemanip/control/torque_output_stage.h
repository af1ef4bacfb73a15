// The last stage of both arm controllers (ROS-free): what leaves toward the robot each tick.
//
// apply(): the target torque clamped to the effort limits and approached by at most
// max_step_nm per joint and tick (the robot's own 1000 Nm/s rate limit is a last line); a
// non-finite component keeps that joint's torque of the last tick, so a non-finite number never
// reaches the robot. hold(): on a fault (a refused state, a non-finite term), the torque of the
// last good tick held and decayed linearly to zero over decay_time_s, through the same limits;
// the next apply() ends the fault. reset(): the robot takes no torque now (ready, stopped); the
// next apply() starts from zero.
//
// Real time: allocation-free. Threading: the controller's thread.
#pragma once

#include <cstdint>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

class TorqueOutputStage {
 public:
  /// effort_limit_nm > 0 per joint [Nm]; max_step_nm > 0 [Nm per tick]; decay_time_s > 0 and
  /// period_s > 0 [s]. Throws std::invalid_argument naming the argument.
  TorqueOutputStage(const Vector7d& effort_limit_nm, double max_step_nm, double decay_time_s,
                    double period_s);

  const Vector7d& apply(const Vector7d& target_nm);
  const Vector7d& hold();
  void reset();

  bool inFault() const { return in_fault_; }
  const Vector7d& output() const { return last_nm_; }
  /// Ticks in which the step limit cut the output.
  std::uint64_t limitedTicks() const { return limited_ticks_; }

 private:
  const Vector7d& limit(const Vector7d& target_nm);

  Vector7d effort_limit_nm_;
  double max_step_nm_;
  double decay_time_s_;
  double period_s_;
  Vector7d last_nm_ = Vector7d::Zero();
  bool in_fault_ = false;
  std::uint64_t fault_ticks_ = 0;
  Vector7d fault_start_nm_ = Vector7d::Zero();
  std::uint64_t limited_ticks_ = 0;
};

}  // namespace control
}  // namespace avatar_telemanip
