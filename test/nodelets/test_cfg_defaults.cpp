// The dynamic_reconfigure definitions (cfg/*.cfg) start each nodelet with the controllers' own
// defaults: the server applies the .cfg defaults at start-up, so a .cfg default that differs from
// the control/ default would run the ROS stations with other gains than every simulation and
// test (the avatar arms once started at 3000 N/m and 100 Nm/rad instead of 2000 and 150).
#include <gtest/gtest.h>

#include "avatar_telemanip/AvatarArmConfig.h"
#include "avatar_telemanip/OperatorArmConfig.h"
#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/operator_arm_controller.h"

namespace avatar_telemanip {
namespace {

TEST(CfgDefaults, AvatarArmStartsWithTheControllerDefaults) {
  const AvatarArmConfig& c = AvatarArmConfig::__getDefault__();
  const control::AvatarArmTuning t;
  EXPECT_EQ(c.translational_stiffness, t.translational_stiffness_n_per_m);
  EXPECT_EQ(c.rotational_stiffness, t.rotational_stiffness_nm_per_rad);
  EXPECT_EQ(c.damping_ratio, t.damping_ratio);
  EXPECT_EQ(c.nullspace_stiffness, t.nullspace_stiffness_nm_per_rad);
  EXPECT_EQ(c.command_timeout, t.command_timeout_s);
  EXPECT_EQ(c.fade_time, t.fade_time_s);
  EXPECT_EQ(c.jump_threshold_translation, t.jump_threshold_m);
  EXPECT_EQ(c.jump_threshold_rotation, t.jump_threshold_rad);
  EXPECT_NO_THROW(t.validate());
}

TEST(CfgDefaults, OperatorArmStartsWithTheControllerDefaults) {
  const OperatorArmConfig& c = OperatorArmConfig::__getDefault__();
  const control::OperatorArmControllerParams params;
  const control::OperatorArmTuning t = params.initialTuning();
  EXPECT_TRUE(c.force_feedback);
  EXPECT_EQ(c.feedback_gain, t.feedback_gain);
  EXPECT_EQ(c.torque_feedback_scale, t.torque_feedback_scale);
  EXPECT_EQ(c.feedback_cutoff, t.feedback_cutoff_hz);
  EXPECT_EQ(c.command_gain, t.command_gain);
  EXPECT_EQ(c.position_threshold, t.operator_position_threshold_rad);
  EXPECT_EQ(c.velocity_threshold, t.operator_velocity_threshold_rad_per_s);
  EXPECT_EQ(c.limit_gain_scale, t.operator_limit_gain_scale);
  EXPECT_EQ(c.avatar_position_threshold, t.avatar_position_threshold_rad);
  EXPECT_EQ(c.avatar_velocity_threshold, t.avatar_velocity_threshold_rad_per_s);
  EXPECT_EQ(c.avatar_limit_gain_scale, t.avatar_limit_gain_scale);
  EXPECT_EQ(c.observer_min, t.observer_amplitude_min);
  EXPECT_EQ(c.observer_max, t.observer_amplitude_max);
  EXPECT_EQ(c.observer_fall_time, t.observer_fall_time_s);
  EXPECT_EQ(c.observer_rise_time, t.observer_rise_time_s);
  EXPECT_EQ(c.observer_bin, t.observer_bin);
  EXPECT_EQ(c.nullspace_stiffness, t.null_space_stiffness_nm_per_rad);
}

}  // namespace
}  // namespace avatar_telemanip
