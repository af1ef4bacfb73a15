#include "avatar_telemanip/control/hand_mapping.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

std::string channelLabel(const HandChannel& channel, std::size_t position) {
  std::ostringstream label;
  if (channel.name.empty()) {
    label << "channel #" << position;
  } else {
    label << "channel '" << channel.name << "'";
  }
  return label.str();
}

[[noreturn]] void invalidChannel(const HandChannel& channel,
                                 std::size_t position,
                                 const std::string& what) {
  throw std::invalid_argument("HandMapping: " + channelLabel(channel, position) + ": " + what);
}

bool validGloveIndex(int index) {
  return index >= 0 && index < kGloveJoints;
}
bool validFinger(int finger) {
  return finger >= 0 && finger < kGloveFingers;
}

// Nominal ranges of the operator's joints used by the uncalibrated defaults [rad]: MCP flexion
// 80 deg, PIP + DIP flexion 160 deg, thumb MCP + IP 125 deg, thumb opposition 57 deg, pinky
// abduction 20 deg.
constexpr double kMcpRangeRad = 1.40;
constexpr double kPipDipRangeRad = 2.80;
constexpr double kThumbFlexionRangeRad = 2.20;
constexpr double kThumbOppositionRangeRad = 1.00;
constexpr double kPinkyAbductionRangeRad = 0.35;

HandChannel makeChannel(const std::string& name,
                        int finger,
                        int joint,
                        std::vector<int> extra_joints,
                        double human_range_rad,
                        double upper_rad,
                        int brake_finger) {
  HandChannel channel;
  channel.name = name;
  channel.glove_index = gloveIndex(finger, joint);
  for (int extra : extra_joints)
    channel.extra_glove_terms.emplace_back(gloveIndex(finger, extra), 1.0);
  channel.lower_rad = 0.0;
  channel.upper_rad = upper_rad;
  channel.gain = upper_rad / human_range_rad;
  channel.offset = 0.0;
  channel.finger = brake_finger;
  return channel;
}

}  // namespace

const char* toString(MapStatus status) {
  static constexpr EnumName<MapStatus> kNames[] = {
      {MapStatus::kOk, "ok"},
      {MapStatus::kWrongSize, "wrong number of values"},
      {MapStatus::kWrongTargetSize, "wrong number of targets"},
      {MapStatus::kNonFinite, "non-finite value"},
  };
  return nameOf(status, kNames);
}

HandMapping::HandMapping(std::vector<HandChannel> channels) : channels_(std::move(channels)) {
  if (channels_.empty())
    throw std::invalid_argument("HandMapping: no channels");
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const HandChannel& c = channels_[i];
    std::ostringstream what;
    if (c.name.empty()) {
      what << "empty name";
    } else if (std::count_if(channels_.begin(), channels_.end(),
                             [&](const HandChannel& o) { return o.name == c.name; }) > 1) {
      what << "name used by more than one channel";
    } else if (!validGloveIndex(c.glove_index)) {
      what << "glove_index = " << c.glove_index << " must be in [0, " << kGloveJoints << ")";
    } else if (!std::isfinite(c.gain)) {
      what << "gain = " << c.gain << " must be finite";
    } else if (!std::isfinite(c.offset)) {
      what << "offset = " << c.offset << " must be finite [rad]";
    } else if (!(std::isfinite(c.lower_rad) && std::isfinite(c.upper_rad) &&
                 c.lower_rad < c.upper_rad)) {
      what << "limits [" << c.lower_rad << ", " << c.upper_rad
           << "] must be finite with lower_rad < upper_rad";
    } else if (c.finger != -1 && !validFinger(c.finger)) {
      what << "finger = " << c.finger << " must be -1 (none) or in [0, " << kGloveFingers << ")";
    } else if (c.lower_pose == c.upper_pose) {
      what << "lower_pose and upper_pose must differ";
    } else {
      for (const auto& [index, weight] : c.extra_glove_terms) {
        if (!validGloveIndex(index)) {
          what << "extra glove index " << index << " must be in [0, " << kGloveJoints << ")";
          break;
        }
        if (!std::isfinite(weight)) {
          what << "weight of extra glove index " << index << " must be finite";
          break;
        }
      }
      for (int finger : c.extra_brake_fingers) {
        if (what.str().empty() && !validFinger(finger)) {
          what << "extra brake finger " << finger << " must be in [0, " << kGloveFingers << ")";
        }
      }
    }
    if (!what.str().empty())
      invalidChannel(c, i, what.str());
  }
}

