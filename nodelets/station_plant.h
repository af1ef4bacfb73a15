// avatar_telemanip/StationPlant, the class shared by its files: one simulated station
// (plant::StationSimulator) behind the robot contract, in real time or synchronized over /clock.
//  - station_plant_nodelet.cpp: parameters, topics, onInit (the simulator, the message pools,
//    the wiring), the input callbacks, diagnostics;
//  - station_plant_real_time.cpp: the 1 kHz loop thread;
//  - station_plant_sync.cpp: the synchronized driver (its gate is station::SyncGate);
//  - station_plant_publish.cpp: the states published after each step, in either mode.
//
// Threading model:
//  - real time: the loop thread (std::thread, steady clock, sleep_until; it sets its own
//    scheduling, the station's real_time/priority/loop, nodelets/real_time_thread.h) owns the
//    simulator: it takes the newest command per arm from a wait-free RealtimeBuffer, steps 1 ms,
//    publishes the robot contract (intraprocess) from message pools and hands joint_states and
//    objects (for robot_state_publisher and rviz, over TCP) to the publishing thread
//    (nodelets/deferred_publisher.h); no allocation, no lock, no string building on that path.
//    The nodelet's input thread (its own queue, real_time/priority/inputs, nodelets/input_queue.h)
//    receives ArmCommand, HandCommand and FingerBrakes (converted to fixed-size values and
//    written into wait-free buffers): a command must reach its buffer within the tick, so it
//    does not wait behind the manager's shared worker threads. The callback queue serves recover
//    (a request flag the loop takes at the top of the next tick; the service thread waits for the
//    loop's answer);
//    a ros::Timer publishes diagnostics from counters the loop updates atomically (with the
//    loop's period error and wake-up lateness per report window, wait-free histograms);
//  - synchronized: no thread of its own; everything (steps, inputs, recover, diagnostics on a
//    wall timer) runs on the nodelet's single-threaded callback queue.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/callback_queue_interface.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/Trigger.h>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandCommand.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/HandState.h"
#include "avatar_telemanip/LinkFrame.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/nodelets/deferred_publisher.h"
#include "avatar_telemanip/nodelets/fixed_rate_schedule.h"
#include "avatar_telemanip/nodelets/input_queue.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/periodic_diagnostics.h"
#include "avatar_telemanip/nodelets/single_source.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/station/joint_state_map.h"
#include "avatar_telemanip/station/link_model.h"
#include "avatar_telemanip/station/rate_meter.h"
#include "avatar_telemanip/station/sync_gate.h"
#include "avatar_telemanip/station/tick_cost_histogram.h"

namespace avatar_telemanip {
namespace nodelets {

class StationPlantNodelet : public nodelet::Nodelet {
 public:
  ~StationPlantNodelet() override;

 private:
  static constexpr int kMaxCommandSize = 16;  // larger commands are refused as wrong-size anyway

  /// An ArmCommand as the loop takes it: fixed size, the received length kept so the arm's own
  /// check refuses a wrong size.
  struct TorqueCommand {
    std::array<double, kMaxCommandSize> tau_nm{};  // [Nm]
    int size = 0;
  };

  /// A HandCommand as the loop takes it (the simulator refuses a wrong size).
  struct FingerCommand {
    std::array<double, kMaxCommandSize> target_rad{};  // [rad]
    int size = 0;
  };

  using Brakes = std::array<bool, plant::kNumFingers>;

