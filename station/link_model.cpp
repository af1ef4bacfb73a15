#include "avatar_telemanip/station/link_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace station {

void LinkModelParameters::validate() const {
  if (!(delay_s >= 0.0 && delay_s <= 10.0))
    throw std::invalid_argument("LinkModelParameters.delay_s = " + std::to_string(delay_s) +
                                " outside [0, 10] s");
  if (!(drop >= 0.0 && drop <= 1.0))
    throw std::invalid_argument("LinkModelParameters.drop = " + std::to_string(drop) +
                                " outside [0, 1]");
  for (const auto& cut : cuts) {
    if (cut.first < 0 || cut.second <= cut.first)
      throw std::invalid_argument("LinkModelParameters.cuts: window [" +
                                  std::to_string(cut.first) + ", " + std::to_string(cut.second) +
                                  ") must have 0 <= first < end");
  }
}

int LinkModelParameters::delayTicks() const {
  return static_cast<int>(std::lround(delay_s * 1000.0));
}

void loadLinkModelParameters(const ParameterSource& source, const std::string& prefix,
                             LinkModelParameters& p) {
  double delay_ms = p.delay_s * 1000.0;
  readOptional(source, prefix + "delay_ms", delay_ms, 0.0, 10000.0);
  p.delay_s = delay_ms / 1000.0;
  readOptional(source, prefix + "drop", p.drop, 0.0, 1.0);
  int seed = static_cast<int>(p.drop_seed);
  readOptional(source, prefix + "drop_seed", seed, 0, 2147483647);
  p.drop_seed = static_cast<std::uint64_t>(seed);
}

LinkModel::LinkModel(const LinkModelParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

bool LinkModel::cut(std::int64_t tick) const {
  for (const auto& window : parameters_.cuts)
    if (tick >= window.first && tick < window.second)
      return true;
  return false;
}

bool LinkModel::delivers(std::int64_t tick, LinkStream stream, int side) const {
  if (cut(tick))
    return false;
  if (parameters_.drop <= 0.0)
    return true;
  return draw(parameters_.drop_seed, static_cast<std::uint64_t>(tick), static_cast<int>(stream),
              side) >= parameters_.drop;
}

double LinkModel::draw(std::uint64_t seed, std::uint64_t tick, int stream, int side) {
  std::uint64_t z = seed ^ (tick * 8u + static_cast<std::uint64_t>(stream) * 2u +
                            static_cast<std::uint64_t>(side));
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

std::int64_t LinkModel::tickOfStampNs(std::int64_t stamp_ns) {
  return (stamp_ns + 500000) / 1000000;
}

}  // namespace station
}  // namespace avatar_telemanip
