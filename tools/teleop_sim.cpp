// teleop_sim: the standard simulated bimanual teleoperation run, synchronized and headless.
//
// Runs the paper's competition-like tasks (puzzle pieces, a business-deal handshake and a high
// five, exploring an artifact by touch) and the harsh vase placement on the whole system
// (system::TeleopSystem: both stations, four arm controllers, hands, the network link), each
// with a lead-in in which the F/T sensors are tared and the avatar fades in. Writes the 1 kHz data
// of every task as CSV, and prints a Markdown report:
//  - per arm and task the mean translation error between the commanded hand position (the
//    operator's hand in its torso frame) and the avatar's hand (in the avatar torso frame), the
//    error versus a time shift of the command, and the latency at its minimum (the paper's
//    Table 4, Fig. 15);
//  - safety stops by reason (Table 3); beta and the observer amplitudes (Fig. 10); operator
//    effort (Fig. 9); predicted versus measured avatar joints (Fig. 8); the real-time factor.
//
// Usage: teleop_sim --source-dir DIR --urdf-dir DIR [--output-dir DIR]
//        [--controller paper|tuned|FILE.yaml] [--scenarios a,b,...] [--delay-ms D]
//        [--lead-in-s S] [--no-force-feedback] [--no-csv] [--ft-calibration DIR]
//        [--unmodelled-load KG[,X,Y,Z]]
//        [--velocity-feedforward V] [--acceleration-feedforward A] [--max-shift-ms M]
//        [--stiffness N_PER_M] [--rotational-stiffness NM_PER_RAD] [--diff-cutoff-hz F]
//        [--feedback-cutoff-hz F]
//        [--no-lower-arm-feedback] [--command-gain G] [--feedback-max-torque-nm T]
//        [--feedback-gain G] [--torque-feedback-scale S] [--observer-off] [--observer-bin K]
//        [--human-stiffness N_PER_M]
//        [--human-damping NS_PER_M]
//        [--operator-limit-gain-scale S] [--avatar-limit-gain-scale S] [--avatar-velocity-threshold
//        V]
//        [--no-avatar-prediction] [--no-avatar-alpha-on-command]
//        [--avatar-integrator semi_explicit_euler2|semi_explicit_euler]
// --ft-calibration: every arm corrects its sensor with <station>_<side>_ft_calibration.yaml of
// DIR (tools/ft_calibrate) instead of its start-up tare; --unmodelled-load: every simulated hand
// carries a mass its URDF does not (see ft_calibrate).
// --controller: the arm controllers' preset (config/controllers/; default: the station files'
// `controller`, tuned); the other flags change it. The feed-forward shares (0..1) of the avatar
// impedance: 0 and 0 is Eq. (10).
#include <sys/stat.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/command_line.h"
#include "avatar_telemanip/system/ft_calibration_file.h"
#include "avatar_telemanip/system/run_evaluation.h"
#include "avatar_telemanip/system/teleop_system.h"

namespace at = avatar_telemanip;
using at::plant::Side;

