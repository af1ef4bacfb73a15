// evaluate_bag: the main job's figures of any recorded run (real time or synchronized, simulated
// or real robots), from a bag that `record:=true` on sim.launch or a station's launch file wrote.
//
// Per avatar arm, on the 1 ms grid of its feedback's stamps (/avatar/<side>/feedback: the robot
// state each answer belongs to, with its joints, state and last stop reason): the commanded hand
// position (/avatar/<side>/hand_pose_command, the latest stamped at or before the tick) against
// the avatar's hand (forward kinematics of the feedback's joints on the avatar URDF, in
// avatar/torso), over the ticks the arm follows; the error against a shift of the command and the
// latency at its minimum (Table 4, Fig. 15); the safety stops by reason (entries into the stopped
// state, Table 3); beta (/operator/<side>/telemetry, when recorded); the fed-back force. The
// operator's own wrench is not on the station contract, so the operator force is not evaluated.
// Writes <output-dir>/<name>.csv (the 1 kHz rows scripts/plot_teleop.py plots),
// error_vs_shift.csv and summary.json as teleop_sim does, and prints the table.
//
// Usage: evaluate_bag BAG [--output-dir DIR] [--urdf FILE] [--name NAME] [--max-shift-ms M]
//                    [--from-s S] [--to-s S]
//   --from-s, --to-s: the window evaluated [s]: simulated time as stamped (synchronized runs, from
//   0: e.g. a task's scenario_start and its end), or, for wall-clock stamps, seconds since the
//   run's first feedback; the CSV's t is the same;
//   --urdf: the avatar station's URDF (default: the build's generated avatar.urdf);
//   --name: the task's name in the table (default: the bag's file name).
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/Float64MultiArray.h>

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/nodelets/robot_contract.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/station/station_description.h"
#include "avatar_telemanip/system/command_line.h"
#include "avatar_telemanip/system/run_evaluation.h"

namespace at = avatar_telemanip;

