// A robot hand as its description file says (config/hands/<hand>.yaml, ROS-free): the actuated
// channels with their limits, the fingers whose glove brakes their motor currents switch, the
// joints coupled to them, and the operator's glove readings each channel follows. The file is
// the one source of all of it: scripts/make_urdf.py writes the URDF's mimic joints from it, the
// simulator builds the hand's bodies and servos from it (plant/hand_model.cpp), and the glove
// mapping (control::HandMapping::fromDescription) takes the channels and their glove inputs.
#pragma once

#include <string>
#include <vector>

namespace avatar_telemanip {
namespace plant {

constexpr int kHandFingers = 5;  // thumb, index, middle, ring, pinky

/// A joint that follows its channel (URDF mimic): q = multiplier * q_channel + offset [rad].
struct HandCoupling {
  std::string joint;  // URDF joint name relative to the arm prefix
  double multiplier = 1.0;
  double offset = 0.0;
};

/// The glove readings a channel follows (uncalibrated): u = sum of `readings`; the channel's
/// target is lower + (upper - lower) * u / range_rad, clamped to its limits. Poses name the
/// operator's calibration poses that map to the lower and upper limit (open, fist,
/// thumb_opposed).
struct HandGloveInput {
  std::vector<int> readings;  // glove indices 4 * finger + joint (0 abduction, 1..3 flexion)
  double range_rad = 0.0;     // nominal span of u between the two poses [rad], > 0
  std::string lower_pose = "open";
  std::string upper_pose = "fist";
};

struct HandChannelDescription {
  std::string name;
  std::string joint;  // URDF joint name relative to the arm prefix
  double lower_rad = 0.0, upper_rad = 0.0;
  double velocity_rad_per_s = 0.0, effort_nm = 0.0;
  std::vector<int> fingers;        // 0..4
  std::vector<int> brake_fingers;  // `brake_fingers` when given, else `fingers`
  std::vector<HandCoupling> coupled;
  HandGloveInput glove;
};

struct HandDescription {
  std::string hand;  // the file's `hand`
  std::vector<HandChannelDescription> channels;  // in the file's order
};

/// Index of a finger name (thumb .. pinky), -1 if it is none.
int handFingerIndex(const std::string& name);

/// Reads and checks a hand file. Throws std::invalid_argument naming the file, the channel and
/// the key that is missing or wrong (a finger or pose that does not exist, a reading outside
/// the glove, limits not lower < upper, a non-finite or non-positive number).
HandDescription readHandDescription(const std::string& path);

}  // namespace plant
}  // namespace avatar_telemanip
