#include "avatar_telemanip/system/ft_calibration_procedure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace system {

using control::FtCalibrationError;

namespace {

bool endsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int findLink(const plant::ArmModel& model, const std::string& suffix) {
  const std::vector<std::string>& names = model.linkNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == suffix || endsWith(names[i], "/" + suffix))
      return static_cast<int>(i);
  }
  return -1;
}

// The raw figures behind the workspace limits at one joint pose (the lowest point's height,
// the smallest forward and lateral offsets in the torso, the smallest distance to the elbow).
struct Extents {
  double height_m = std::numeric_limits<double>::infinity();
  double forward_m = std::numeric_limits<double>::infinity();
  double lateral_m = std::numeric_limits<double>::infinity();
  double elbow_m = std::numeric_limits<double>::infinity();
};

class WorkspaceProbe {
 public:
  WorkspaceProbe(const plant::ArmModel& model, const FtCalibrationWorkspace& workspace)
      : model_(model.clone()), workspace_(workspace) {
    for (int k = 4; k <= 7; ++k) {
      const int index = findLink(*model_, "link" + std::to_string(k));
      if (index < 0)
        throw std::invalid_argument("FtCalibration poses: the arm model has no link" +
                                    std::to_string(k));
      arm_links_.push_back(index);
    }
    sensor_link_ = findLink(*model_, "ft_sensor");
    if (sensor_link_ < 0)
      throw std::invalid_argument("FtCalibration poses: the arm model has no ft_sensor link");
  }

  Extents extents(const Vector7d& q) {
    model_->setState(q, Vector7d::Zero(), false);
    const Eigen::Isometry3d torso_base =
        workspace_.pose_world_torso.inverse() * workspace_.pose_world_base;
    const Eigen::Vector3d elbow = model_->linkPose(arm_links_[0]).translation();
    const Eigen::Vector3d sensor = model_->linkPose(sensor_link_).translation();
    const Eigen::Vector3d hand = model_->tipPose().translation();
    const Eigen::Vector3d finger = hand + (hand - sensor);
    Extents e;
    auto height = [&](const Eigen::Vector3d& p_base) {
      e.height_m = std::min(e.height_m, (workspace_.pose_world_base * p_base).z());
    };
    for (int link : arm_links_)
      height(model_->linkPose(link).translation());
    for (const Eigen::Vector3d& p : {sensor, hand, finger}) {
      height(p);
      const Eigen::Vector3d p_torso = torso_base * p;
      e.forward_m = std::min(e.forward_m, p_torso.x());
      e.lateral_m = std::min(e.lateral_m, workspace_.lateral_sign * p_torso.y());
    }
    for (const Eigen::Vector3d& p : {hand, finger})
      e.elbow_m = std::min(e.elbow_m, (p - elbow).norm());
    return e;
  }

  static double clearance(const Extents& e, const FtCalibrationWorkspace& w) {
    return std::min({e.height_m - w.min_height_in_world_m, e.forward_m - w.min_forward_in_torso_m,
                     e.lateral_m - w.min_lateral_in_torso_m,
                     e.elbow_m - w.min_distance_to_elbow_m});
  }

  double clearance(const Vector7d& q) { return clearance(extents(q), workspace_); }

  /// Smallest clearance along the joint path a -> b (b included, a excluded).
  double pathClearance(const Vector7d& a,
                       const Vector7d& b,
                       int checks,
                       const FtCalibrationWorkspace& w) {
    double worst = std::numeric_limits<double>::infinity();
    for (int k = 1; k <= checks; ++k) {
      const double s = static_cast<double>(k) / checks;
      worst = std::min(worst, clearance(extents(a + s * (b - a)), w));
      if (worst < 0.0)
        break;
    }
    return worst;
  }

  Eigen::Vector3d gravityDirection(const Vector7d& q) {
    model_->setState(q, Vector7d::Zero(), false);
    return (model_->linkPose(sensor_link_).linear().transpose() * model_->gravityInBase())
        .normalized();
  }