int HandMapping::channelIndex(const std::string& name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    if (channels_[i].name == name)
      return static_cast<int>(i);
  }
  return -1;
}

double HandMapping::channelInput(int channel,
                                 const Eigen::Ref<const Eigen::VectorXd>& glove_rad) const {
  const HandChannel& c = channels_[channel];
  double u = glove_rad[c.glove_index];
  for (const auto& [index, weight] : c.extra_glove_terms)
    u += weight * glove_rad[index];
  return u;
}

MapStatus HandMapping::map(const Eigen::Ref<const Eigen::VectorXd>& glove_rad,
                           Eigen::Ref<Eigen::VectorXd> targets_rad) const {
  if (glove_rad.size() != kGloveJoints)
    return MapStatus::kWrongSize;
  if (targets_rad.size() != channels())
    return MapStatus::kWrongTargetSize;
  if (!glove_rad.allFinite())
    return MapStatus::kNonFinite;
  for (int i = 0; i < channels(); ++i) {
    const HandChannel& c = channels_[i];
    const double target = c.offset + c.gain * channelInput(i, glove_rad);
    targets_rad[i] = std::clamp(target, c.lower_rad, c.upper_rad);
  }
  return MapStatus::kOk;
}

void HandMapping::calibrate(const HandCalibration& open_hand,
                            const HandCalibration& fist,
                            const HandCalibration& thumb_opposed,
                            double min_span_rad) {
  if (!(std::isfinite(min_span_rad) && min_span_rad > 0.0)) {
    std::ostringstream msg;
    msg << "HandMapping::calibrate: min_span_rad = " << min_span_rad << " must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
  auto pose = [&](HandPose p) -> const GloveVector& {
    switch (p) {
      case HandPose::kFist:
        return fist.glove_rad;
      case HandPose::kThumbOpposed:
        return thumb_opposed.glove_rad;
      case HandPose::kOpen:
        break;
    }
    return open_hand.glove_rad;
  };
  const char* names[] = {"open hand", "fist", "thumb opposed"};
  for (const HandPose p : {HandPose::kOpen, HandPose::kFist, HandPose::kThumbOpposed}) {
    for (int i = 0; i < kGloveJoints; ++i) {
      if (!std::isfinite(pose(p)[i])) {
        std::ostringstream msg;
        msg << "HandMapping::calibrate: the " << names[static_cast<int>(p)]
            << " pose has a non-finite reading at glove index " << i;
        throw std::invalid_argument(msg.str());
      }
    }
  }
  std::vector<std::pair<double, double>> gain_offset(channels_.size());
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const HandChannel& c = channels_[i];
    const GloveVector& at_lower = pose(c.lower_pose);
    const GloveVector& at_upper = pose(c.upper_pose);
    const double u_lower = channelInput(static_cast<int>(i), at_lower);
    const double u_upper = channelInput(static_cast<int>(i), at_upper);
    const char* lower_name = names[static_cast<int>(c.lower_pose)];
    const char* upper_name = names[static_cast<int>(c.upper_pose)];
    if (!std::isfinite(u_lower) || !std::isfinite(u_upper)) {
      std::ostringstream what;
      what << "calibration: non-finite glove reading in the " << lower_name << " or " << upper_name
           << " pose";
      invalidChannel(c, i, what.str());
    }
    const double span = u_upper - u_lower;
    if (std::abs(span) < min_span_rad) {
      std::ostringstream what;
      what << "calibration: the glove input changes by only " << span << " rad between the "
           << lower_name << " and the " << upper_name << " pose (at least " << min_span_rad
           << " rad needed)";
      invalidChannel(c, i, what.str());
    }
    const double gain = (c.upper_rad - c.lower_rad) / span;
    gain_offset[i] = {gain, c.lower_rad - gain * u_lower};
  }
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    channels_[i].gain = gain_offset[i].first;
    channels_[i].offset = gain_offset[i].second;
  }
}

const std::vector<std::string>& HandMapping::svhChannelNames() {
  static const std::vector<std::string> names = {
      "thumb_flexion", "thumb_opposition", "index_distal", "index_proximal",
      "middle_distal", "middle_proximal",  "ring",         "pinky",
      "finger_spread"};
  return names;
}