namespace {

struct Options {
  std::string bag;
  std::string output_dir = "output/bag";
  std::string urdf = AVATAR_TELEMANIP_URDF_DIR "/avatar.urdf";
  std::string name;
  int max_shift_ms = 200;
  double from_s = 0.0;    // [s] of the stamps: the evaluated window
  double to_s = 1e300;
};

[[noreturn]] void usage(const std::string& message) {
  std::cerr << "evaluate_bag: " << message << "\n"
            << "usage: evaluate_bag BAG [--output-dir DIR] [--urdf FILE] [--name NAME]\n"
               "       [--max-shift-ms M] [--from-s S] [--to-s S]\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  at::system::ArgumentWalker args(argc, argv);
  try {
    while (args.next()) {
      if (args.is("--output-dir"))
        o.output_dir = args.value();
      else if (args.is("--urdf"))
        o.urdf = args.value();
      else if (args.is("--name"))
        o.name = args.value();
      else if (args.is("--from-s"))
        o.from_s = args.number(0.0, 1e12);
      else if (args.is("--to-s"))
        o.to_s = args.number(0.0, 1e12);
      else if (args.is("--max-shift-ms"))
        o.max_shift_ms = static_cast<int>(args.number(10.0, 2000.0));
      else if (!args.arg().empty() && args.arg()[0] == '-')
        args.unknown();
      else if (o.bag.empty())
        o.bag = args.arg();
      else
        throw at::system::UsageError("one bag at a time ('" + args.arg() + "')");
    }
  } catch (const at::system::UsageError& e) {
    usage(e.what());
  }
  if (o.bag.empty())
    usage("a bag is required");
  if (o.name.empty()) {
    const std::size_t slash = o.bag.find_last_of('/');
    o.name = o.bag.substr(slash == std::string::npos ? 0 : slash + 1);
    if (o.name.size() > 4 && o.name.compare(o.name.size() - 4, 4, ".bag") == 0)
      o.name.resize(o.name.size() - 4);
  }
  return o;
}

const char* kSides[] = {"left", "right"};
/// A command stamped this long before a tick is the one of that tick (the operator sends one per
/// tick): 2 ticks of slack [ns].
constexpr std::int64_t kCommandRecordedWithinNs = 2000000;
/// Stamps from 2001 on are a wall clock's, earlier ones simulated time [ns].
constexpr std::int64_t kWallClockStampNs = 1000000000LL * 1000000000LL;

struct Command {
  std::int64_t stamp_ns;
  Eigen::Vector3d position;
};

/// What the bag holds of one arm.
struct ArmRecord {
  std::vector<at::AvatarFeedback::ConstPtr> feedback;
  std::vector<Command> commands;                       // by stamp
  std::vector<std::pair<std::int64_t, double>> beta;  // bag time [ns], beta
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot read the URDF '" + path + "' (--urdf)");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    std::array<ArmRecord, 2> arms;
    rosbag::Bag bag;
    bag.open(o.bag, rosbag::bagmode::Read);
    std::vector<std::string> topics;
    for (const char* side : kSides) {
      topics.push_back(std::string("/avatar/") + side + "/feedback");
      topics.push_back(std::string("/avatar/") + side + "/hand_pose_command");
      topics.push_back(std::string("/operator/") + side + "/telemetry");
    }
    rosbag::View view(bag, rosbag::TopicQuery(topics));
    const std::size_t total = view.size();
    std::size_t read = 0, next_report = 0;
    for (const rosbag::MessageInstance& m : view) {
      if (++read >= next_report) {  // the progress bar of a long bag
        std::fprintf(stderr, "\r  reading %s: %zu of %zu messages (%3.0f %%)", o.bag.c_str(),
                     read, total, total ? 100.0 * static_cast<double>(read) / total : 100.0);
        next_report += std::max<std::size_t>(1, total / 100);
      }
      const std::string& topic = m.getTopic();
      const int s = topic.find("/left/") != std::string::npos ? 0 : 1;
      if (auto f = m.instantiate<at::AvatarFeedback>()) {
        arms[s].feedback.push_back(f);
      } else if (auto c = m.instantiate<at::HandPoseCommand>()) {
        const geometry_msgs::Point& p = c->pose_torso_hand.position;
        arms[s].commands.push_back({static_cast<std::int64_t>(c->header.stamp.toNSec()),
                                    Eigen::Vector3d(p.x, p.y, p.z)});
      } else if (auto t = m.instantiate<std_msgs::Float64MultiArray>()) {
        if (!t->data.empty())
          arms[s].beta.emplace_back(static_cast<std::int64_t>(m.getTime().toNSec()), t->data[0]);
      }
    }
    std::fprintf(stderr, "\n");
    bag.close();