namespace {

struct Options {
  std::string source_dir;
  std::string urdf_dir;
  std::string output_dir = "output/teleop";
  std::string controller;  // preset name or .yaml; empty: the station files'
  bool write_csv = true;    // the 1 kHz <task>.csv files
  std::string ft_calibration_dir;  // the four sensors' calibration files (tools/ft_calibrate)
  at::plant::StationSimulatorConfig::UnmodelledLoad unmodelled_load;  // on every hand
  std::vector<std::string> scenarios{"puzzle", "handshake", "high_five", "explore_artifact",
                                     "vase_place_harsh"};
  double delay_ms = 1.0;  // one way
  double lead_in_s = 4.0;
  double tail_s = 1.0;
  bool force_feedback = true;
  double velocity_feedforward = -1.0;  // < 0: the station configuration's
  double acceleration_feedforward = -1.0;
  double feedback_max_torque_nm = -1.0;
  double command_gain = -1.0;
  double stiffness_n_per_m = -1.0;  // avatar translational stiffness; < 0: the default
  double rotational_stiffness_nm_per_rad = -1.0;  // avatar rotational stiffness; < 0: the default
  double feedback_cutoff_hz = -1.0;  // displayed sensor wrench; 0: none; < 0: the default
  double diff_cutoff_hz = -1.0;    // f_diff filters of the force feedback (Eq. 3); < 0: the default
  bool lower_arm_feedback = true;  // false: the operator feels the wrist sensor only
  double feedback_gain = -1.0;     // tau_f gain; < 0: the default
  double torque_feedback_scale = -1.0;    // on the displayed torque; < 0: the default
  int observer_bin = -1;                  // the observer's DFT bin; < 0: the default
  bool observer = true;                   // false: clamps at the top of their range (beta stays 1)
  double human_stiffness_n_per_m = -1.0;  // the simulated human's hand; < 0: the default
  double human_damping_n_s_per_m = -1.0;
  double operator_limit_gain_scale = -1.0;  // on the operator's gamma_p, gamma_v; < 0: 1
  double avatar_limit_gain_scale = -1.0;    // on the predicted avatar's gamma_p, gamma_v
  double avatar_velocity_threshold = -1.0;  // t_v of the predicted avatar [rad/s]
  bool avatar_prediction = true;            // false: tau_la off (Eq. 8)
  bool avatar_alpha_on_command = true;      // false: the predicted avatar's alpha leaves tau_cmd
  std::optional<at::plant::StationSimulatorConfig::Integrator> avatar_integrator;  // unset: file
  int max_shift_ms = 200;
};

[[noreturn]] void usage(const std::string& message) {
  std::cerr
      << "teleop_sim: " << message << "\n"
      << "usage: teleop_sim --source-dir DIR --urdf-dir DIR [--output-dir DIR]\n"
         "       [--controller paper|tuned|FILE.yaml] [--scenarios a,b,...] [--delay-ms D]\n"
         "       [--lead-in-s S] [--no-force-feedback] [--no-csv] [--ft-calibration DIR]\n"
         "       [--unmodelled-load KG[,X,Y,Z]]\n"
         "       [--velocity-feedforward V] [--acceleration-feedforward A] [--max-shift-ms M]\n"
         "       [--stiffness N_PER_M] [--rotational-stiffness NM_PER_RAD] [--diff-cutoff-hz F]\n"
         "       [--feedback-cutoff-hz F]\n"
         "       [--no-lower-arm-feedback] [--command-gain G] [--feedback-max-torque-nm T]\n"
         "       [--feedback-gain G] [--torque-feedback-scale S] [--observer-off]\n"
         "       [--observer-bin K]\n"
         "       [--human-stiffness N_PER_M] [--human-damping NS_PER_M]\n"
         "       [--operator-limit-gain-scale S] [--avatar-limit-gain-scale S]\n"
         "       [--avatar-velocity-threshold RAD_PER_S]\n"
         "       [--no-avatar-prediction] [--no-avatar-alpha-on-command]\n"
         "       [--avatar-integrator semi_explicit_euler2|semi_explicit_euler]\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  at::system::ArgumentWalker args(argc, argv);
  try {
    while (args.next()) {
      const std::string& a = args.arg();
      if (a == "--source-dir") {
        o.source_dir = args.value();
      } else if (a == "--urdf-dir") {
        o.urdf_dir = args.value();
      } else if (a == "--output-dir") {
        o.output_dir = args.value();
      } else if (a == "--ft-calibration") {
        o.ft_calibration_dir = args.value();
      } else if (a == "--unmodelled-load") {
        const std::string text = args.value();
        o.unmodelled_load = at::system::parseUnmodelledLoadArgument(a, text);
      } else if (a == "--no-csv") {
        o.write_csv = false;
      } else if (a == "--controller") {
        o.controller = args.value();
      } else if (a == "--scenarios") {
        const std::string text = args.value();
        o.scenarios = at::system::parseListArgument(a, text);
      } else if (a == "--delay-ms") {
        o.delay_ms = args.number(0.0, 1000.0);
      } else if (a == "--lead-in-s") {
        o.lead_in_s = args.number(3.5, 60.0);
      } else if (a == "--max-shift-ms") {
        o.max_shift_ms = static_cast<int>(args.number(10.0, 2000.0));
      } else if (a == "--velocity-feedforward") {
        o.velocity_feedforward = args.number(0.0, 1.0);
      } else if (a == "--stiffness") {
        o.stiffness_n_per_m = args.number(100.0, 4000.0);
      } else if (a == "--rotational-stiffness") {
        o.rotational_stiffness_nm_per_rad = args.number(5.0, 300.0);
      } else if (a == "--feedback-cutoff-hz") {
        o.feedback_cutoff_hz = args.number(0.0, 100.0);
      } else if (a == "--diff-cutoff-hz") {
        o.diff_cutoff_hz = args.number(0.1, 100.0);
      } else if (a == "--no-lower-arm-feedback") {
        o.lower_arm_feedback = false;
      } else if (a == "--command-gain") {
        o.command_gain = args.number(0.0, 10.0);

      } else if (a == "--feedback-max-torque-nm") {
        o.feedback_max_torque_nm = args.number(1e-6, 100.0);
      } else if (a == "--acceleration-feedforward") {
        o.acceleration_feedforward = args.number(0.0, 1.0);
      } else if (a == "--no-force-feedback") {
        o.force_feedback = false;
      } else if (a == "--feedback-gain") {
        o.feedback_gain = args.number(0.0, 10.0);
      } else if (a == "--torque-feedback-scale") {
        o.torque_feedback_scale = args.number(0.0, 1.0);
      } else if (a == "--observer-off") {
        o.observer = false;
      } else if (a == "--observer-bin") {
        o.observer_bin = static_cast<int>(args.number(1.0, 255.0));
      } else if (a == "--human-stiffness") {
        o.human_stiffness_n_per_m = args.number(0.0, 5000.0);
      } else if (a == "--human-damping") {
        o.human_damping_n_s_per_m = args.number(0.0, 500.0);
      } else if (a == "--operator-limit-gain-scale") {
        o.operator_limit_gain_scale = args.number(0.0, 10.0);
      } else if (a == "--avatar-limit-gain-scale") {
        o.avatar_limit_gain_scale = args.number(0.0, 10.0);
      } else if (a == "--avatar-velocity-threshold") {
        o.avatar_velocity_threshold = args.number(0.01, 2.0);
      } else if (a == "--no-avatar-prediction") {
        o.avatar_prediction = false;
      } else if (a == "--no-avatar-alpha-on-command") {
        o.avatar_alpha_on_command = false;
      } else if (a == "--avatar-integrator") {
        try {
          o.avatar_integrator = at::plant::StationSimulatorConfig::parseIntegrator(args.value());
        } catch (const std::invalid_argument& e) {
          usage(std::string("--avatar-integrator: ") + e.what());
        }
      } else {
        args.unknown();
      }
    }
  } catch (const at::system::UsageError& e) {
    usage(e.what());
  }
  if (o.source_dir.empty() || o.urdf_dir.empty())
    usage("--source-dir and --urdf-dir are required");
  return o;
}

void makeDirs(const std::string& path) {
  std::string partial;
  std::stringstream parts(path);
  std::string part;
  if (!path.empty() && path[0] == '/')
    partial = "/";
  while (std::getline(parts, part, '/')) {
    if (part.empty())
      continue;
    partial += part + "/";
    ::mkdir(partial.c_str(), 0755);
  }
}

/// The calibration of one sensor from --ft-calibration's folder.
at::control::FtCalibrationResult calibrationFile(const Options& o, const char* station, Side side) {
  return at::system::loadFtCalibrationFile(
      o.ft_calibration_dir + "/" +
      at::system::ftCalibrationFileName(station, at::plant::toString(side)));
}

}  // namespace

