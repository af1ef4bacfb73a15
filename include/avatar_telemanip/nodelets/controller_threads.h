// The threads of a controller nodelet (arm or hand), started in one order by all of them: in real
// time the publishing thread, roscpp's poll thread raised when the nodelet's plan reads the
// transport role (once per process), then the input thread and the robot-state thread; in the
// synchronized simulation (InputQueue ordered) everything stays on the nodelet's
// single-threaded queue and only the queues are set up. Also where such a nodelet's diagnostics
// are published (PeriodicDiagnostics): on its publishing thread in real time.
#pragma once

#include <string>

#include "avatar_telemanip/nodelets/deferred_publisher.h"
#include "avatar_telemanip/nodelets/input_queue.h"
#include "avatar_telemanip/nodelets/periodic_diagnostics.h"
#include "avatar_telemanip/nodelets/real_time_thread.h"

namespace avatar_telemanip {
namespace nodelets {

/// After the subscriptions and the deferred streams are set up.
inline void startControllerThreads(ThreadPlan& plan, PublishingThread& publishing,
                                   InputQueue& inputs, InputQueue& state, const std::string& who) {
  if (inputs.threaded()) {
    publishing.start(plan, ThreadRole::kPublisher, who);
    if (plan.uses(ThreadRole::kTransport))
      plan.raiseTransportThread(who);
  }
  inputs.start(plan, ThreadRole::kInputs, who);
  state.start(plan, ThreadRole::kState, who);
}

inline PeriodicDiagnostics::Options controllerDiagnostics(PublishingThread& publishing,
                                                          const InputQueue& inputs) {
  return {inputs.threaded() ? &publishing : nullptr, false};
}

}  // namespace nodelets
}  // namespace avatar_telemanip