    std::int64_t first_stamp_ns = std::numeric_limits<std::int64_t>::max();
    for (const ArmRecord& arm : arms)
      for (const auto& f : arm.feedback)
        first_stamp_ns =
            std::min(first_stamp_ns, static_cast<std::int64_t>(f->header.stamp.toNSec()));
    const std::string urdf_xml = slurp(o.urdf);
    ::mkdir(o.output_dir.c_str(), 0755);
    std::array<std::vector<at::system::TickSample>, 2> samples;
    std::ofstream shifts(o.output_dir + "/error_vs_shift.csv");
    shifts << "task,side,shift_ms,error_mm\n";
    std::ostringstream table, rows_json;
    table << "| task | arm | mean error [mm] | min over shift [mm] | latency [ms] | fed-back force "
             "[N] | min beta | stops (torque/vel/force/comm/other) | ticks |\n"
          << "|---|---|---|---|---|---|---|---|---|\n";
    std::array<std::uint64_t, at::control::kSafetyStopKindCount> stops_total{};
    for (int s = 0; s < 2; ++s) {
      ArmRecord& arm = arms[s];
      if (arm.feedback.empty())
        continue;
      const std::string prefix = std::string("avatar/") + kSides[s] + "/";
      at::plant::ArmModel model(urdf_xml, prefix + "link0", prefix + "hand");
      const Eigen::Isometry3d torso_base =
          at::station::poseTorsoBase(urdf_xml, model, "avatar/torso", prefix + "hand");
      std::sort(arm.commands.begin(), arm.commands.end(),
                [](const Command& a, const Command& b) { return a.stamp_ns < b.stamp_ns; });
      std::sort(arm.feedback.begin(), arm.feedback.end(), [](const auto& a, const auto& b) {
        return a->header.stamp < b->header.stamp;
      });
      std::array<std::uint64_t, at::control::kSafetyStopKindCount> stops{};
      const auto t0 = static_cast<std::int64_t>(arm.feedback.front()->header.stamp.toNSec());
      // The times of the window and of the CSV: simulated time as it is (it starts at 0),
      // wall-clock stamps from the run's first feedback of either arm.
      const std::int64_t origin_ns = first_stamp_ns < kWallClockStampNs ? 0 : first_stamp_ns;
      std::size_t next_command = 0, next_beta = 0;
      bool has_command = false;
      std::int64_t command_stamp_ns = 0;
      std::size_t without_command = 0;  // ticks whose command the bag lost
      Eigen::Vector3d command = Eigen::Vector3d::Zero();
      double beta = 1.0;
      std::uint8_t previous_state = at::AvatarFeedback::STATE_HOLDING;
      for (const auto& f : arm.feedback) {
        const std::int64_t t_ns = static_cast<std::int64_t>(f->header.stamp.toNSec());
        const auto tick = static_cast<std::size_t>((t_ns - t0 + 500000) / 1000000);
        while (next_command < arm.commands.size() && arm.commands[next_command].stamp_ns <= t_ns) {
          command_stamp_ns = arm.commands[next_command].stamp_ns;
          command = arm.commands[next_command++].position;
          has_command = true;
        }
        while (next_beta < arm.beta.size() && arm.beta[next_beta].first <= t_ns)
          beta = arm.beta[next_beta++].second;
        const double t_s = 1e-9 * static_cast<double>(t_ns - origin_ns);
        if (f->state == at::AvatarFeedback::STATE_STOPPED &&
            previous_state != at::AvatarFeedback::STATE_STOPPED && t_s >= o.from_s &&
            t_s <= o.to_s) {
          const at::plant::ReflexReason reason = at::nodelets::fromMsgReflex(f->stop_reason);
          ++stops[static_cast<std::size_t>(at::control::safetyStopKind(reason))];
          std::printf("   %s arm: safety stop at t = %.3f s: %s\n", kSides[s], t_s,
                      at::plant::toString(reason));
        }
        previous_state = f->state;
        at::system::TickSample x;
        at::Vector7d q;
        for (int j = 0; j < 7; ++j)
          q[j] = f->q[static_cast<std::size_t>(j)];
        if (model.setState(q, at::Vector7d::Zero(), false) != at::plant::StateStatus::kOk)
          continue;
        x.t = t_s;
        x.actual = torso_base * model.tipPose().translation();
        x.command = has_command ? command : x.actual;
        x.avatar_state = f->state;
        // A tick whose command the recording lost (rosbag drops what it cannot keep up with) is
        // not evaluated: the latest recorded one would be an older pose than the avatar had.
        const bool command_recorded = t_ns - command_stamp_ns <= kCommandRecordedWithinNs;
        x.evaluated = has_command && f->state == at::AvatarFeedback::STATE_FOLLOWING &&
                      x.t >= o.from_s && x.t <= o.to_s && command_recorded;
        if (has_command && !command_recorded && x.t >= o.from_s && x.t <= o.to_s)
          ++without_command;
        x.beta = beta;
        x.q_measured = q;
        x.q_predicted = q;  // the prediction is not on the station contract
        const geometry_msgs::Vector3& force = f->wrench_sensor_hand.force;
        x.feedback_force_n = Eigen::Vector3d(force.x, force.y, force.z).norm();
        // On the 1 ms grid: a tick with no feedback (a message lost) repeats the one before,
        // not evaluated, so a shift of k ticks stays k ms.
        while (!samples[s].empty() && samples[s].size() < tick) {
          at::system::TickSample gap = samples[s].back();
          gap.evaluated = false;
          samples[s].push_back(gap);
        }
        if (samples[s].size() == tick)
          samples[s].push_back(x);
      }
      const at::system::ArmEvaluation r = at::system::evaluateArm(samples[s], o.max_shift_ms);
      double force_sum = 0.0;
      for (const at::system::TickSample& x : samples[s])
        force_sum += x.evaluated ? x.feedback_force_n : 0.0;
      for (std::size_t shift = 0; shift < r.error_by_shift_mm.size(); ++shift)
        shifts << o.name << ',' << kSides[s] << ',' << shift << ',' << r.error_by_shift_mm[shift]
               << '\n';
      char line[400];
      std::snprintf(line, sizeof(line),
                    "| %s | %s | %.2f | %.2f | %d | %.2f | %.2f | %llu/%llu/%llu/%llu/%llu | "
                    "%zu |\n",
                    o.name.c_str(), kSides[s], r.mean_error_mm, r.min_error_mm, r.latency_ms,
                    r.evaluated ? force_sum / static_cast<double>(r.evaluated) : 0.0, r.min_beta,
                    static_cast<unsigned long long>(stops[0]),
                    static_cast<unsigned long long>(stops[1]),
                    static_cast<unsigned long long>(stops[2]),
                    static_cast<unsigned long long>(stops[3]),
                    static_cast<unsigned long long>(stops[4]), r.evaluated);
      table << line;
      if (without_command > 0)
        std::cout << "   " << kSides[s] << " arm: " << without_command
                  << " ticks in the window without their command in the bag (not evaluated)"
                  << std::endl;
      char json[400];
      std::snprintf(json, sizeof(json),
                    "%s    {\"task\": \"%s\", \"arm\": \"%s\", \"mean_error_mm\": %.6g, "
                    "\"min_error_mm\": %.6g, \"latency_ms\": %d, \"min_beta\": %.6g, \"stops\": "
                    "[%llu, %llu, %llu, %llu, %llu], \"ticks\": %zu}",
                    rows_json.tellp() > 0 ? ",\n" : "", o.name.c_str(), kSides[s],
                    std::isfinite(r.mean_error_mm) ? r.mean_error_mm : -1.0,
                    std::isfinite(r.min_error_mm) ? r.min_error_mm : -1.0, r.latency_ms,
                    r.min_beta, static_cast<unsigned long long>(stops[0]),
                    static_cast<unsigned long long>(stops[1]),
                    static_cast<unsigned long long>(stops[2]),
                    static_cast<unsigned long long>(stops[3]),
                    static_cast<unsigned long long>(stops[4]), r.evaluated);
      rows_json << json;
      for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
        stops_total[k] += stops[k];
    }
    if (samples[0].empty() && samples[1].empty())
      throw std::runtime_error("'" + o.bag +
                               "' holds no /avatar/<side>/feedback: nothing to evaluate");
    at::system::writeTickCsv(o.output_dir + "/" + o.name + ".csv", samples[0], samples[1]);
    std::ofstream summary(o.output_dir + "/summary.json");
    summary << "{\n  \"bag\": \"" << o.bag << "\",\n  \"stops\": {\"torque\": " << stops_total[0]
            << ", \"velocity\": " << stops_total[1] << ", \"force\": " << stops_total[2]
            << ", \"communication\": " << stops_total[3] << ", \"other\": " << stops_total[4]
            << "},\n  \"rows\": [\n" << rows_json.str() << "\n  ]\n}\n";
    std::cout << "### Tracking, latency and safety stops of " << o.bag << "\n\n"
              << table.str() << "\nData: " << o.output_dir << "/" << o.name << ".csv (1 kHz), "
              << o.output_dir << "/error_vs_shift.csv, " << o.output_dir << "/summary.json\n";
  } catch (const std::exception& e) {
    std::cerr << "evaluate_bag: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
