// avatar_telemanip/VrController: operator mode 3 (the user study's "VR controller" mode) with rviz
// as the controller. An interactive marker per hand (6-DOF: drag in 3D plus an axis ring and arrow
// per axis) stands for a hand-held VR controller: pressing the mouse on the marker is the trigger
// (the clutch: the avatar hand follows the marker's motion relative to the press while it is
// held, control::VrController), releasing it lets go; the marker's menu entry "open / close hand"
// or a click on its button sphere toggles a set open and closed hand pose.
//
// It publishes what the operator station's arm and hand nodelets would: per side, at 1 kHz,
// <avatar_ns>/<side>/hand_pose_command (HandPoseCommand, frame "torso", stamped with ros::Time
// (the simulated clock when use_sim_time is set), seq +1 per command) and
// <avatar_ns>/<side>/glove_state (GloveState, 20 readings, header.seq +1 per sample). A tick whose
// clock has not advanced since the last one publishes nothing (a paused /clock), so stamps always
// increase.
//
// Parameters (private, all optional): avatar_ns ("/avatar"), server_ns ("vr_controller": the
// interactive marker server's topics <server_ns>/update, <server_ns>/feedback, resolved in the
// nodelet's namespace), marker_frame ("avatar/torso": the frame rviz draws the markers in; its
// poses are taken as torso-frame poses), rate (1000 [Hz], 100..2000), marker_scale (0.2 [m]),
// translation_scale (1.0), max_linear_velocity_m_per_s (0.5), max_angular_velocity_rad_per_s
// (2.0), max_linear_acceleration_m_per_s2 (2.0), hand_transition_s (0.5), workspace_min_m / workspace_max_m (3 numbers each) and
// open_glove_rad / closed_glove_rad (20 numbers each; <side>/open_glove_rad and
// <side>/closed_glove_rad set one hand's, e.g. a pinch for the right hand and a wider grip for
// the left). The initial hand poses are the station's
// home_hand (station/home_hand/<side>/xyz, rpy in the nodelet's namespace), else the hand 0.40 m
// ahead, 0.20 m to its side and 0.27 m below the shoulders, palm down.
//
// Threading model:
//  - the interactive marker server runs on the node's global callback queue (the manager's
//    spinner): each feedback updates that side's VrControllerInput and hands the whole snapshot to
//    the loop through a RealtimeBuffer (wait-free);
//  - one std::thread (steady clock, sleep_until on a fixed grid) reads the snapshots, steps both
//    VrControllers and publishes from message pools: no allocation, no lock, no string;
//  - a diagnostics timer reads counters the loop stores atomically.
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <interactive_markers/interactive_marker_server.h>
#include <interactive_markers/menu_handler.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <visualization_msgs/InteractiveMarker.h>
#include <visualization_msgs/InteractiveMarkerFeedback.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/control/vr_controller.h"
#include "avatar_telemanip/nodelets/fixed_rate_schedule.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

using visualization_msgs::InteractiveMarkerFeedback;
constexpr int kSides = 2;
const char* const kSideNames[kSides] = {"left", "right"};

Eigen::Quaterniond quaternionFromRpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

visualization_msgs::InteractiveMarkerControl axisControl(const std::string& name,
                                                         double x,
                                                         double y,
                                                         double z,
                                                         std::uint8_t mode) {
  visualization_msgs::InteractiveMarkerControl c;
  c.name = name;
  c.orientation.w = M_SQRT1_2;
  c.orientation.x = x * M_SQRT1_2;
  c.orientation.y = y * M_SQRT1_2;
  c.orientation.z = z * M_SQRT1_2;
  c.interaction_mode = mode;
  return c;
}

/// A control that always shows `shape` and moves as `mode` says.
visualization_msgs::InteractiveMarkerControl shapeControl(const std::string& name,
                                                          std::uint8_t mode,
                                                          const visualization_msgs::Marker& shape) {
  visualization_msgs::InteractiveMarkerControl c;
  c.name = name;
  c.interaction_mode = mode;
  c.always_visible = true;
  c.markers.push_back(shape);
  return c;
}

}  // namespace

