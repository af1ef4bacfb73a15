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

HandPose poseNamed(const std::string& name) {
  if (name == "fist")
    return HandPose::kFist;
  if (name == "thumb_opposed")
    return HandPose::kThumbOpposed;
  return HandPose::kOpen;  // the description admits only these three names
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

HandMapping HandMapping::fromDescription(const plant::HandDescription& hand) {
  std::vector<HandChannel> channels;
  for (const plant::HandChannelDescription& d : hand.channels) {
    HandChannel c;
    c.name = d.name;
    c.lower_rad = d.lower_rad;
    c.upper_rad = d.upper_rad;
    if (!d.glove.readings.empty()) {
      c.glove_index = d.glove.readings.front();
      for (std::size_t i = 1; i < d.glove.readings.size(); ++i)
        c.extra_glove_terms.emplace_back(d.glove.readings[i], 1.0);
    }
    // Uncalibrated: u = 0 (the open glove) maps to the lower limit, u = range to the upper one.
    c.gain = d.glove.range_rad > 0.0 ? (d.upper_rad - d.lower_rad) / d.glove.range_rad : 0.0;
    c.offset = d.lower_rad;
    c.lower_pose = poseNamed(d.glove.lower_pose);
    c.upper_pose = poseNamed(d.glove.upper_pose);
    if (!d.brake_fingers.empty()) {
      c.finger = d.brake_fingers.front();
      c.extra_brake_fingers.assign(d.brake_fingers.begin() + 1, d.brake_fingers.end());
    }
    channels.push_back(std::move(c));
  }
  return HandMapping(std::move(channels));  // validates, naming the channel
}

}  // namespace control
}  // namespace avatar_telemanip
