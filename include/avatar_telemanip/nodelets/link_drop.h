// The link between the stations drops messages "as told": a deterministic draw per message from
// (seed, tick, stream, side), so the same run drops the same messages in the synchronized mode
// (StationPlant, sync:=true) and the real-time relay (LinkRelay) drops by the same rule.
#pragma once

#include <cstdint>

namespace avatar_telemanip {
namespace nodelets {

/// A number in [0, 1) from (seed, tick, stream, side) (splitmix64); a message is dropped when it
/// is below the drop fraction.
inline double linkDropDraw(std::uint64_t seed, std::uint64_t tick, int stream, int side) {
  std::uint64_t z = seed ^ (tick * 8u + static_cast<std::uint64_t>(stream) * 2u +
                            static_cast<std::uint64_t>(side));
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

/// The tick (1 ms) of a stamp [ns], rounded.
inline std::uint64_t linkTickOfStampNs(std::uint64_t stamp_ns) {
  return (stamp_ns + 500000u) / 1000000u;
}

}  // namespace nodelets
}  // namespace avatar_telemanip