namespace {
int run(const Options& o);
}  // namespace

// A scenario, station or URDF file that cannot be used ends the run with its message (which
// names the file and the field) instead of an uncaught exception. A task in which the simulator
// fails is reported and ends there; the others run, and the exit status is then 3.
int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "teleop_sim: " << e.what() << std::endl;
    return 1;
  }
}

namespace {
int run(const Options& o) {
  makeDirs(o.output_dir);
  const int delay_ticks = static_cast<int>(std::lround(o.delay_ms));

  std::ostringstream table;
  table << "| task | arm | mean error [mm] | min over shift [mm] | latency [ms] | max |q_pred - "
           "q_meas| [rad] | mean operator force [N] | min beta | stops (torque/vel/force/comm/"
           "other) | operator arm reflexes | real-time factor |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::array<std::uint64_t, at::control::kSafetyStopKindCount> stops_total{};
  std::uint64_t operator_reflexes_total = 0;
  // Means over the arms that perform the task (the commanded hand travels more than 5 cm); an
  // arm that only rests would flatter the mean.
  double sum_error = 0.0, sum_latency = 0.0;
  int arms_counted = 0;
  // Per side, over the tasks that arm performs: the mean of every evaluated tick.
  std::array<double, 2> side_error_sum_mm{};
  std::array<long long, 2> side_ticks{};
  std::array<int, 2> side_tasks{};
  std::string controller;  // the presets the stations ran
  std::vector<std::string> failed_tasks;  // the simulator failed during these
  std::vector<double> failed_at_s;        // [s] of the scenario
  // summary.json: the figures above per task and arm, and over the run (scripts/ablation.py).
  std::ostringstream rows_json;
  double sum_effort = 0.0, min_beta = 1.0;
  std::ofstream shifts(o.output_dir + "/error_vs_shift.csv");
  shifts << "task,side,shift_ms,error_mm\n";

  for (const std::string& name : o.scenarios) {
    const std::string path = o.source_dir + "/config/scenarios/" + name + ".yaml";
    const at::plant::Scenario scenario = at::plant::Scenario::fromFile(path);
    at::system::TeleopSystemConfig config;
    config.source_dir = o.source_dir;
    config.urdf_dir = o.urdf_dir;
    config.delay_operator_to_avatar_ticks = delay_ticks;
    config.delay_avatar_to_operator_ticks = delay_ticks;
    config.force_feedback = o.force_feedback;
    config.controller = o.controller;
    // The flags below act after the controller preset and the station files.
    config.avatar_unmodelled_load = {o.unmodelled_load, o.unmodelled_load};
    config.operator_unmodelled_load = {o.unmodelled_load, o.unmodelled_load};
    config.adjust_avatar_arm = [&o](Side side, at::station::AvatarArmStationParameters& p) {
      if (!o.ft_calibration_dir.empty())
        p.calibration = calibrationFile(o, "avatar", side);
      at::control::AvatarArmParameters& a = p.controller;
      if (o.velocity_feedforward >= 0.0)
        a.velocity_feedforward = o.velocity_feedforward;
      if (o.acceleration_feedforward >= 0.0)
        a.acceleration_feedforward = o.acceleration_feedforward;
      if (o.stiffness_n_per_m > 0.0)
        a.tuning.translational_stiffness_n_per_m = o.stiffness_n_per_m;
      if (o.rotational_stiffness_nm_per_rad > 0.0)
        a.tuning.rotational_stiffness_nm_per_rad = o.rotational_stiffness_nm_per_rad;
    };
    config.adjust_operator_arm = [&o](Side side, at::station::OperatorArmStationParameters& p) {
      if (!o.ft_calibration_dir.empty())
        p.calibration = calibrationFile(o, "operator", side);
      at::control::OperatorArmControllerParams& c = p.controller;
      if (o.feedback_cutoff_hz >= 0.0)
        c.force_feedback.sensor_cutoff_hz = o.feedback_cutoff_hz;
      if (o.diff_cutoff_hz > 0.0)
        c.force_feedback.diff_cutoff_hz = o.diff_cutoff_hz;
      if (!o.lower_arm_feedback)
        c.force_feedback.diff_enabled = false;
      if (o.command_gain >= 0.0)
        c.command_gain = o.command_gain;
      if (o.feedback_max_torque_nm > 0.0)
        c.force_feedback.max_torque_nm = o.feedback_max_torque_nm;
      if (o.feedback_gain >= 0.0)
        c.force_feedback.feedback_gain = o.feedback_gain;
      if (o.torque_feedback_scale >= 0.0)
        c.force_feedback.torque_scale = o.torque_feedback_scale;
      if (o.observer_bin > 0)
        c.observer.bin = o.observer_bin;
      if (!o.observer) {
        // As a person switches it off with dynamic_reconfigure: v rises only above 1e6 (an
        // oscillation of 7,800 N), so beta stays 1.
        c.observer.amplitude_max = 1e6;
        c.observer.amplitude_min = 1e6 - 1.0;
      }
      if (o.operator_limit_gain_scale >= 0.0) {
        c.operator_limits.position_gain *= o.operator_limit_gain_scale;
        c.operator_limits.velocity_gain *= o.operator_limit_gain_scale;
      }
      if (o.avatar_velocity_threshold > 0.0)
        c.avatar_model.limits.velocity_threshold_rad_per_s = o.avatar_velocity_threshold;
      if (o.avatar_limit_gain_scale >= 0.0) {
        c.avatar_model.limits.position_gain *= o.avatar_limit_gain_scale;
        c.avatar_model.limits.velocity_gain *= o.avatar_limit_gain_scale;
      }
      if (!o.avatar_prediction)
        c.avatar_limit_avoidance_enabled = false;
      if (!o.avatar_alpha_on_command)
        c.avatar_alpha_scales_command = false;
    };
    if (o.human_stiffness_n_per_m >= 0.0 || o.human_damping_n_s_per_m >= 0.0) {
      at::plant::SimulatedHumanParameters human;
      if (o.human_stiffness_n_per_m >= 0.0)
        human.stiffness_n_per_m = o.human_stiffness_n_per_m;
      if (o.human_damping_n_s_per_m >= 0.0)
        human.damping_n_s_per_m = o.human_damping_n_s_per_m;
      config.operator_human = human;
    }
    config.avatar_integrator = o.avatar_integrator;
    at::system::TeleopSystem system(config, &scenario);
    controller = system.operatorController() == system.avatarController()
                     ? system.operatorController()
                     : "operator " + system.operatorController() + ", avatar " +
                           system.avatarController();
    system.setScenario(&scenario, o.lead_in_s);

    const double end_s = o.lead_in_s + scenario.durationS() + o.tail_s;
    const auto ticks = static_cast<std::int64_t>(std::lround(end_s / at::kControlPeriodS));
    std::array<std::vector<at::system::TickSample>, 2> samples;
    for (auto& v : samples)
      v.reserve(static_cast<std::size_t>(ticks));
    std::cout << "-- " << name << ": " << scenario.description() << " (" << scenario.durationS()
              << " s + " << o.lead_in_s << " s lead-in)" << std::endl;
    std::array<bool, 2> reflex_reported{};
    std::array<std::uint64_t, 2> operator_reflexes{};
    // How high each object of the avatar world rises above where it starts (a lifted object).
    const at::plant::StationSimulator& avatar_world = system.avatarStation();
    std::vector<double> object_start_z, object_max_rise;
    for (int i = 0; i < avatar_world.objectCount(); ++i) {
      object_start_z.push_back(avatar_world.objectPoseInWorld(i).translation().z());
      object_max_rise.push_back(0.0);
    }
    const auto wall_start = std::chrono::steady_clock::now();
    for (std::int64_t k = 0; k < ticks; ++k) {
      try {
        system.step();
      } catch (const std::exception& e) {
        // The simulator cannot go on (Simbody's integrator refuses a diverged state): the task
        // ends here, reported with what was recorded until then, and the run goes on.
        std::cout << "   " << name << ": the simulation failed at t = " << system.timeS()
                  << " s: " << e.what() << std::endl;
        failed_tasks.push_back(name);
        failed_at_s.push_back(system.timeS() - o.lead_in_s);
        break;
      }
      const double t = system.timeS();
      for (int i = 0; i < avatar_world.objectCount(); ++i)
        object_max_rise[i] =
            std::max(object_max_rise[i],
                     avatar_world.objectPoseInWorld(i).translation().z() - object_start_z[i]);
      for (int s = 0; s < 2; ++s) {
        const Side side = static_cast<Side>(s);
        const at::system::SideRecord& rec = system.record(side);
        const at::control::OperatorArmOutput& op = system.operatorArm(side).output();
        const at::control::AvatarArmController& av = system.avatarArm(side);
        at::system::TickSample x;
        x.t = t;
        if (rec.pose_sent)
          x.command = rec.pose_sent_command.position_torso_hand_m;
        else if (!samples[s].empty())
          x.command = samples[s].back().command;
        x.actual = rec.avatar_hand_in_torso_m;
        if (rec.pose_sent)
          x.rotation_error_rad = rec.pose_sent_command.orientation_torso_hand.angularDistance(
              rec.avatar_hand_orientation_in_torso);
        x.operator_qd = system.operatorStation().armState(side).qd;
        x.avatar_qd = system.avatarStation().armState(side).qd;
        x.avatar_state = static_cast<int>(av.state());
        x.evaluated = t >= o.lead_in_s && t <= o.lead_in_s + scenario.durationS() &&
                      av.state() == at::control::AvatarArmState::kFollowing;
        x.beta = op.telemetry.beta;
        x.amplitudes = op.telemetry.bin_amplitudes;
        x.effort_n = rec.operator_wrench_in_hand.head<3>().norm();
        x.feedback_force_n = av.feedback().sensor_wrench_in_hand.head<3>().norm();
        x.q_predicted = op.telemetry.q_avatar_predicted_rad;
        x.q_measured = system.avatarStation().armState(side).q;
        x.alpha_avatar_min = op.telemetry.alpha_avatar.minCoeff();
        x.tau_cmd_nm = op.telemetry.tau_cmd_nm.norm();
        x.tau_f_nm = op.telemetry.tau_f_nm.norm();
        x.tau_lo_nm = op.telemetry.tau_lo_nm.norm();
        x.tau_la_nm = op.telemetry.tau_la_nm.norm();
        x.contact_hand_n = system.avatarStation().handContactForceInWorld(side).norm();
        x.contact_arm_n = system.avatarStation().armLinkContactForceInWorld(side).norm();
        const at::plant::ArmState& arm = system.avatarStation().armState(side);
        x.estimate_force_n = arm.wrench_external_in_base.head<3>().norm();
        if (arm.mode == at::plant::ArmMode::kReflex && !samples[s].empty() &&
            samples[s].back().avatar_state !=
                static_cast<int>(at::control::AvatarArmState::kStopped) &&
            !reflex_reported[s]) {
          std::cout << "   " << at::plant::toString(side) << " arm: reflex stop at t = " << t
                    << " s: " << at::plant::toString(arm.reflex_reason) << " (joint/axis "
                    << arm.reflex_joint << "), hand contact " << x.contact_hand_n
                    << " N, lower-arm contact " << x.contact_arm_n << " N, estimate "
                    << x.estimate_force_n << " N; contacts of 10 N or more: "
                    << system.avatarStation().contactSummary(10.0) << std::endl;
          reflex_reported[s] = true;
        }
        if (arm.mode != at::plant::ArmMode::kReflex)
          reflex_reported[s] = false;
        const at::plant::ArmState& op_arm = system.operatorStation().armState(side);
        if (op_arm.reflex_count > operator_reflexes[s]) {
          std::cout << "   " << at::plant::toString(side)
                    << " operator arm: reflex stop at t = " << t
                    << " s: " << at::plant::toString(op_arm.reflex_reason) << " (joint/axis "
                    << op_arm.reflex_joint << "), force the human applies " << x.effort_n << " N"
                    << std::endl;
          operator_reflexes[s] = op_arm.reflex_count;
        }
        samples[s].push_back(x);
      }
      if ((k + 1) % 2000 == 0)
        std::cout << "   t = " << t << " s" << std::endl;
    }
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    const double rtf = end_s / wall_s;
    for (int i = 0; i < avatar_world.objectCount(); ++i)
      if (object_max_rise[i] > 0.01)
        std::cout << "   " << avatar_world.objectName(i) << " lifted " << object_max_rise[i]
                  << " m at most" << std::endl;
    if (o.write_csv)
      at::system::writeTickCsv(o.output_dir + "/" + name + ".csv", samples[0], samples[1]);
    for (int s = 0; s < 2; ++s) {
      const Side side = static_cast<Side>(s);
      const at::system::ArmEvaluation r = at::system::evaluateArm(samples[s], o.max_shift_ms);
      const at::control::SafetyStopCounters& stops = system.avatarArm(side).feedback().safety_stops;
      for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
        stops_total[k] += stops.by_kind[k];
      for (std::size_t shift = 0; shift < r.error_by_shift_mm.size(); ++shift)
        shifts << name << ',' << at::plant::toString(side) << ',' << shift << ','
               << r.error_by_shift_mm[shift] << '\n';
      char line[512];
      std::snprintf(
          line, sizeof(line),
          "| %s | %s | %.2f | %.2f | %d | %.3f | %.2f | %.2f | %llu/%llu/%llu/%llu/%llu | %llu | "
          "%.2f |\n",
          name.c_str(), at::plant::toString(side), r.mean_error_mm, r.min_error_mm, r.latency_ms,
          r.max_prediction_error_rad, r.mean_effort_n, r.min_beta,
          static_cast<unsigned long long>(stops.by_kind[0]),
          static_cast<unsigned long long>(stops.by_kind[1]),
          static_cast<unsigned long long>(stops.by_kind[2]),
          static_cast<unsigned long long>(stops.by_kind[3]),
          static_cast<unsigned long long>(stops.by_kind[4]),
          static_cast<unsigned long long>(operator_reflexes[s]), rtf);
      operator_reflexes_total += operator_reflexes[s];
      table << line;
      char json[640];
      std::snprintf(json, sizeof(json),
                    "%s    {\"task\": \"%s\", \"arm\": \"%s\", \"mean_error_mm\": %.6g, "
                    "\"min_error_mm\": %.6g, \"latency_ms\": %d, \"max_prediction_error_rad\": "
                    "%.6g, \"mean_effort_n\": %.6g, \"min_beta\": %.6g, \"stops\": "
                    "[%llu, %llu, %llu, %llu, %llu], \"operator_reflexes\": %llu}",
                    rows_json.tellp() > 0 ? ",\n" : "", name.c_str(), at::plant::toString(side),
                    std::isfinite(r.mean_error_mm) ? r.mean_error_mm : -1.0,
                    std::isfinite(r.min_error_mm) ? r.min_error_mm : -1.0, r.latency_ms,
                    r.max_prediction_error_rad, r.mean_effort_n, r.min_beta,
                    static_cast<unsigned long long>(stops.by_kind[0]),
                    static_cast<unsigned long long>(stops.by_kind[1]),
                    static_cast<unsigned long long>(stops.by_kind[2]),
                    static_cast<unsigned long long>(stops.by_kind[3]),
                    static_cast<unsigned long long>(stops.by_kind[4]),
                    static_cast<unsigned long long>(operator_reflexes[s]));
      rows_json << json;
      min_beta = std::min(min_beta, r.min_beta);
      std::cout << "   " << at::plant::toString(side) << ": mean error " << r.mean_error_mm
                << " mm over " << r.evaluated << " ticks, latency " << r.latency_ms << " ms"
                << std::endl;
      double travel_m = 0.0;
      for (std::size_t i = 1; i < samples[s].size(); ++i)
        if (samples[s][i - 1].t >= o.lead_in_s)
          travel_m += (samples[s][i].command - samples[s][i - 1].command).norm();
      if (std::isfinite(r.mean_error_mm) && travel_m > 0.05) {
        sum_error += r.mean_error_mm;
        sum_latency += r.latency_ms;
        sum_effort += r.mean_effort_n;
        ++arms_counted;
        side_error_sum_mm[s] += r.mean_error_mm * static_cast<double>(r.evaluated);
        side_ticks[s] += r.evaluated;
        ++side_tasks[s];
      }
    }
    std::cout << "   " << end_s << " s simulated in " << wall_s << " s (real-time factor " << rtf
              << ")" << std::endl;
  }

  std::cout << "\n### Tracking, latency and safety stops (controller " << controller
            << ", one-way link delay " << delay_ticks << " ms, force feedback "
            << (o.force_feedback ? "on" : "off") << ")\n\n"
            << table.str() << "\n";
  if (arms_counted > 0) {
    std::cout << "Mean over the " << arms_counted
              << " arms that perform a task (commanded hand travel > 5 cm): translation error "
              << sum_error / arms_counted << " mm (paper: 6.6 mm), latency at the error minimum "
              << sum_latency / arms_counted << " ms (paper: 44 ms round trip).\n";
    std::cout << "Per arm, over every tick of the tasks it performs:";
    for (int s = 0; s < 2; ++s) {
      if (side_ticks[s] == 0)
        continue;
      char part[160];
      std::snprintf(part, sizeof(part), " %s %.2f mm (%d task%s, %.1f s)",
                    at::plant::toString(static_cast<Side>(s)),
                    side_error_sum_mm[s] / static_cast<double>(side_ticks[s]), side_tasks[s],
                    side_tasks[s] == 1 ? "" : "s",
                    static_cast<double>(side_ticks[s]) * at::kControlPeriodS);
      std::cout << part << (s == 0 && side_ticks[1] > 0 ? ";" : "");
    }
    std::cout << ".\n";
  }
  for (std::size_t i = 0; i < failed_tasks.size(); ++i)
    std::cout << "The simulation failed in " << failed_tasks[i] << " at " << failed_at_s[i]
              << " s of the task: its figures cover the task until then.\n";
  std::cout << "Safety stops in all tasks (Table 3): torque " << stops_total[0] << ", velocity "
            << stops_total[1] << ", force " << stops_total[2] << ", communication "
            << stops_total[3] << ", other " << stops_total[4]
            << "; reflex stops of the operator arms: " << operator_reflexes_total << ".\n"
            << "Data: " << o.output_dir << "/<task>.csv (1 kHz), " << o.output_dir
            << "/error_vs_shift.csv, " << o.output_dir << "/summary.json\n";
  std::ofstream summary(o.output_dir + "/summary.json");
  const double n = std::max(1, arms_counted);
  summary.precision(7);
  summary << "{\n  \"controller\": \"" << controller << "\",\n  \"delay_ms\": " << delay_ticks
          << ",\n  \"force_feedback\": " << (o.force_feedback ? "true" : "false")
          << ",\n  \"arms_counted\": " << arms_counted
          << ",\n  \"mean_error_mm\": " << sum_error / n
          << ",\n  \"mean_latency_ms\": " << sum_latency / n
          << ",\n  \"mean_effort_n\": " << sum_effort / n << ",\n  \"min_beta\": " << min_beta
          << ",\n  \"stops\": {\"torque\": " << stops_total[0] << ", \"velocity\": "
          << stops_total[1] << ", \"force\": " << stops_total[2]
          << ", \"communication\": " << stops_total[3] << ", \"other\": " << stops_total[4]
          << "},\n  \"operator_reflexes\": " << operator_reflexes_total
          << ",\n  \"failed_tasks\": [";
  for (std::size_t i = 0; i < failed_tasks.size(); ++i)
    summary << (i > 0 ? ", " : "") << "{\"task\": \"" << failed_tasks[i]
            << "\", \"at_s\": " << failed_at_s[i] << "}";
  summary << "],\n  \"rows\": [\n" << rows_json.str() << "\n  ]\n}\n";
  if (!summary)
    throw std::runtime_error("cannot write '" + o.output_dir + "/summary.json'");
  return failed_tasks.empty() ? 0 : 3;
}
}  // namespace
