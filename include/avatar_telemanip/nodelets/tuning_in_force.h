// A dynamic_reconfigure callback's refusal: the server keeps, and reports to every client, the
// config the callback leaves behind. A refused config is therefore replaced by the one in force;
// otherwise the refused value would ride along with, and sink, every later change.
#pragma once

#include <stdexcept>
#include <string>

#include <ros/console.h>

namespace avatar_telemanip {
namespace nodelets {

template <typename Config>
class TuningInForce {
 public:
  explicit TuningInForce(const Config& initial) : in_force_(initial) {}

  /// Calls apply() (which throws std::invalid_argument naming what it refuses); on success
  /// `config` is the one in force, on a refusal the error is logged (naming `who`) and `config`
  /// is set back to the one in force.
  template <typename Apply>
  void apply(Config& config, const std::string& who, Apply apply) {
    try {
      apply();
      in_force_ = config;
    } catch (const std::invalid_argument& e) {
      ROS_ERROR("%s: tuning refused: %s", who.c_str(), e.what());
      config = in_force_;
    }
  }

 private:
  Config in_force_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