class VrControllerNodelet : public nodelet::Nodelet {
 public:
  ~VrControllerNodelet() override {
    running_.store(false);
    if (loop_.joinable())
      loop_.join();
    server_.reset();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string avatar_ns = "/avatar";
    std::string server_ns = "vr_controller";
    double marker_scale_m = 0.2;
    configureOrFail(getName(), "VrController", [&] {
      readOptional(pnh, "avatar_ns", avatar_ns);
      readOptional(pnh, "server_ns", server_ns);
      readOptional(pnh, "marker_frame", marker_frame_);
      readOptional(pnh, "rate", rate_hz_);
      checkRange(pnh, "rate", rate_hz_, 100.0, 2000.0);
      readOptional(pnh, "marker_scale", marker_scale_m);
      checkRange(pnh, "marker_scale", marker_scale_m, 0.01, 2.0);
      control::VrControllerParameters p;
      readOptional(pnh, "translation_scale", p.translation_scale);
      readOptional(pnh, "max_linear_velocity_m_per_s", p.max_linear_velocity_m_per_s);
      readOptional(pnh, "max_angular_velocity_rad_per_s", p.max_angular_velocity_rad_per_s);
      readOptional(pnh, "max_linear_acceleration_m_per_s2", p.max_linear_acceleration_m_per_s2);
      readOptional(pnh, "hand_transition_s", p.hand_transition_s);
      readOptionalVector<3>(pnh, "workspace_min_m", p.workspace_min_m);
      readOptionalVector<3>(pnh, "workspace_max_m", p.workspace_max_m);
      readOptionalVector<control::kGloveJoints>(pnh, "open_glove_rad", p.open_glove_rad);
      readOptionalVector<control::kGloveJoints>(pnh, "closed_glove_rad", p.closed_glove_rad);
      for (int s = 0; s < kSides; ++s) {
        const std::string side = kSideNames[s];
        control::VrControllerParameters side_p = p;
        readOptionalVector<control::kGloveJoints>(pnh, side + "/open_glove_rad",
                                                  side_p.open_glove_rad);
        readOptionalVector<control::kGloveJoints>(pnh, side + "/closed_glove_rad",
                                                  side_p.closed_glove_rad);
        Eigen::Vector3d xyz(0.40, s == 0 ? 0.20 : -0.20, -0.27);  // [m]
        Eigen::Vector3d rpy(M_PI, 0.0, 0.0);                      // [rad]
        readOptionalVector<3>(nh, "station/home_hand/" + side + "/xyz", xyz);
        readOptionalVector<3>(nh, "station/home_hand/" + side + "/rpy", rpy);
        const Eigen::Quaterniond q = quaternionFromRpy(rpy[0], rpy[1], rpy[2]);
        controllers_[s] = std::make_unique<control::VrController>(side_p, xyz, q);
        // The marker starts on the hand; until the first press the snapshot is this pose.
        inputs_[s].position_m = xyz;
        inputs_[s].orientation = q;
        inputs_[s].position_at_press_m = xyz;
        inputs_[s].orientation_at_press = q;
        buffers_[s].write(inputs_[s]);
      }
    });

    // --- preallocate ---------------------------------------------------------------------
    HandPoseCommand pose_prototype;
    pose_prototype.header.frame_id = "torso";
    GloveState glove_prototype;
    glove_prototype.joints_rad.assign(control::kGloveJoints, 0.0);
    for (int s = 0; s < kSides; ++s) {
      pose_pools_[s].init(32, pose_prototype);
      glove_prototype.header.frame_id = std::string("operator/") + kSideNames[s] + "/hand";
      glove_pools_[s].init(32, glove_prototype);
    }

    // --- wiring ----------------------------------------------------------------------------
    for (int s = 0; s < kSides; ++s) {
      const std::string remote = avatar_ns + "/" + kSideNames[s] + "/";
      pose_pubs_[s] = nh.advertise<HandPoseCommand>(remote + "hand_pose_command", 10);
      glove_pubs_[s] = nh.advertise<GloveState>(remote + "glove_state", 10);
    }
    server_ = std::make_unique<interactive_markers::InteractiveMarkerServer>(
        nh.resolveName(server_ns), "", false);
    toggle_entry_ =
        menu_.insert("open / close hand",
                     [this](const InteractiveMarkerFeedback::ConstPtr& f) { onFeedback(f); });
    for (int s = 0; s < kSides; ++s) {
      server_->insert(makeMarker(s, marker_scale_m),
                      [this](const InteractiveMarkerFeedback::ConstPtr& f) { onFeedback(f); });
      menu_.apply(*server_, markerName(s));
    }
    server_->applyChanges();

    diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    diagnostics_->setHardwareID("vr_controller");
    diagnostics_->add("vr controller", this, &VrControllerNodelet::diagnose);
    diagnostics_timer_ = nh.createTimer(
        ros::Duration(1.0), [this](const ros::TimerEvent&) { diagnostics_->force_update(); });

    running_.store(true);
    loop_ = std::thread(&VrControllerNodelet::loop, this);
    NODELET_INFO("VrController: markers on %s (frame %s), commands to %s/<side>/ at %.0f Hz",
                 nh.resolveName(server_ns).c_str(), marker_frame_.c_str(), avatar_ns.c_str(),
                 rate_hz_);
  }

  static std::string markerName(int s) { return std::string(kSideNames[s]) + "_controller"; }