  const FtCalibrationWorkspace& workspace() const { return workspace_; }

 private:
  std::unique_ptr<plant::ArmModel> model_;
  FtCalibrationWorkspace workspace_;
  std::vector<int> arm_links_;
  int sensor_link_ = -1;
};

bool withinLimits(const plant::ArmModel& model, const Vector7d& q, double margin) {
  for (int i = 0; i < kArmDof; ++i) {
    if (!(q[i] >= model.lowerLimits()[i] + margin && q[i] <= model.upperLimits()[i] - margin))
      return false;
  }
  return true;
}

double angleRad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

}  // namespace

void FtCalibrationProcedureParams::validate() const {
  if (samples_per_pose < 1 || samples_per_pose > 100000) {
    throw std::invalid_argument("FtCalibrationProcedureParams: samples_per_pose = " +
                                std::to_string(samples_per_pose) + " must be in [1, 100000]");
  }
  stillness.validate();
  controller.validate();
  solver.validate();
}

void FtCalibrationPoseParams::validate() const {
  std::ostringstream msg;
  if (poses < 3 || poses > 200) {
    msg << "poses = " << poses << " must be in [3, 200]";
  } else if (path_checks < 2 || path_checks > 1000) {
    msg << "path_checks = " << path_checks << " must be in [2, 1000]";
  } else {
    const std::vector<const std::vector<double>*> lists{&joint2_offsets_rad, &joint4_offsets_rad,
                                                        &joint5_offsets_rad, &joint6_offsets_rad,
                                                        &joint7_offsets_rad};
    const char* names[] = {"joint2_offsets_rad", "joint4_offsets_rad", "joint5_offsets_rad",
                           "joint6_offsets_rad", "joint7_offsets_rad"};
    for (std::size_t i = 0; i < lists.size(); ++i) {
      const bool finite = std::all_of(lists[i]->begin(), lists[i]->end(), [](double v) {
        return std::isfinite(v) && std::abs(v) < M_PI;
      });
      if (lists[i]->empty() || !finite) {
        msg << names[i] << " must hold at least one offset, each finite and within (-pi, pi) [rad]";
        break;
      }
    }
  }
  if (!msg.str().empty())
    throw std::invalid_argument("FtCalibrationPoseParams: " + msg.str());
}

double workspaceClearance(const plant::ArmModel& model_to_hand,
                          const FtCalibrationWorkspace& workspace,
                          const Vector7d& q) {
  WorkspaceProbe probe(model_to_hand, workspace);
  return probe.clearance(q);
}

