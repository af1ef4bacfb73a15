#include "avatar_telemanip/system/run_evaluation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace system {

/// Mean |command(t - shift) - actual(t)| over the evaluated ticks.
ArmEvaluation evaluateArm(const std::vector<TickSample>& s, int max_shift) {
  ArmEvaluation r;
  r.error_by_shift_mm.assign(static_cast<std::size_t>(max_shift) + 1,
                             std::numeric_limits<double>::quiet_NaN());
  double effort = 0.0;
  for (int shift = 0; shift <= max_shift; ++shift) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = static_cast<std::size_t>(shift); i < s.size(); ++i) {
      if (!s[i].evaluated)
        continue;
      sum += (s[i - static_cast<std::size_t>(shift)].command - s[i].actual).norm();
      ++n;
    }
    if (n > 0)
      r.error_by_shift_mm[static_cast<std::size_t>(shift)] = 1000.0 * sum / static_cast<double>(n);
    if (shift == 0)
      r.evaluated = n;
  }
  r.mean_error_mm = r.error_by_shift_mm[0];
  for (int shift = 0; shift <= max_shift; ++shift) {
    const double e = r.error_by_shift_mm[static_cast<std::size_t>(shift)];
    if (std::isfinite(e) && (!std::isfinite(r.min_error_mm) || e < r.min_error_mm)) {
      r.min_error_mm = e;
      r.latency_ms = shift;
    }
  }
  std::size_t n = 0;
  for (const TickSample& x : s) {
    if (!x.evaluated)
      continue;
    r.max_prediction_error_rad =
        std::max(r.max_prediction_error_rad, (x.q_predicted - x.q_measured).cwiseAbs().maxCoeff());
    effort += x.effort_n;
    r.min_beta = std::min(r.min_beta, x.beta);
    ++n;
  }
  r.mean_effort_n = n > 0 ? effort / static_cast<double>(n) : 0.0;
  return r;
}

void writeTickCsv(const std::string& path, const std::vector<TickSample>& left,
                  const std::vector<TickSample>& right) {
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error("cannot write '" + path + "'");
  out << "side,t,evaluated,cmd_x,cmd_y,cmd_z,act_x,act_y,act_z,avatar_state,beta,amp_x,amp_y,"
         "amp_z,effort_n,feedback_force_n,alpha_avatar_min,contact_hand_n,contact_arm_n,"
         "estimate_force_n,tau_cmd_nm,tau_f_nm,tau_lo_nm,tau_la_nm";
  for (int j = 1; j <= 7; ++j)
    out << ",q" << j << "_predicted";
  for (int j = 1; j <= 7; ++j)
    out << ",q" << j << "_measured";
  out << ",rotation_error_rad";
  for (int j = 1; j <= 7; ++j)
    out << ",operator_qd" << j;
  for (int j = 1; j <= 7; ++j)
    out << ",avatar_qd" << j;
  out << "\n";
  out.precision(7);
  auto rows = [&](const char* side, const std::vector<TickSample>& v) {
    for (const TickSample& x : v) {
      out << side << ',' << x.t << ',' << (x.evaluated ? 1 : 0);
      for (int k = 0; k < 3; ++k)
        out << ',' << x.command[k];
      for (int k = 0; k < 3; ++k)
        out << ',' << x.actual[k];
      out << ',' << x.avatar_state << ',' << x.beta;
      for (int k = 0; k < 3; ++k)
        out << ',' << x.amplitudes[k];
      out << ',' << x.effort_n << ',' << x.feedback_force_n << ',' << x.alpha_avatar_min << ','
          << x.contact_hand_n << ',' << x.contact_arm_n << ',' << x.estimate_force_n << ','
          << x.tau_cmd_nm << ',' << x.tau_f_nm << ',' << x.tau_lo_nm << ',' << x.tau_la_nm;
      for (int j = 0; j < 7; ++j)
        out << ',' << x.q_predicted[j];
      for (int j = 0; j < 7; ++j)
        out << ',' << x.q_measured[j];
      out << ',' << x.rotation_error_rad;
      for (int j = 0; j < 7; ++j)
        out << ',' << x.operator_qd[j];
      for (int j = 0; j < 7; ++j)
        out << ',' << x.avatar_qd[j];
      out << '\n';
    }
  };
  rows("left", left);
  rows("right", right);
}

}  // namespace system
}  // namespace avatar_telemanip