  struct Arm {
    ros::Subscriber command_sub;
    ros::Publisher state_pub;
    ros::Publisher ft_pub;
    ros::ServiceServer recover_srv;
    std::unique_ptr<control::RealtimeBuffer<TorqueCommand>> commands;
    MessagePool<ArmState> state_pool;
    MessagePool<geometry_msgs::WrenchStamped> ft_pool;
    std::atomic<int> recover_request{0};  // 1: the loop shall call recover()
    std::atomic<int> recover_result{0};   // 0 pending, 1 recovered, 2 not stopped
    std::atomic<std::uint64_t> commands_received{0};
    std::atomic<std::uint64_t> refused{0};
    std::atomic<std::uint64_t> missed{0};
    std::atomic<std::uint64_t> missed_excused{0};
    std::atomic<std::uint64_t> reflexes{0};
    std::atomic<int> mode{0};
    std::atomic<int> reflex{0};
    std::atomic<int> last_reflex{0};      // the reason of the latest reflex stop
    // The robot's one controlling client (as a Franka's FCI takes one): the first publisher of
    // arm_command and of hand_command; another one's commands and recover calls are refused.
    SingleSource command_source, hand_command_source;
    std::atomic<std::uint64_t> recover_refused{0};
    // Its joint or axis, value and limit (stored after the reason; diagnostics reads them once a
    // second, so a second stop within that second can pair one stop's reason with the other's).
    std::atomic<int> last_reflex_joint{-1};
    std::atomic<double> last_reflex_value{0.0}, last_reflex_limit{0.0};
    std::uint64_t reflexes_reported = 0;  // diagnostics thread only
    // Hand (avatar) or glove (operator).
    ros::Subscriber hand_command_sub, glove_brakes_sub;
    ros::Publisher hand_state_pub, glove_state_pub;
    std::unique_ptr<control::RealtimeBuffer<FingerCommand>> finger_commands;
    std::unique_ptr<control::RealtimeBuffer<Brakes>> glove_brakes;
    MessagePool<HandState> hand_state_pool;
    MessagePool<GloveState> glove_state_pool;
    Eigen::VectorXd finger_targets;  // [rad] preallocated
    std::atomic<std::uint64_t> hand_commands_refused{0};
  };