std::vector<Vector7d> generateFtCalibrationPoses(const plant::ArmModel& model_to_hand,
                                                 const Vector7d& home_q,
                                                 const FtCalibrationWorkspace& workspace,
                                                 const FtCalibrationPoseParams& params,
                                                 double joint_limit_margin_rad) {
  params.validate();
  if (model_to_hand.dof() != kArmDof)
    throw std::invalid_argument("generateFtCalibrationPoses: a 7-joint arm model is needed");
  if (!home_q.allFinite())
    throw FtCalibrationError("FtCalibration poses: the home joints are not finite");
  WorkspaceProbe probe(model_to_hand, workspace);

  // The path out of home may start where the workspace forbids (the avatar's home hand is just
  // above the table) but must not make any of it worse.
  const Extents home = probe.extents(home_q);
  FtCalibrationWorkspace relaxed = workspace;
  relaxed.min_height_in_world_m = std::min(workspace.min_height_in_world_m, home.height_m - 0.005);
  relaxed.min_forward_in_torso_m =
      std::min(workspace.min_forward_in_torso_m, home.forward_m - 0.005);
  relaxed.min_lateral_in_torso_m =
      std::min(workspace.min_lateral_in_torso_m, home.lateral_m - 0.005);
  relaxed.min_distance_to_elbow_m =
      std::min(workspace.min_distance_to_elbow_m, home.elbow_m - 0.005);

  struct Candidate {
    Vector7d q;
    Eigen::Vector3d gravity_direction;
  };
  std::vector<Vector7d> best;
  double best_spread_rad = -1.0;
  int centres_tried = 0;
  for (double dq2 : params.joint2_offsets_rad) {
    for (double dq4 : params.joint4_offsets_rad) {
      Vector7d centre = home_q;
      centre[1] += dq2;
      centre[3] += dq4;
      if (!withinLimits(model_to_hand, centre, joint_limit_margin_rad) ||
          probe.clearance(centre) < 0.0 ||
          probe.pathClearance(home_q, centre, params.path_checks, relaxed) < 0.0)
        continue;
      ++centres_tried;
      std::vector<Candidate> candidates;
      for (double dq5 : params.joint5_offsets_rad)
        for (double dq6 : params.joint6_offsets_rad)
          for (double dq7 : params.joint7_offsets_rad) {
            if (dq5 == 0.0 && dq6 == 0.0 && dq7 == 0.0)
              continue;
            Vector7d q = centre;
            q[4] += dq5;
            q[5] += dq6;
            q[6] += dq7;
            if (!withinLimits(model_to_hand, q, joint_limit_margin_rad) ||
                probe.pathClearance(centre, q, params.path_checks, workspace) < 0.0)
              continue;
            candidates.push_back({q, probe.gravityDirection(q)});
          }
      // Farthest-point selection of gravity directions, starting from the centre.
      std::vector<Vector7d> chosen{centre};
      std::vector<Eigen::Vector3d> directions{probe.gravityDirection(centre)};
      std::vector<double> nearest(candidates.size());
      for (std::size_t i = 0; i < candidates.size(); ++i)
        nearest[i] = angleRad(candidates[i].gravity_direction, directions[0]);
      double spread_rad = M_PI;
      while (static_cast<int>(chosen.size()) < params.poses) {
        std::size_t pick = candidates.size();
        double farthest = -1.0;
        for (std::size_t i = 0; i < candidates.size(); ++i) {
          if (nearest[i] > farthest) {
            farthest = nearest[i];
            pick = i;
          }
        }
        if (pick == candidates.size() || farthest <= 0.0)
          break;
        spread_rad = std::min(spread_rad, farthest);
        chosen.push_back(candidates[pick].q);
        for (std::size_t i = 0; i < candidates.size(); ++i)
          nearest[i] = std::min(nearest[i], angleRad(candidates[i].gravity_direction,
                                                     candidates[pick].gravity_direction));
      }
      if (static_cast<int>(chosen.size()) == params.poses && spread_rad > best_spread_rad) {
        best_spread_rad = spread_rad;
        best = chosen;
      }
    }
  }
  if (best.empty()) {
    std::ostringstream msg;
    msg << "FtCalibration poses: no raised centre pose near home gives " << params.poses
        << " clear poses (" << centres_tried
        << " centres clear of the workspace limits); give the poses in a file";
    throw FtCalibrationError(msg.str());
  }

  // Order: nearest in joint space (largest joint move) among the poses with a clear path.
  std::vector<Vector7d> ordered{best[0]};
  std::vector<Vector7d> left(best.begin() + 1, best.end());
  while (!left.empty()) {
    const Vector7d& from = ordered.back();
    std::size_t pick = left.size();
    double closest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < left.size(); ++i) {
      const double distance = (left[i] - from).cwiseAbs().maxCoeff();
      if (distance < closest &&
          probe.pathClearance(from, left[i], params.path_checks, workspace) >= 0.0) {
        closest = distance;
        pick = i;
      }
    }
    if (pick == left.size()) {
      throw FtCalibrationError("FtCalibration poses: no clear joint path from pose " +
                               std::to_string(ordered.size()) + " to any of the remaining " +
                               std::to_string(left.size()) + "; give the poses in a file");
    }
    ordered.push_back(left[pick]);
    left.erase(left.begin() + static_cast<std::ptrdiff_t>(pick));
  }
  return ordered;
}

