// StationPlant in real time: the loop thread that owns the simulator and steps it every 1 ms
// of the steady clock, taking the callback threads' newest inputs at the top of each tick
// (station_plant.h, Threading model). Nothing on this path allocates, locks or logs.
#include "station_plant.h"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "avatar_telemanip/nodelets/fixed_rate_schedule.h"

namespace avatar_telemanip {
namespace nodelets {

void StationPlantNodelet::loop() {
  threads_.applyOnThisThread(ThreadRole::kLoop, "StationPlant");
  const auto period = std::chrono::microseconds(1000);
  const auto min_answer = steadyDuration(min_answer_time_s_);
  FixedRateSchedule schedule(period, steadyDuration(overrun_resync_s_));
  auto published = schedule.start() - period;
  auto last_wake = schedule.start();
  std::int64_t ticks = 0;
  while (running_.load(std::memory_order_relaxed) && ros::ok()) {
    const auto wake = schedule.sleep(overruns_);
    wake_lateness_.record(
        std::chrono::duration_cast<std::chrono::nanoseconds>(wake - schedule.target()).count());
    if (ticks > 0)
      period_error_.record(std::abs(
          std::chrono::duration_cast<std::chrono::nanoseconds>(wake - last_wake - period).count()));
    last_wake = wake;
    // Catching up, this tick follows the last states too soon for any controller to answer
    // them: a missing command is this loop's lateness, not the controller's.
    const bool excuse = wake - published < min_answer;
    tick(schedule.target(), ticks % joint_state_every_ == 0, ticks % objects_every_ == 0, excuse);
    published = SteadyClock::now();
    tick_cost_.record(std::chrono::duration_cast<std::chrono::nanoseconds>(published - wake).count());
    ++ticks;
  }
}

void StationPlantNodelet::tick(SteadyClock::time_point due, bool publish_joints,
                               bool publish_objects, bool excuse_missed) {
  if (inject_stall_.exchange(false))
    std::this_thread::sleep_for(std::chrono::milliseconds(kInjectedStallMs));
  takeRealTimeInputs();
  if (excuse_missed) {
    late_ticks_.fetch_add(1, std::memory_order_relaxed);
    for (int s = 0; s < plant::kNumSides; ++s)
      simulator_->arm(static_cast<plant::Side>(s)).excuseMissedCommand();
  }
  if (!guardedStep())
    return;
  // The sample time of this tick's state is its grid point: the ticks a late loop runs back to
  // back each stand for 1 ms of the robot. Stamped when they ran (microseconds apart), they made
  // the controllers differentiate over microseconds: the operator's pose commands after a stall
  // of its plant came 0.1 ms apart for 1 ms of hand motion each, and the avatar's feed-forward of
  // their velocity and acceleration stopped its wrist on the velocity reflex.
  const ros::Time now = ros::Time::now();
  const double late_s = std::chrono::duration<double>(SteadyClock::now() - due).count();
  publishState(late_s > 0.0 && late_s < now.toSec() ? now - ros::Duration(late_s) : now,
               publish_joints, publish_objects);
}

bool StationPlantNodelet::guardedStep() {
  if (step_failed_.load(std::memory_order_acquire))
    return false;
  const char* what = nullptr;
  try {
    if (inject_step_failure_.exchange(false))
      throw std::runtime_error("injected step failure (~inject_step_failure)");
    simulator_->step();
    return true;
  } catch (const std::exception& e) {
    what = e.what();
  } catch (...) {
    what = "an exception that is not a std::exception";
  }
  std::strncpy(step_failure_what_.data(), what, step_failure_what_.size() - 1);
  step_failure_what_.back() = '\0';
  step_failed_.store(true, std::memory_order_release);
  return false;
}

void StationPlantNodelet::takeRealTimeInputs() {
  for (int s = 0; s < plant::kNumSides; ++s) {
    Arm& arm = arms_[s];
    plant::ArmInterface& iface = simulator_->arm(static_cast<plant::Side>(s));
    if (arm.recover_request.exchange(0) == 1) {
      arm.recover_result.store(iface.recover() ? 1 : 2);
    }
    if (arm.commands->pull())
      applyTorqueCommand(s, arm.commands->latest());
    if (arm.finger_commands->pull())
      applyFingerCommand(s, arm.finger_commands->latest());
    if (arm.glove_brakes->pull())
      simulator_->setGloveBrakes(static_cast<plant::Side>(s), arm.glove_brakes->latest());
  }
}

}  // namespace nodelets
}  // namespace avatar_telemanip