  // --- station_plant_nodelet.cpp ---------------------------------------------------------------
  void onInit() override;
  /// The parameters, the simulator and the joint-state map; throws naming what is wrong.
  void configure(const ros::NodeHandle& nh, const ros::NodeHandle& pnh);
  /// The message pools and the inputs' buffers, sized once.
  void preallocate(ros::NodeHandle& pnh);
  /// The topics, services and diagnostics of both modes.
  void advertise(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  static plant::Scenario loadScenario(const ros::NodeHandle& pnh,
                                      const std::string& source_dir,
                                      const std::string& name);
  // Callback threads (real time) or the callback queue (synchronized).
  void onCommand(int side, const ros::MessageEvent<const ArmCommand>& event);
  void onHandCommand(int side, const ros::MessageEvent<const HandCommand>& event);
  void onGloveBrakes(int side, const FingerBrakes::ConstPtr& msg);
  bool onRecover(int side, ros::ServiceEvent<std_srvs::Trigger::Request,
                                              std_srvs::Trigger::Response>& event);
  /// ~hand_over: every command stream (and, synchronized, every link stream) to its next
  /// publisher.
  bool onHandOver(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  // The drivers hand the inputs to the simulator (a refused finger command is counted).
  void applyTorqueCommand(int side, const TorqueCommand& command);
  void applyFingerCommand(int side, const FingerCommand& command);
  // Diagnostics timer.
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  // ~inject_step_failure (only with ~fault_injection true): the next step throws.
  bool onInjectStepFailure(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  // ~inject_stall (only with ~fault_injection true, real time): the loop thread sleeps
  // kInjectedStallMs once before its next tick, as a machine that took its core away.
  bool onInjectStall(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  static constexpr int kInjectedStallMs = 5;  // half overrun_resync's default 10 ms

  /// One simulator step, from the loop thread or the callback queue. An exception from the
  /// simulator (or an injected one) is caught: the plant stops for good (no further step, no
  /// state published, so the robot contract's communication reflex and the controllers' holds
  /// take over), keeps the reason for diagnostics (ERROR, logged once from there) and the manager
  /// goes on. Returns false once stopped. Allocates nothing.
  bool guardedStep();

  // --- station_plant_real_time.cpp: the loop thread --------------------------------------------
  void loop();
  /// One tick of the grid point `due`: its states are stamped with the ROS time of `due`, the
  /// robot's sample time, not with when a late loop got to it.
  void tick(SteadyClock::time_point due, bool publish_joints, bool publish_objects,
            bool excuse_missed);
  /// The newest command of each input, handed over by the callback threads.
  void takeRealTimeInputs();

  // --- station_plant_publish.cpp: the loop thread or the callback queue ------------------------
  /// Everything the station reports after a step, stamped `stamp`.
  void publishState(const ros::Time& stamp, bool publish_joints, bool publish_objects);
  /// The objects' poses in the station world, in the order of the object_names parameter.
  void publishObjects(const ros::Time& stamp);

  // --- station_plant_sync.cpp: the callback queue ----------------------------------------------
  void readSyncParameters(const ros::NodeHandle& pnh);
  void setUpSync(ros::NodeHandle& nh);
  /// Collects what this station's controllers send the other station on <link_ns>/<side>/<name>
  /// into the open frame: the message into `field`, true into `valid`; only `source`'s.
  template <typename M>
  ros::Subscriber subscribeOut(ros::NodeHandle& nh,
                               int side,
                               const std::string& name,
                               SingleSource& source,
                               boost::array<M, plant::kNumSides> LinkFrame::*field,
                               boost::array<std::uint8_t, plant::kNumSides> LinkFrame::*valid);
  /// Seconds of wall clock since setUpSync(): the time the gate is given.
  double syncWallS() const;
  bool syncConnected(std::string& missing) const;
  void onWatchdog(const ros::WallTimerEvent&);
  /// The link streams' one-source rule in diagnostics (refused publishers, hand-overs).
  void diagnoseSyncSources(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// `input` of `side` answered the states of `tick`: the next tick may be due.
  void syncAnswered(int side, station::SyncInput input, std::int64_t tick);
  void tryAdvance();
  void syncTick(std::int64_t k);
  void onControllersAnswered();
  void onAnswersTaken();
  void onRemoteFrame(const LinkFrame::ConstPtr& msg);
  void deliverRemote(std::int64_t k);
  bool dropped(std::uint64_t tick, station::LinkStream stream, int side);
  /// The frame's messages to this station's controllers, each unless the link model drops it.
  void relay(const LinkFrame& frame);
  /// One message of a frame, when valid and not dropped, republished from the side's pool.
  template <typename M>
  void relayOne(bool valid,
                const M& message,
                std::uint64_t tick,
                station::LinkStream stream,
                int side,
                MessagePool<M>& pool,
                ros::Publisher& publisher);

  // --- the station -----------------------------------------------------------------------------
  std::string station_;
  double joint_state_rate_hz_ = 100.0;         // [Hz]
  double objects_rate_hz_ = 100.0;             // [Hz]
  double scenario_start_s_ = 0.0;              // [s] simulator time of the scenario's t = 0
  int joint_state_every_ = 10;                 // [ticks]
  int objects_every_ = 10;                     // [ticks]
  std::unique_ptr<plant::Scenario> scenario_;  // outlives the simulator's use of it
  std::unique_ptr<plant::StationSimulator> simulator_;
  std::array<Arm, plant::kNumSides> arms_;
  std::unique_ptr<station::JointStateMap> joint_map_;
  DeferredPublisher<sensor_msgs::JointState> joint_pub_;
  DeferredPublisher<geometry_msgs::PoseArray> objects_pub_;
  bool has_objects_ = false;
  sensor_msgs::JointState joints_prototype_;     // preallocate() to advertise()
  geometry_msgs::PoseArray objects_prototype_;
  PeriodicDiagnostics diagnostics_;  // published on publishing_ in real time
  station::RateMeter loop_rate_;  // [Hz] ticks between diagnostics reports
  std::uint64_t last_diag_stalled_ = 0;
  std::atomic<std::uint64_t> ticks_done_{0};

  // --- real time -------------------------------------------------------------------------------
  double overrun_resync_s_ = 0.01;     // [s]
  double min_answer_time_s_ = 0.0002;  // [s]
  std::atomic<std::uint64_t> overruns_{0};
  // guardedStep(): the simulator failed (for good), and why.
  std::atomic<bool> step_failed_{false};
  std::atomic<bool> inject_step_failure_{false};
  std::atomic<bool> inject_stall_{false};
  std::array<char, 256> step_failure_what_{};
  bool step_failure_logged_ = false;  // the diagnostics thread's
  ros::ServiceServer inject_failure_srv_;
  ros::ServiceServer inject_stall_srv_;
  std::atomic<std::uint64_t> late_ticks_{0};  // ticks too soon after the last states
  // Written by the loop thread, read by the diagnostics timer: |wake-up interval - 1 ms| and how
  // late sleep_until() returned [ns].
  station::TickCostHistogram period_error_;
  station::TickCostHistogram wake_lateness_;
  // Wake-up to the end of the tick's publishing [ns]: the step, the inputs and the publishes
  // (where a publish waits for roscpp's topic lock, it shows here, not in the lateness).
  station::TickCostHistogram tick_cost_;
  ThreadPlan threads_;         // the loop's, the inputs' and the publisher's scheduling
  InputQueue inputs_;          // the arms' command subscriptions (real time)
  PublishingThread publishing_;  // joint_states, objects (real time)
  std::atomic<bool> running_{false};
  std::thread loop_;

  // --- synchronized (touched only by the callback queue's one thread) --------------------------
  // The latest answer of each input; the gate knows which states it answers.
  struct SyncAnswers {
    TorqueCommand command;
    FingerCommand fingers;
    Brakes brakes{};
  };
  struct SyncSide {
    ros::Subscriber out_a, out_b;  // what the controllers send the remote station
    // Their one source each (the station's controller nodelet): another publisher on the
    // station's link topics is refused and never reaches the remote station (as LinkRelay).
    SingleSource source_a, source_b;
    ros::Publisher in_a, in_b;     // what the remote station sent, delayed
    MessagePool<HandPoseCommand> pose_pool;
    MessagePool<GloveState> glove_pool;
    MessagePool<AvatarFeedback> feedback_pool;
    MessagePool<FingerBrakes> brakes_pool;
  };
  bool sync_ = false;
  station::SyncGateParameters sync_parameters_;
  station::SyncGate gate_;
  bool publish_clock_ = true;
  std::unique_ptr<station::LinkModel> link_;  // which remote messages arrive
  std::string link_ns_, remote_ns_;
  std::array<SyncAnswers, plant::kNumSides> sync_answers_;
  std::array<SyncSide, plant::kNumSides> sync_sides_;
  MessagePool<LinkFrame> frame_pool_;
  boost::shared_ptr<LinkFrame> out_frame_;
  ros::Publisher frame_pub_, clock_pub_;
  ros::Subscriber frame_sub_;
  ros::ServiceServer hand_over_srv_;  // ~hand_over (onHandOver)
  std::uint64_t commands_refused_reported_ = 0;  // diagnostics' 
  std::uint64_t sync_refused_reported_ = 0;  // diagnostics'
  rosgraph_msgs::Clock clock_msg_;
  std::vector<LinkFrame::ConstPtr> remote_frames_;  // ring by tick
  std::array<LinkFrame::ConstPtr, 8> late_;
  int late_count_ = 0;
  std::int64_t delivered_up_to_ = -1;
  ros::WallTime last_stall_warning_;
  ros::CallbackQueueInterface* queue_ = nullptr;
  ros::CallbackInterfacePtr marker_, marker2_;
  ros::WallTimer watchdog_;
  ros::WallTime sync_started_wall_;
  std::atomic<std::uint64_t> frames_received_{0}, late_frames_{0}, messages_dropped_{0};
};

}  // namespace nodelets
}  // namespace avatar_telemanip