const char* toString(FtCalibrationPhase phase) {
  static constexpr EnumName<FtCalibrationPhase> kNames[] = {
      {FtCalibrationPhase::kMoving, "moving"},       {FtCalibrationPhase::kSettling, "settling"},
      {FtCalibrationPhase::kAveraging, "averaging"}, {FtCalibrationPhase::kCollected, "collected"},
      {FtCalibrationPhase::kFailed, "failed"},
  };
  return nameOf(phase, kNames);
}

FtCalibrationProcedure::FtCalibrationProcedure(const plant::ArmModel& model_to_hand,
                                               const std::string& sensor_link,
                                               const std::vector<Vector7d>& poses,
                                               const FtCalibrationProcedureParams& params)
    : params_((params.validate(), params)),
      controller_(model_to_hand, params.controller),
      kinematics_(model_to_hand.clone()),
      sensor_link_(model_to_hand.linkIndex(sensor_link)),
      poses_(poses),
      detector_(params.stillness) {
  if (sensor_link_ < 0)
    throw std::invalid_argument("FtCalibrationProcedure: the sensor link '" + sensor_link +
                                "' is not in the arm chain");
  const double margin = params_.controller.joint_limit_margin_rad;
  for (std::size_t i = 0; i < poses_.size(); ++i) {
    if (!poses_[i].allFinite())
      throw FtCalibrationError("FtCalibrationProcedure: pose " + std::to_string(i) +
                               " has a non-finite joint value");
    for (int j = 0; j < kArmDof; ++j) {
      const double lower = model_to_hand.lowerLimits()[j] + margin;
      const double upper = model_to_hand.upperLimits()[j] - margin;
      if (poses_[i][j] < lower || poses_[i][j] > upper) {
        std::ostringstream msg;
        msg << "FtCalibrationProcedure: pose " << i << ": joint " << j + 1 << " = " << poses_[i][j]
            << " rad is outside [" << lower << ", " << upper
            << "] (the joint limits less a margin of " << margin << " rad)";
        throw FtCalibrationError(msg.str());
      }
    }
  }
  std::vector<control::FtSample> predicted(poses_.size());
  for (std::size_t i = 0; i < poses_.size(); ++i)
    predicted[i].gravity_in_sensor = gravityInSensorAt(poses_[i]);
  const int orientations = control::FtCalibration::countOrientations(
      predicted, params_.solver.min_orientation_angle_rad);
  if (orientations < params_.solver.min_orientations) {
    std::ostringstream msg;
    msg << "FtCalibrationProcedure: the " << poses_.size() << " poses give only " << orientations
        << " distinct sensor orientation" << (orientations == 1 ? "" : "s")
        << " (gravity directions at least "
        << params_.solver.min_orientation_angle_rad * 180.0 / M_PI << " deg apart), at least "
        << params_.solver.min_orientations
        << " needed: add poses that tilt the sensor about different axes";
    throw FtCalibrationError(msg.str());
  }
  samples_.reserve(poses_.size());
}

Eigen::Vector3d FtCalibrationProcedure::gravityInSensorAt(const Vector7d& q) const {
  kinematics_->setState(q, Vector7d::Zero(), false);
  return kinematics_->linkPose(sensor_link_).linear().transpose() * kinematics_->gravityInBase();
}

void FtCalibrationProcedure::fail(Failure failure) {
  failure_ = failure;
  phase_ = FtCalibrationPhase::kFailed;
  controller_.hold(q_);
}

void FtCalibrationProcedure::startMove() {
  phase_ = FtCalibrationPhase::kMoving;
  if (!controller_.moveTo(q_, poses_[static_cast<std::size_t>(pose_index_)]))
    fail(Failure::kMoveRefused);
}

