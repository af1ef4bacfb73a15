// The station contract (DESIGN.md): what crosses between the operator and the avatar station,
// per side, in the common hand frame (ROS-free). HandPoseCommand.msg, GloveState.msg,
// AvatarFeedback.msg and FingerBrakes.msg carry the same; the nodelets convert, TeleopSystem's
// link carries these structs.
//  - operator -> avatar: the operator's hand pose (the avatar hand's goal), 1 kHz, stamped with
//    the operator's sample time and a sequence number; the glove's finger joint readings.
//  - avatar -> operator: feedback at 1 kHz (the F/T wrench, bias- and gravity-corrected, and the
//    arm's own external-wrench estimate, both in the hand frame; the avatar joints for the
//    predictive model; the controller's state; the stamp of the last command applied); per
//    finger, the contact signal that switches the glove brake.
// Allocation-free types (FixedName for names), so the 1 kHz paths copy them freely.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/fixed_name.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

constexpr int kGloveFingers = 5;  // thumb, index, middle, ring, pinky

// --- operator -> avatar ------------------------------------------------------------------

/// One command: the operator's hand pose (common hand frame) in the torso frame.
struct PoseCommand {
  Eigen::Vector3d position_torso_hand_m = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond orientation_torso_hand = Eigen::Quaterniond::Identity();
  FixedName frame_id;         // frame the pose is expressed in
  std::int64_t stamp_ns = 0;  // [ns] the operator's sample time
  /// [ns] when the receiver took the command in (ROS: the subscription's receipt time), on the
  /// stamps' clock; 0: unknown. A stamp is "in the future" against the later of this and the
  /// check's time: the controller checks at its robot state's stamp, which on a loaded machine
  /// can lie well before the moment a command stamped "now" arrived.
  std::int64_t receipt_ns = 0;
  std::uint64_t sequence = 0;  // increasing per operator session
  FixedName publisher_id;      // who sent it (ROS: the publisher's caller id)
  int publisher_count = 0;     // publishers the subscriber sees on the topic (0: unknown)
};

constexpr int kMaxGloveSampleJoints = 32;

/// One glove message as received: the joint count is kept so a wrong size can be refused.
struct GloveSample {
  std::array<double, kMaxGloveSampleJoints> joints_rad{};  // [rad], the first `joints` valid
  int joints = 0;             // number of readings received (may exceed the capacity)
  std::int64_t stamp_ns = 0;  // operator's sample time [ns]
  /// [ns] when the receiver took the sample in (ROS: the subscription's receipt time), on the
  /// stamps' clock; 0: unknown. "In the future" is judged against the later of this and the
  /// hand state the sample is checked at (as for the arm's pose commands).
  std::int64_t receipt_ns = 0;
  std::uint64_t sequence = 0;

  /// Copies up to kMaxGloveSampleJoints readings and records the received count.
  void assign(const double* values, std::size_t count);
};

// --- avatar -> operator ------------------------------------------------------------------

/// State of the avatar arm controller, as it reports it.
enum class AvatarArmState : std::uint8_t { kHolding, kFadingIn, kFollowing, kStopped };

struct AvatarFeedback {
  FixedName frame_id;                      // frame of the wrenches (the hand frame)
  int joint_count = kArmDof;               // joints the message carried (q_rad holds kArmDof)
  std::uint64_t sequence = 0;              // avatar's sample counter, increasing
  /// Drawn by the avatar arm station at its start (nonzero): a restart is told by it, whatever
  /// the transport (a new connection, or a relay that keeps its own).
  std::uint64_t session = 0;
  std::int64_t stamp_ns = 0;               // avatar sample time [ns] (avatar clock)
  std::int64_t last_command_stamp_ns = 0;  // stamp of the last operator pose applied [ns]
  Vector6d sensor_wrench_in_hand = Vector6d::Zero();  // wrist F/T, corrected [N, Nm]
  /// The wrist sensor's last sample is older than its age bound or was invalid: the wrenches
  /// are not to be felt (the avatar sends zero sensor wrench then).
  bool sensor_stale = false;
  double sensor_age_s = 0.0;  // [s] of the sample behind sensor_wrench_in_hand
  Vector6d panda_wrench_in_hand = Vector6d::Zero();   // arm's external-wrench estimate [N, Nm]
  Vector7d q_rad = Vector7d::Zero();                  // measured avatar joints [rad]
  AvatarArmState state = AvatarArmState::kHolding;
};

struct BrakeSample {
  std::array<bool, kGloveFingers> brake{};  // thumb, index, middle, ring, pinky
  std::int64_t stamp_ns = 0;                // avatar's time of the hand state it answers [ns]
};

}  // namespace control
}  // namespace avatar_telemanip
