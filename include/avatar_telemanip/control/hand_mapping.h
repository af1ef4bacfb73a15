// Glove-to-robot-hand joint mapping (paper section 4.2; ROS-free).
//
// The glove gives 20 finger joint readings [rad], 4 per finger: index = 4 finger + joint, finger
// 0..4 = thumb, index, middle, ring, pinky; joint 0 = abduction (thumb: opposition), joints
// 1..3 = flexion from proximal to distal. Each actuated channel of a robot hand takes one glove
// reading, optionally plus weighted further readings, and maps it linearly, clamped to the
// channel's limits:
//
//   u = glove[glove_index] + sum_j weight_j glove[index_j]
//   target = clamp(offset + gain u, lower_rad, upper_rad)
//
// calibrate() sets gain and offset from three operator poses so that each channel's
// `lower_pose` reading maps to lower_rad and its `upper_pose` reading to upper_rad (by default
// open hand -> lower = open, fist -> upper = closed).
//
// The avatar hands' channels, their limits and glove inputs are those of their description files
// (config/hands/svh.yaml: the Schunk SVH, right, 9 channels; config/hands/sih.yaml: the Schunk
// SIH, left, 5 channels): fromDescription().
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "avatar_telemanip/control/station_contract.h"
#include "avatar_telemanip/plant/hand_description.h"

namespace avatar_telemanip {
namespace control {

constexpr int kGloveJoints = 20;  // SenseGlove readings per hand
constexpr int kGloveJointsPerFinger = 4;
using GloveVector = Eigen::Matrix<double, kGloveJoints, 1>;

/// Glove reading index of `joint` (0 abduction/opposition, 1..3 flexion) of `finger` (0..4).
constexpr int gloveIndex(int finger, int joint) {
  return kGloveJointsPerFinger * finger + joint;
}

/// Calibration poses of the operator's hand.
enum class HandPose {
  kOpen,          // flat hand, fingers spread, thumb beside the index in the palm's plane
  kFist,          // fingers and thumb flexed, fingers together
  kThumbOpposed,  // thumb rotated across the palm toward the pinky base, fingers open
};

struct HandChannel {
  std::string name;        // actuated joint of the robot hand (see the list above)
  int glove_index = 0;     // main glove reading, [0, 20)
  double gain = 1.0;       // [rad per rad of u], finite
  double offset = 0.0;     // [rad], finite
  double lower_rad = 0.0;  // channel limits [rad], lower < upper
  double upper_rad = 0.0;
  int finger = -1;  // finger whose glove brake this channel's current drives, -1 none
  std::vector<std::pair<int, double>> extra_glove_terms;  // (glove index, weight) added to u
  HandPose lower_pose = HandPose::kOpen;                  // calibration pose that maps to lower_rad
  HandPose upper_pose = HandPose::kFist;                  // calibration pose that maps to upper_rad
  std::vector<int> extra_brake_fingers;  // further fingers braked by this current (SIH ring_pinky)
};

/// One recorded operator pose: the glove readings [rad].
struct HandCalibration {
  GloveVector glove_rad = GloveVector::Zero();
};

enum class MapStatus {
  kOk,
  kWrongSize,        // input does not have the expected number of values
  kWrongTargetSize,  // output does not have one value per channel
  kNonFinite,        // input has a NaN or inf
};
const char* toString(MapStatus status);

class HandMapping {
 public:
  /// Validates every channel; throws std::invalid_argument naming the channel (by name, or by
  /// position if the name is empty) and the bad field.
  explicit HandMapping(std::vector<HandChannel> channels);

  int channels() const { return static_cast<int>(channels_.size()); }
  const HandChannel& channel(int i) const { return channels_.at(i); }
  const std::vector<HandChannel>& channelList() const { return channels_; }
  /// Index of the channel called `name`, -1 if there is none.
  int channelIndex(const std::string& name) const;

  /// Maps 20 glove readings [rad] to one target per channel [rad]. A glove vector of another
  /// size, a target vector of another size, or a non-finite reading leaves `targets_rad`
  /// untouched (the hand holds its last valid target) and says why. Allocation-free.
  MapStatus map(const Eigen::Ref<const Eigen::VectorXd>& glove_rad,
                Eigen::Ref<Eigen::VectorXd> targets_rad) const;

  /// The channel's input u for a glove vector of 20 readings (no size check).
  double channelInput(int channel, const Eigen::Ref<const Eigen::VectorXd>& glove_rad) const;

  /// Sets every channel's gain and offset so that its lower_pose reading maps to lower_rad and
  /// its upper_pose reading to upper_rad. Throws std::invalid_argument if a pose has a
  /// non-finite reading (naming the pose and glove index) or, naming the channel, if u changes
  /// by less than min_span_rad between its two poses (the operator did not move that joint);
  /// then no channel is changed.
  void calibrate(const HandCalibration& open_hand,
                 const HandCalibration& fist,
                 const HandCalibration& thumb_opposed,
                 double min_span_rad = 0.05);

  /// The mapping a hand description gives (config/hands/<hand>.yaml, plant::readHandDescription):
  /// per channel its limits, the glove readings it sums, the nominal span of that sum (the
  /// uncalibrated gain), its calibration poses and the fingers whose brakes its current
  /// switches. Throws std::invalid_argument naming a channel the constructor refuses.
  static HandMapping fromDescription(const plant::HandDescription& hand);

 private:
  std::vector<HandChannel> channels_;
};

}  // namespace control
}  // namespace avatar_telemanip
