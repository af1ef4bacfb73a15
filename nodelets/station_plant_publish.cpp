// StationPlant: what the station reports after each step, in either mode (from the loop thread
// in real time, from the callback queue synchronized), from the message pools.
#include "station_plant.h"

#include "avatar_telemanip/nodelets/conversions.h"
#include "avatar_telemanip/nodelets/robot_contract.h"

namespace avatar_telemanip {
namespace nodelets {

void StationPlantNodelet::publishState(const ros::Time& stamp,
                                       bool publish_joints,
                                       bool publish_objects) {
  for (int s = 0; s < plant::kNumSides; ++s) {
    const plant::Side side = static_cast<plant::Side>(s);
    Arm& arm = arms_[s];
    const plant::ArmState& state = simulator_->armState(side);
    // The F/T sample before the state it belongs with: the controller answering the state
    // then has the newest sample (on one ordered queue, as in the synchronized mode, it is
    // taken before the state; TeleopSystem hands them over in the same order).
    if (simulator_->ftSampleReady(side)) {
      boost::shared_ptr<geometry_msgs::WrenchStamped> msg = arm.ft_pool.acquire();
      msg->header.stamp = stamp;
      wrenchToMsg(simulator_->ftSample(side), msg->wrench);
      arm.ft_pub.publish(boost::shared_ptr<const geometry_msgs::WrenchStamped>(msg));
    }
    {
      boost::shared_ptr<ArmState> msg = arm.state_pool.acquire();
      msg->header.stamp = stamp;
      msg->tick = static_cast<std::uint64_t>(state.tick);
      const Vector7d tau_measured = state.tauMeasuredWithoutGravity();
      for (int j = 0; j < kArmDof; ++j) {
        msg->q[j] = state.q[j];
        msg->dq[j] = state.qd[j];
        msg->tau_measured[j] = tau_measured[j];
      }
      wrenchToMsg(state.wrench_external_in_hand, msg->wrench_ext_hand);
      msg->mode = toMsgMode(state.mode);
      msg->reflex = toMsgReflex(state.reflex_reason);
      arm.state_pub.publish(boost::shared_ptr<const ArmState>(msg));
    }
    if (arm.hand_state_pub) {
      const auto& channels = simulator_->fingerChannels(side);
      boost::shared_ptr<HandState> msg = arm.hand_state_pool.acquire();
      msg->header.stamp = stamp;
      msg->header.seq = static_cast<std::uint32_t>(state.tick);
      for (std::size_t c = 0; c < channels.size(); ++c) {
        msg->position_rad[c] = channels[c].position_rad;
        msg->current_a[c] = channels[c].current_a;
      }
      arm.hand_state_pub.publish(boost::shared_ptr<const HandState>(msg));
    }
    if (arm.glove_state_pub) {
      const plant::GloveReadings glove = simulator_->gloveReadings(side);
      boost::shared_ptr<GloveState> msg = arm.glove_state_pool.acquire();
      msg->header.stamp = stamp;
      msg->header.seq = static_cast<std::uint32_t>(state.tick);
      for (int j = 0; j < plant::kGloveJoints; ++j)
        msg->joints_rad[j] = glove[j];
      arm.glove_state_pub.publish(boost::shared_ptr<const GloveState>(msg));
    }
    arm.refused.store(state.refused_total, std::memory_order_relaxed);
    arm.missed.store(state.missed_total, std::memory_order_relaxed);
    arm.missed_excused.store(state.missed_excused_total, std::memory_order_relaxed);
    arm.reflexes.store(state.reflex_count, std::memory_order_relaxed);
    arm.mode.store(static_cast<int>(state.mode), std::memory_order_relaxed);
    arm.reflex.store(static_cast<int>(state.reflex_reason), std::memory_order_relaxed);
    if (state.reflex_reason != plant::ReflexReason::kNone) {
      arm.last_reflex.store(static_cast<int>(state.reflex_reason), std::memory_order_relaxed);
      arm.last_reflex_joint.store(state.reflex_joint, std::memory_order_relaxed);
      arm.last_reflex_value.store(state.reflex_value, std::memory_order_relaxed);
      arm.last_reflex_limit.store(state.reflex_limit, std::memory_order_relaxed);
    }
  }

  if (publish_joints) {
    boost::shared_ptr<sensor_msgs::JointState> msg = joint_pub_.acquire();
    msg->header.stamp = stamp;
    joint_map_->read(*simulator_, msg->position.data(), msg->velocity.data());
    joint_pub_.publish(std::move(msg));
  }
  if (publish_objects && has_objects_)
    publishObjects(stamp);
  ticks_done_.fetch_add(1, std::memory_order_relaxed);
}

void StationPlantNodelet::publishObjects(const ros::Time& stamp) {
  boost::shared_ptr<geometry_msgs::PoseArray> msg = objects_pub_.acquire();
  msg->header.stamp = stamp;
  for (int i = 0; i < simulator_->objectCount(); ++i) {
    const Eigen::Isometry3d pose = simulator_->objectPoseInWorld(i);
    const Eigen::Quaterniond q(pose.linear());
    geometry_msgs::Pose& p = msg->poses[static_cast<std::size_t>(i)];
    p.position.x = pose.translation().x();
    p.position.y = pose.translation().y();
    p.position.z = pose.translation().z();
    p.orientation.w = q.w();
    p.orientation.x = q.x();
    p.orientation.y = q.y();
    p.orientation.z = q.z();
  }
  objects_pub_.publish(std::move(msg));
}

}  // namespace nodelets
}  // namespace avatar_telemanip