const std::vector<std::string>& HandMapping::sihChannelNames() {
  static const std::vector<std::string> names = {"thumb_flexion", "thumb_opposition", "index",
                                                 "middle", "ring_pinky"};
  return names;
}

// Schunk SVH: the distal channel of index and middle drives their coupled PIP and DIP joints,
// the proximal channel the MCP; ring and pinky are one channel each for the whole finger; thumb
// flexion drives the thumb's MCP and IP, thumb opposition its rotation at the base; finger
// spread opens the fingers apart (followed by the pinky's abduction, the largest). Limits as the
// SVH's actuated joints [rad], as in config/hands/svh.yaml.
HandMapping HandMapping::defaultSvh() {
  constexpr int kThumb = 0, kIndex = 1, kMiddle = 2, kRing = 3, kPinky = 4;
  std::vector<HandChannel> c;
  c.push_back(makeChannel("thumb_flexion", kThumb, 2, {3}, kThumbFlexionRangeRad, 0.9704, kThumb));
  c.push_back(
      makeChannel("thumb_opposition", kThumb, 0, {}, kThumbOppositionRangeRad, 0.9879, kThumb));
  c.back().upper_pose = HandPose::kThumbOpposed;
  c.push_back(makeChannel("index_distal", kIndex, 2, {3}, kPipDipRangeRad, 1.334, kIndex));
  c.push_back(makeChannel("index_proximal", kIndex, 1, {}, kMcpRangeRad, 0.798, kIndex));
  c.push_back(makeChannel("middle_distal", kMiddle, 2, {3}, kPipDipRangeRad, 1.334, kMiddle));
  c.push_back(makeChannel("middle_proximal", kMiddle, 1, {}, kMcpRangeRad, 0.798, kMiddle));
  c.push_back(makeChannel("ring", kRing, 1, {2, 3}, kMcpRangeRad + kPipDipRangeRad, 0.98, kRing));
  c.push_back(
      makeChannel("pinky", kPinky, 1, {2, 3}, kMcpRangeRad + kPipDipRangeRad, 0.98, kPinky));
  c.push_back(makeChannel("finger_spread", kPinky, 0, {}, kPinkyAbductionRangeRad, 0.5829, -1));
  c.back().lower_pose = HandPose::kFist;  // fingers together
  c.back().upper_pose = HandPose::kOpen;  // fingers spread
  return HandMapping(std::move(c));
}

// Schunk SIH: one motor per finger flexes it as a whole (MCP + PIP + DIP of the glove), one
// motor drives ring and pinky together (both fingers' flexion, so each contributes half of its
// range; its current brakes both glove fingers), thumb flexion and thumb opposition as on the
// SVH. Limits [rad] as in config/hands/sih.yaml.
HandMapping HandMapping::defaultSih() {
  constexpr int kThumb = 0, kIndex = 1, kMiddle = 2, kRing = 3, kPinky = 4;
  const double finger_range = kMcpRangeRad + kPipDipRangeRad;
  std::vector<HandChannel> c;
  c.push_back(makeChannel("thumb_flexion", kThumb, 2, {3}, kThumbFlexionRangeRad, 1.5708, kThumb));
  c.push_back(
      makeChannel("thumb_opposition", kThumb, 0, {}, kThumbOppositionRangeRad, 1.5708, kThumb));
  c.back().upper_pose = HandPose::kThumbOpposed;
  c.push_back(makeChannel("index", kIndex, 1, {2, 3}, finger_range, 1.5708, kIndex));
  c.push_back(makeChannel("middle", kMiddle, 1, {2, 3}, finger_range, 1.5708, kMiddle));
  HandChannel ring_pinky =
      makeChannel("ring_pinky", kRing, 1, {2, 3}, 2.0 * finger_range, 1.5708, kRing);
  for (int joint = 1; joint <= 3; ++joint) {
    ring_pinky.extra_glove_terms.emplace_back(gloveIndex(kPinky, joint), 1.0);
  }
  ring_pinky.extra_brake_fingers = {kPinky};
  c.push_back(std::move(ring_pinky));
  return HandMapping(std::move(c));
}

}  // namespace control
}  // namespace avatar_telemanip