FtCalibrationPhase FtCalibrationProcedure::update(const Vector7d& q,
                                                  const Vector7d& qd,
                                                  bool ft_sample_ready,
                                                  const Vector6d& ft_sample,
                                                  Vector7d& tau_nm) {
  if (!q.allFinite() || !qd.allFinite()) {
    tau_nm.setZero();  // the robot's gravity compensation alone; nothing non-finite leaves
    if (phase_ != FtCalibrationPhase::kFailed)
      fail(Failure::kNonFiniteState);
    return phase_;
  }
  q_ = q;
  if (!started_) {
    started_ = true;
    startMove();
  }
  if (controller_.update(q, qd, tau_nm) != JointControlStatus::kOk)
    tau_nm.setZero();
  gravity_in_sensor_.noalias() = controller_.model().linkPose(sensor_link_).linear().transpose() *
                                 controller_.model().gravityInBase();
  if (finished())
    return phase_;
  if (ft_sample_ready) {
    ++samples_seen_;
    if (!ft_sample.allFinite()) {
      failed_sample_ = ft_sample;
      fail(Failure::kNonFiniteSample);
      return phase_;
    }
  }

  switch (phase_) {
    case FtCalibrationPhase::kMoving:
      if (!controller_.moving()) {
        phase_ = FtCalibrationPhase::kSettling;
        detector_.reset();
      }
      break;
    case FtCalibrationPhase::kSettling:
    case FtCalibrationPhase::kAveraging: {
      if (!ft_sample_ready)
        break;
      const control::StillnessState state = detector_.update(ft_sample);
      if (state == control::StillnessState::kTimedOut) {
        fail(Failure::kNotSettled);
        break;
      }
      if (state != control::StillnessState::kStill) {
        phase_ = FtCalibrationPhase::kSettling;  // moved again: start the average over
        break;
      }
      if (phase_ == FtCalibrationPhase::kSettling) {
        phase_ = FtCalibrationPhase::kAveraging;
        wrench_sum_.setZero();
        gravity_sum_.setZero();
        averaged_ = 0;
      }
      wrench_sum_ += ft_sample;
      gravity_sum_ += gravity_in_sensor_;
      if (++averaged_ == params_.samples_per_pose) {
        control::FtSample sample;
        sample.wrench_in_sensor = wrench_sum_ / averaged_;
        sample.gravity_in_sensor = gravity_sum_ / averaged_;
        samples_.push_back(sample);
        ++pose_index_;
        if (pose_index_ == static_cast<int>(poses_.size())) {
          phase_ = FtCalibrationPhase::kCollected;
          controller_.hold(controller_.goal());
        } else {
          startMove();
        }
      }
      break;
    }
    case FtCalibrationPhase::kCollected:
    case FtCalibrationPhase::kFailed:
      break;
  }
  return phase_;
}

std::string FtCalibrationProcedure::error() const {
  if (phase_ != FtCalibrationPhase::kFailed)
    return "";
  std::ostringstream msg;
  msg << "F/T calibration stopped at pose " << pose_index_ << " of " << poses_.size() << ": ";
  switch (failure_) {
    case Failure::kNonFiniteSample:
      msg << "the F/T sensor gave a non-finite sample (" << failed_sample_.transpose() << ") after "
          << samples_seen_ << " samples; check the sensor and its connection";
      break;
    case Failure::kNonFiniteState:
      msg << "the arm reported a non-finite joint state";
      break;
    case Failure::kNotSettled:
      try {
        detector_.throwIfTimedOut();
        msg << "the sensor did not settle";
      } catch (const FtCalibrationError& e) {
        msg << e.what() << "; the arm or the sensor does not come to rest in this pose";
      }
      break;
    case Failure::kMoveRefused:
      msg << "the controller refused the move to this pose";
      break;
    case Failure::kNone:
      msg << "unknown failure";
      break;
  }
  return msg.str();
}

control::FtCalibrationResult FtCalibrationProcedure::solve() const {
  if (phase_ == FtCalibrationPhase::kFailed)
    throw FtCalibrationError(error());
  if (phase_ != FtCalibrationPhase::kCollected) {
    throw FtCalibrationError("F/T calibration not finished: " + std::to_string(samples_.size()) +
                             " of " + std::to_string(poses_.size()) + " poses recorded");
  }
  return control::FtCalibration::solve(samples_, params_.solver);
}

}  // namespace system
}  // namespace avatar_telemanip
