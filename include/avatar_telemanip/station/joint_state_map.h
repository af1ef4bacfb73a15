// Where each entry of a station's joint_states comes from (ROS-free): every movable joint of the
// station's URDF, read from an arm joint, a finger channel, or the channel (or arm joint) that a
// mimic joint follows, so robot_state_publisher draws the hands' coupled links as they move.
//
// Real time: read() allocates nothing. Threading: const after construction.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "avatar_telemanip/plant/side.h"

namespace avatar_telemanip {
namespace plant {
class StationSimulator;
}  // namespace plant

namespace station {

struct JointSource {
  /// kFixedZero: a joint nothing simulated drives (published at 0).
  enum class Kind { kArm, kFinger, kFixedZero } kind = Kind::kFixedZero;
  int side = 0;
  int index = 0;  // arm joint or finger channel
  // The joint's value is multiplier * source + offset (a mimic joint's coupling).
  double multiplier = 1.0;
  double offset_rad = 0.0;  // [rad]
};

class JointStateMap {
 public:
  /// One side's hand as the station's URDF names its joints.
  struct Hand {
    std::string end_effector;           // the URDF's prefix of the hand ("svh", "sih", ...)
    std::vector<std::string> channels;  // the finger channels' joints, in the simulator's order
  };

  /// From the station's URDF: station is its prefix ("avatar", "operator"); the arm joints are
  /// <station>/<side>/joint1..7, the channels <station>/<side>/<end_effector>/<channel>. Fixed,
  /// floating and planar joints are left out. Throws std::invalid_argument when the text is not a
  /// valid URDF.
  JointStateMap(const std::string& urdf_xml,
                const std::string& station,
                const std::array<Hand, plant::kNumSides>& hands);
  /// The simulator's hands (its end-effectors and finger channels).
  static std::array<Hand, plant::kNumSides> handsOf(const plant::StationSimulator& simulator);

  /// The joints, in the URDF model's order.
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<JointSource>& sources() const { return sources_; }

  /// The joints' positions [rad, m] and velocities [rad/s, m/s] in the simulator's state, into
  /// arrays of names().size() entries.
  void read(const plant::StationSimulator& simulator, double* position, double* velocity) const;

 private:
  std::vector<std::string> names_;
  std::vector<JointSource> sources_;
};

}  // namespace station
}  // namespace avatar_telemanip