  visualization_msgs::InteractiveMarker makeMarker(int s, double scale_m) const {
    visualization_msgs::InteractiveMarker m;
    m.header.frame_id = marker_frame_;
    m.name = markerName(s);
    m.description = std::string(kSideNames[s]) +
                    " hand: hold the mouse to move (clutch); click the sphere or use the menu to "
                    "open / close";
    m.scale = static_cast<float>(scale_m);
    const Eigen::Vector3d& p = inputs_[s].position_m;
    const Eigen::Quaterniond& q = inputs_[s].orientation;
    m.pose.position.x = p.x();
    m.pose.position.y = p.y();
    m.pose.position.z = p.z();
    m.pose.orientation.w = q.w();
    m.pose.orientation.x = q.x();
    m.pose.orientation.y = q.y();
    m.pose.orientation.z = q.z();
    using C = visualization_msgs::InteractiveMarkerControl;
    // Free 3D drag on a box (the controller's body).
    visualization_msgs::Marker box;
    box.type = visualization_msgs::Marker::CUBE;
    box.scale.x = 0.35 * scale_m;
    box.scale.y = 0.2 * scale_m;
    box.scale.z = 0.1 * scale_m;
    box.color.r = s == 0 ? 0.2f : 0.9f;
    box.color.g = 0.5f;
    box.color.b = s == 0 ? 0.9f : 0.2f;
    box.color.a = 0.8f;
    m.controls.push_back(shapeControl("drag", C::MOVE_ROTATE_3D, box));
    // The button: a sphere at the controller's tip.
    visualization_msgs::Marker sphere;
    sphere.type = visualization_msgs::Marker::SPHERE;
    sphere.pose.position.x = 0.25 * scale_m;
    sphere.pose.orientation.w = 1.0;
    sphere.scale.x = sphere.scale.y = sphere.scale.z = 0.08 * scale_m;
    sphere.color.r = sphere.color.g = sphere.color.b = 0.95f;
    sphere.color.a = 1.0f;
    m.controls.push_back(shapeControl("toggle_hand", C::BUTTON, sphere));
    // Six axis controls.
    m.controls.push_back(axisControl("move_x", 1, 0, 0, C::MOVE_AXIS));
    m.controls.push_back(axisControl("rotate_x", 1, 0, 0, C::ROTATE_AXIS));
    m.controls.push_back(axisControl("move_y", 0, 0, 1, C::MOVE_AXIS));
    m.controls.push_back(axisControl("rotate_y", 0, 0, 1, C::ROTATE_AXIS));
    m.controls.push_back(axisControl("move_z", 0, 1, 0, C::MOVE_AXIS));
    m.controls.push_back(axisControl("rotate_z", 0, 1, 0, C::ROTATE_AXIS));
    return m;
  }

