// teleop_trace: the joint trajectories of one synchronized run of the whole system
// (system::TeleopSystem), tick by tick, for comparison with the nodelets' synchronized run
// (sim.launch sync:=true) of the same task: both run the same station objects (station/), so
// from the same start they must agree at every tick.
//
// Usage: teleop_trace --source-dir DIR --urdf-dir DIR --scenario NAME [--scenario-start S]
//        [--delay-ms D] [--ticks N] --output FILE
// FILE: one line per arm and tick, "<station>/<side> <tick> q1..q7 qd1..qd7", every number as a
// C hexadecimal float (exact), for ticks 1..N (the state after each step, as ArmState.tick).
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/command_line.h"
#include "avatar_telemanip/system/teleop_system.h"

namespace at = avatar_telemanip;

namespace {

void writeArm(std::FILE* out, const char* name, std::int64_t tick,
              const at::plant::ArmState& state) {
  std::fprintf(out, "%s %lld", name, static_cast<long long>(tick));
  for (int j = 0; j < at::kArmDof; ++j)
    std::fprintf(out, " %a", state.q[j]);
  for (int j = 0; j < at::kArmDof; ++j)
    std::fprintf(out, " %a", state.qd[j]);
  std::fputc('\n', out);
}

}  // namespace

int main(int argc, char** argv) {
  std::string source_dir, urdf_dir, scenario_name, output;
  double scenario_start_s = 0.0, delay_ms = 1.0, ticks = 3000.0;
  try {
    at::system::ArgumentWalker args(argc, argv);
    while (args.next()) {
      if (args.is("--source-dir"))
        source_dir = args.value();
      else if (args.is("--urdf-dir"))
        urdf_dir = args.value();
      else if (args.is("--scenario"))
        scenario_name = args.value();
      else if (args.is("--output"))
        output = args.value();
      else if (args.is("--scenario-start"))
        scenario_start_s = args.number(0.0, 3600.0);
      else if (args.is("--delay-ms"))
        delay_ms = args.number(1.0, 10000.0);
      else if (args.is("--ticks"))
        ticks = args.number(1.0, 1e8);
      else
        args.unknown();
    }
    if (source_dir.empty() || urdf_dir.empty() || scenario_name.empty() || output.empty())
      throw at::system::UsageError(
          "usage: teleop_trace --source-dir DIR --urdf-dir DIR --scenario NAME "
          "[--scenario-start S] [--delay-ms D] [--ticks N] --output FILE");
    const at::plant::Scenario scenario = at::plant::Scenario::fromFile(
        source_dir + "/config/scenarios/" + scenario_name + ".yaml");
    at::system::TeleopSystemConfig config;
    config.source_dir = source_dir;
    config.urdf_dir = urdf_dir;
    // The plants' link: a whole number of ticks each way, as sim.launch's link_delay_ms.
    config.delay_operator_to_avatar_ticks = static_cast<int>(delay_ms + 0.5);
    config.delay_avatar_to_operator_ticks = config.delay_operator_to_avatar_ticks;
    at::system::TeleopSystem system(config, &scenario);
    system.setScenario(&scenario, scenario_start_s);
    std::FILE* out = std::fopen(output.c_str(), "w");
    if (out == nullptr)
      throw std::runtime_error("cannot write " + output);
    const char* names[2][2] = {{"avatar/left", "avatar/right"},
                               {"operator/left", "operator/right"}};
    for (std::int64_t k = 0; k < static_cast<std::int64_t>(ticks); ++k) {
      system.step();
      for (int s = 0; s < at::plant::kNumSides; ++s) {
        const at::plant::Side side = static_cast<at::plant::Side>(s);
        writeArm(out, names[0][s], system.tick(), system.avatarStation().armState(side));
        writeArm(out, names[1][s], system.tick(), system.operatorStation().armState(side));
      }
    }
    if (std::fclose(out) != 0)
      throw std::runtime_error("cannot write " + output);
  } catch (const std::exception& e) {
    std::cerr << "teleop_trace: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
