#include "avatar_telemanip/station/joint_state_map.h"

#include <cstddef>
#include <map>
#include <stdexcept>

#include <urdf_parser/urdf_parser.h>

#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace station {

JointStateMap::JointStateMap(const std::string& urdf_xml,
                             const std::string& station,
                             const std::array<Hand, plant::kNumSides>& hands) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model)
    throw std::invalid_argument("robot_description is not a valid URDF");
  std::map<std::string, JointSource> direct;  // arm joints and channel joints
  for (int s = 0; s < plant::kNumSides; ++s) {
    const std::string prefix = station + "/" + plant::toString(static_cast<plant::Side>(s)) + "/";
    for (int j = 0; j < kArmDof; ++j) {
      JointSource src;
      src.kind = JointSource::Kind::kArm;
      src.side = s;
      src.index = j;
      direct[prefix + "joint" + std::to_string(j + 1)] = src;
    }
    const Hand& hand = hands[static_cast<std::size_t>(s)];
    for (std::size_t c = 0; c < hand.channels.size(); ++c) {
      JointSource src;
      src.kind = JointSource::Kind::kFinger;
      src.side = s;
      src.index = static_cast<int>(c);
      direct[prefix + hand.end_effector + "/" + hand.channels[c]] = src;
    }
  }
  for (const auto& entry : model->joints_) {
    const urdf::Joint& joint = *entry.second;
    if (joint.type == urdf::Joint::FIXED || joint.type == urdf::Joint::FLOATING ||
        joint.type == urdf::Joint::PLANAR) {
      continue;
    }
    JointSource src;
    auto it = direct.find(joint.name);
    if (it != direct.end()) {
      src = it->second;
    } else if (joint.mimic) {
      auto followed = direct.find(joint.mimic->joint_name);
      if (followed != direct.end()) {
        src = followed->second;
        src.multiplier = joint.mimic->multiplier;
        src.offset_rad = joint.mimic->offset;
      }
    }
    names_.push_back(joint.name);
    sources_.push_back(src);
  }
}

std::array<JointStateMap::Hand, plant::kNumSides> JointStateMap::handsOf(
    const plant::StationSimulator& simulator) {
  std::array<Hand, plant::kNumSides> hands;
  for (int s = 0; s < plant::kNumSides; ++s) {
    Hand& hand = hands[static_cast<std::size_t>(s)];
    hand.end_effector = simulator.config().end_effector[static_cast<std::size_t>(s)];
    hand.channels = simulator.fingerChannelNames(static_cast<plant::Side>(s));
  }
  return hands;
}

void JointStateMap::read(const plant::StationSimulator& simulator,
                         double* position,
                         double* velocity) const {
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    const JointSource& src = sources_[i];
    double q = 0.0, qd = 0.0;
    if (src.kind == JointSource::Kind::kArm) {
      const plant::ArmState& state = simulator.armState(static_cast<plant::Side>(src.side));
      q = state.q[src.index];
      qd = state.qd[src.index];
    } else if (src.kind == JointSource::Kind::kFinger) {
      const plant::FingerChannelState& channel =
          simulator.fingerChannels(static_cast<plant::Side>(src.side))[src.index];
      q = channel.position_rad;
      qd = channel.velocity_rad_per_s;
    }
    position[i] = src.multiplier * q + src.offset_rad;
    velocity[i] = src.multiplier * qd;
  }
}

}  // namespace station
}  // namespace avatar_telemanip