  // --- callback thread (the server's feedback) -------------------------------------------
  void onFeedback(const InteractiveMarkerFeedback::ConstPtr& f) {
    int s = -1;
    for (int k = 0; k < kSides; ++k)
      if (f->marker_name == markerName(k))
        s = k;
    if (s < 0) {
      rejected_feedback_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (!f->header.frame_id.empty() && f->header.frame_id != marker_frame_) {
      rejected_feedback_.fetch_add(1, std::memory_order_relaxed);
      NODELET_WARN_THROTTLE(1.0, "VrController: feedback in frame '%s', expected '%s': ignored",
                            f->header.frame_id.c_str(), marker_frame_.c_str());
      return;
    }
    control::VrControllerInput& in = inputs_[s];
    const Eigen::Vector3d p(f->pose.position.x, f->pose.position.y, f->pose.position.z);
    const Eigen::Quaterniond q(f->pose.orientation.w, f->pose.orientation.x, f->pose.orientation.y,
                               f->pose.orientation.z);
    switch (f->event_type) {
      case InteractiveMarkerFeedback::MOUSE_DOWN:
        // The button sphere is not the trigger: a click on it only toggles.
        if (f->control_name == "toggle_hand")
          return;
        in.trigger_held = true;
        ++in.presses;
        in.position_at_press_m = p;
        in.orientation_at_press = q;
        in.position_m = p;
        in.orientation = q;
        break;
      case InteractiveMarkerFeedback::POSE_UPDATE:
        in.position_m = p;
        in.orientation = q;
        break;
      case InteractiveMarkerFeedback::MOUSE_UP:
        if (f->control_name == "toggle_hand")
          return;
        in.position_m = p;
        in.orientation = q;
        in.trigger_held = false;
        break;
      case InteractiveMarkerFeedback::BUTTON_CLICK:
        ++in.toggles;
        break;
      case InteractiveMarkerFeedback::MENU_SELECT:
        if (f->menu_entry_id != toggle_entry_)
          return;
        ++in.toggles;
        break;
      default:
        return;
    }
    feedback_count_.fetch_add(1, std::memory_order_relaxed);
    buffers_[s].write(in);
  }

  // --- the loop thread -------------------------------------------------------------------
  void loop() {
    FixedRateSchedule schedule(steadyDuration(1.0 / rate_hz_), std::chrono::milliseconds(10));
    auto last = schedule.start();
    ros::Time last_stamp;
    std::array<control::VrControllerInput, kSides> in;
    while (running_.load(std::memory_order_relaxed) && ros::ok()) {
      const auto wake = schedule.sleep();
      const double dt_s = std::min(std::chrono::duration<double>(wake - last).count(), 0.02);
      last = wake;
      for (int s = 0; s < kSides; ++s) {
        if (buffers_[s].read(in[s]) &&
            controllers_[s]->apply(in[s]) != control::VrInputStatus::kAccepted)
          rejected_inputs_.fetch_add(1, std::memory_order_relaxed);
        controllers_[s]->update(dt_s);
      }
      const ros::Time stamp = ros::Time::now();
      if (stamp <= last_stamp)
        continue;  // the clock did not advance (a paused /clock): nothing new to stamp
      last_stamp = stamp;
      ++sequence_;
      for (int s = 0; s < kSides; ++s)
        publish(s, stamp);
      ticks_.fetch_add(1, std::memory_order_relaxed);
      for (int s = 0; s < kSides; ++s) {
        engaged_[s].store(controllers_[s]->engaged(), std::memory_order_relaxed);
        closed_[s].store(controllers_[s]->handClosed(), std::memory_order_relaxed);
      }
    }
  }

  void publish(int s, const ros::Time& stamp) {
    const control::VrController& vr = *controllers_[s];
    boost::shared_ptr<HandPoseCommand> pose = pose_pools_[s].acquire();
    pose->header.stamp = stamp;
    pose->header.seq = static_cast<std::uint32_t>(sequence_);
    pose->seq = sequence_;
    const Eigen::Vector3d& p = vr.positionTorsoHandM();
    const Eigen::Quaterniond& q = vr.orientationTorsoHand();
    pose->pose_torso_hand.position.x = p.x();
    pose->pose_torso_hand.position.y = p.y();
    pose->pose_torso_hand.position.z = p.z();
    pose->pose_torso_hand.orientation.w = q.w();
    pose->pose_torso_hand.orientation.x = q.x();
    pose->pose_torso_hand.orientation.y = q.y();
    pose->pose_torso_hand.orientation.z = q.z();
    pose_pubs_[s].publish(boost::shared_ptr<const HandPoseCommand>(pose));
    boost::shared_ptr<GloveState> glove = glove_pools_[s].acquire();
    glove->header.stamp = stamp;
    glove->header.seq = static_cast<std::uint32_t>(sequence_);
    const control::GloveVector& g = vr.gloveRad();
    for (int j = 0; j < control::kGloveJoints; ++j)
      glove->joints_rad[static_cast<std::size_t>(j)] = g[j];
    glove_pubs_[s].publish(boost::shared_ptr<const GloveState>(glove));
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    status.add("ticks published", ticks_.load());
    status.add("marker feedback", feedback_count_.load());
    status.add("feedback rejected (marker or frame)", rejected_feedback_.load());
    status.add("controller poses rejected", rejected_inputs_.load());
    for (int s = 0; s < kSides; ++s) {
      status.add(std::string(kSideNames[s]) + " clutch", engaged_[s].load() ? "held" : "released");
      status.add(std::string(kSideNames[s]) + " hand", closed_[s].load() ? "closed" : "open");
    }
    if (ticks_.load() == 0)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "not publishing (clock not running)");
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "publishing hand commands");
  }

  std::string marker_frame_ = "avatar/torso";
  double rate_hz_ = 1000.0;
  std::array<std::unique_ptr<control::VrController>, kSides> controllers_;
  std::array<control::VrControllerInput, kSides> inputs_{};  // callback thread only
  std::array<control::RealtimeBuffer<control::VrControllerInput>, kSides> buffers_;
  std::array<MessagePool<HandPoseCommand>, kSides> pose_pools_;
  std::array<MessagePool<GloveState>, kSides> glove_pools_;
  std::array<ros::Publisher, kSides> pose_pubs_, glove_pubs_;
  std::unique_ptr<interactive_markers::InteractiveMarkerServer> server_;
  interactive_markers::MenuHandler menu_;
  interactive_markers::MenuHandler::EntryHandle toggle_entry_ = 0;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  ros::Timer diagnostics_timer_;
  std::thread loop_;
  std::atomic<bool> running_{false};
  std::uint64_t sequence_ = 0;  // loop thread only
  std::atomic<std::uint64_t> ticks_{0}, feedback_count_{0}, rejected_feedback_{0},
      rejected_inputs_{0};
  std::array<std::atomic<bool>, kSides> engaged_{}, closed_{};
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::VrControllerNodelet, nodelet::Nodelet)
