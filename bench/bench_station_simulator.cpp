// One station step of StationSimulator (1 ms of simulated time) for the avatar station (two
// arms, both hands' driven fingers, the table, contact) and the operator station (two arms with
// the simulated human following a scenario), beside a reference measured in the same run: one
// 1 ms SemiExplicitEuler step of a bare 7-body Simbody pin chain (PLATFORM.md measured about
// 14 us for it on an idle machine), so a loaded machine shows in both figures alike. The arms
// are held by a joint PD (in torque control throughout: a run where a reflex stopped an arm is
// reported as an error); the counters give the integrator's steps and the force evaluations (each
// a full dynamics evaluation of the world) per tick, so the time per evaluation can be read off.
//
// Run: build-<name>/devel/lib/avatar_telemanip/bench_station_simulator (or wherever catkin puts
// it) from the source root; the URDFs come from AVATAR_TELEMANIP_URDF_DIR or the build's
// devel/share/avatar_telemanip/urdf.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "reference_pin_chain.h"

namespace {

using avatar_telemanip::Vector7d;
using namespace avatar_telemanip::plant;

std::string sourceDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_SOURCE_DIR");
  return env ? env : ".";
}

std::string urdfDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_URDF_DIR");
  return env ? env : "build/devel/share/avatar_telemanip/urdf";
}

void BM_ReferencePinChainStep(benchmark::State& state) {
  avatar_telemanip::bench::ReferencePinChain chain;
  for (auto _ : state)
    benchmark::DoNotOptimize(chain.step());
}
BENCHMARK(BM_ReferencePinChainStep)->Unit(benchmark::kMicrosecond);

// kAvatarVaseNoContact: the vase world with contact switched off (the same bodies and fingers,
// no contact surfaces): beside kAvatarVase it gives what contact costs in a step.
// kAvatarVaseCoupled: the vase world with the hands' coupled joints simulated
// (finger_couplings: 17 more bodies, each on a coordinate coupler).
enum class World { kAvatarFull, kAvatarVase, kAvatarVaseNoContact, kAvatarVaseCoupled, kOperator };

void BM_StationStep(benchmark::State& state,
                    World world,
                    StationSimulatorConfig::Integrator integrator) {
  const bool avatar = world != World::kOperator;
  StationSimulatorConfig config = StationSimulatorConfig::load(
      avatar ? StationKind::kAvatar : StationKind::kOperator, sourceDir(),
      urdfDir() + (avatar ? "/avatar.urdf" : "/operator.urdf"));
  config.integrator = integrator;
  const Scenario scenario =
      Scenario::fromFile(sourceDir() + (avatar ? "/config/scenarios/vase_place_harsh.yaml"
                                               : "/config/scenarios/waving.yaml"));
  if (world == World::kAvatarVase || world == World::kAvatarVaseNoContact ||
      world == World::kAvatarVaseCoupled)
    config.applyScenario(scenario);
  if (world == World::kAvatarVaseCoupled)
    config.finger_couplings = true;
  if (world == World::kAvatarVaseNoContact)
    config.contact.enabled = false;
  if (world == World::kAvatarFull) {
    // Every object on the table; the vase's default place is under the right hand's home, so it
    // stands further out here.
    for (WorldObject& object : config.objects)
      if (object.name == "vase")
        object.pose_torso_object.translation().y() = -0.45;
  }
  StationSimulator sim(config);
  if (!avatar)
    sim.setScenario(&scenario);
  // The fingers close a little (more and the left hand's finger tips reach the table at home).
  Eigen::VectorXd left_fingers = Eigen::VectorXd::Constant(
      static_cast<Eigen::Index>(sim.fingerChannels(Side::kLeft).size()), 0.1);
  Eigen::VectorXd right_fingers = Eigen::VectorXd::Constant(
      static_cast<Eigen::Index>(sim.fingerChannels(Side::kRight).size()), 0.1);
  // Each arm is held by a joint PD around its home joints with a small 0.5 Hz oscillation on
  // top (gravity compensation is the plant's), as a controller would hold it: the arms keep
  // moving and stay in torque control (an arm stopped by a reflex costs more, its brakes
  // need the mass matrix every tick, and would not be a station at work).
  std::int64_t k = 0;
  for (auto _ : state) {
    const double wave = 0.01 * std::sin(2.0 * M_PI * 0.5 * 1e-3 * static_cast<double>(k));
    for (Side side : {Side::kLeft, Side::kRight}) {
      const ArmState& arm = sim.armState(side);
      const Vector7d target = config.home_q[static_cast<int>(side)].array() + wave;
      const Vector7d tau = 60.0 * (target - arm.q) - 6.0 * arm.qd;
      sim.arm(side).setTorqueCommand(tau);
    }
    if (avatar) {
      sim.setFingerTargets(Side::kLeft, left_fingers);
      sim.setFingerTargets(Side::kRight, right_fingers);
    }
    sim.step();
    ++k;
  }
  int moving = 0;
  for (Side side : {Side::kLeft, Side::kRight})
    moving += sim.armState(side).mode == ArmMode::kMoving ? 1 : 0;
  if (moving != 2)
    state.SkipWithError("an arm left torque control (reflex): the figure would not be a station "
                        "at work");
  const StationSimulator::IntegratorStatistics st = sim.integratorStatistics();
  const double ticks = static_cast<double>(sim.tick());
  state.counters["contact_surfaces"] = sim.contactSurfaceCount();
  state.counters["steps_per_tick"] = static_cast<double>(st.steps_taken) / ticks;
  state.counters["evaluations_per_tick"] = static_cast<double>(st.force_evaluations) / ticks;
  state.counters["real_time_factor"] = benchmark::Counter(
      1e-3 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_StationStep,
                  avatar_all_objects_see,
                  World::kAvatarFull,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  avatar_vase_see,
                  World::kAvatarVase,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  avatar_vase_coupled_fingers_see,
                  World::kAvatarVaseCoupled,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  avatar_vase_see2,
                  World::kAvatarVase,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  avatar_vase_no_contact_see2,
                  World::kAvatarVaseNoContact,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler2)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  operator_waving_see,
                  World::kOperator,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationStep,
                  operator_waving_see2,
                  World::kOperator,
                  StationSimulatorConfig::Integrator::kSemiExplicitEuler2)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
