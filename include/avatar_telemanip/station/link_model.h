// The network between the stations as the evaluations and the relays model it (ROS-free): a
// one-way delay, a fraction of lost messages drawn per message from a seed, and windows in which
// the link is cut. One model for the synchronized whole-system simulation (TeleopSystem, with the
// delay line of sync_link.h), the plants' synchronized mode and the real-time relay (LinkRelay),
// so a loss pattern given to one is the loss pattern of the others.
//
// A message is named by the tick it was sent in (its stamp, 1 ms ticks), its stream (the arm's
// messages: pose commands and feedback; the hand's: glove samples and finger brakes) and its side;
// whether it arrives depends on those and the seed only, not on the order of sending or on load.
//
// Real time: delivers() allocates nothing; it is const and may be called from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace station {

enum class LinkStream : int { kArm = 0, kHand = 1 };

struct LinkModelParameters {
  double delay_s = 0.001;     // [s] one way, [0, 10]
  double drop = 0.0;          // [1] fraction of messages lost, [0, 1]
  std::uint64_t drop_seed = 1;
  /// Windows [first tick, end tick) of sending in which nothing arrives (both ways).
  std::vector<std::pair<std::int64_t, std::int64_t>> cuts;

  /// Throws std::invalid_argument naming the field and its range.
  void validate() const;
  /// The delay in whole ticks of 1 ms, rounded.
  int delayTicks() const;
};

/// Reads <prefix>delay_ms [ms], <prefix>drop and <prefix>drop_seed (the relay's keys with an
/// empty prefix, the plants' with "link_"). Throws ParameterError naming the key and its range.
void loadLinkModelParameters(const ParameterSource& source, const std::string& prefix,
                             LinkModelParameters& p);

class LinkModel {
 public:
  /// Throws std::invalid_argument for invalid parameters.
  explicit LinkModel(const LinkModelParameters& parameters);

  /// Whether the message sent in `tick` on (stream, side) arrives.
  bool delivers(std::int64_t tick, LinkStream stream, int side) const;
  /// Whether `tick` lies in a cut window.
  bool cut(std::int64_t tick) const;
  const LinkModelParameters& parameters() const { return parameters_; }

  /// A number in [0, 1) from (seed, tick, stream, side) (splitmix64); a message is lost when it
  /// is below the drop fraction.
  static double draw(std::uint64_t seed, std::uint64_t tick, int stream, int side);
  /// The tick (1 ms) of a stamp [ns], rounded.
  static std::int64_t tickOfStampNs(std::int64_t stamp_ns);

 private:
  LinkModelParameters parameters_;
};

}  // namespace station
}  // namespace avatar_telemanip
