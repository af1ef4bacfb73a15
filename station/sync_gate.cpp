#include "avatar_telemanip/station/sync_gate.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace station {

void SyncGateParameters::validate() const {
  if (!(timeout_s > 0.0 && timeout_s <= 3600.0))
    throw std::invalid_argument("SyncGateParameters.timeout_s = " + std::to_string(timeout_s) +
                                " outside (0, 3600] s");
  if (!(start_timeout_s >= 0.0 && start_timeout_s <= 3600.0))
    throw std::invalid_argument("SyncGateParameters.start_timeout_s = " +
                                std::to_string(start_timeout_s) + " outside [0, 3600] s");
  if (link_delay_ticks < 1 || link_delay_ticks > 1000000)
    throw std::invalid_argument("SyncGateParameters.link_delay_ticks = " +
                                std::to_string(link_delay_ticks) + " outside [1, 1000000]");
}

SyncGate::SyncGate() = default;

SyncGate::SyncGate(const SyncGateParameters& parameters, double now_s)
    : parameters_(parameters), created_s_(now_s) {
  parameters_.validate();
}

void SyncGate::answered(int side, SyncInput which, std::int64_t tick) {
  Input& in = input(side, which);
  in.tick = tick;
  in.answered = true;
  in.lost = false;
}

bool SyncGate::answers(int side, SyncInput which, std::int64_t tick) const {
  return input(side, which).tick == tick;
}

void SyncGate::remoteFrame(std::int64_t tick) {
  remote_received_tick_ = std::max(remote_received_tick_, tick);
  remote_lost_ = false;
}

void SyncGate::stepping(double now_s) {
  step_started_s_ = now_s;
  if (pending_tick_ >= 0)
    wall_.wait_s += now_s - closed_at_s_;
}

void SyncGate::published(std::int64_t tick, double now_s) {
  pending_tick_ = tick;
  closed_ = false;
  waiting_since_s_ = now_s;
  wall_.step_s += now_s - step_started_s_;
}

void SyncGate::answersTaken(double now_s) {
  wall_.answer_s += now_s - waiting_since_s_;
  closed_at_s_ = now_s;
  closed_ = true;
}

bool SyncGate::startDue(bool connected, double now_s) const {
  return connected || startWaitS(now_s) > parameters_.start_timeout_s;
}

bool SyncGate::missing(int side, SyncInput which, std::int64_t k) const {
  const Input& in = input(side, which);
  return in.waitedFor() && in.tick != k;
}

bool SyncGate::localReady(std::int64_t k) const {
  for (int s = 0; s < plant::kNumSides; ++s) {
    for (int i = 0; i < kNumSyncInputs; ++i) {
      if (missing(s, static_cast<SyncInput>(i), k))
        return false;
    }
  }
  return true;
}

bool SyncGate::remoteReady(std::int64_t next) const {
  const std::int64_t due = next - parameters_.link_delay_ticks;
  return remote_lost_ || due < 0 || remote_received_tick_ >= due;
}

bool SyncGate::mayStep() const {
  return pending_tick_ >= 0 && closed_ && localReady(pending_tick_) &&
         remoteReady(pending_tick_ + 1);
}

bool SyncGate::giveUpStalled(double now_s) {
  if (pending_tick_ < 0)
    return false;
  const std::int64_t k = pending_tick_;
  // Until the remote plant's first frame came (it may still be starting), the start bound.
  const double bound_s = remote_received_tick_ < 0 && !remoteReady(k + 1)
                             ? parameters_.start_timeout_s
                             : parameters_.timeout_s;
  if (!closed_ || now_s - waiting_since_s_ < bound_s)
    return false;
  ++counters_.missed_ticks;
  if (!remoteReady(k + 1)) {
    ++counters_.stalled_remote;
    remote_lost_ = true;
  }
  for (int s = 0; s < plant::kNumSides; ++s) {
    if (missing(s, SyncInput::kArmCommand, k)) {
      ++counters_.stalled_arm[static_cast<std::size_t>(s)];
      input(s, SyncInput::kArmCommand).lost = true;
    }
    const bool fingers = missing(s, SyncInput::kFingerCommand, k);
    const bool brakes = missing(s, SyncInput::kGloveBrakes, k);
    if (fingers || brakes) {
      ++counters_.stalled_hand[static_cast<std::size_t>(s)];
      input(s, SyncInput::kFingerCommand).lost |= fingers;
      input(s, SyncInput::kGloveBrakes).lost |= brakes;
    }
  }
  return true;
}

}  // namespace station
}  // namespace avatar_telemanip
