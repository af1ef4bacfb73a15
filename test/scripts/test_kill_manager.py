#!/usr/bin/env python3
"""A station's nodelet manager killed mid-task (SIGKILL, real processes, real time): the other
station stays safe, and a restart of the killed station resumes teleoperation with the fades.

Starts a master on a free port and launch/avatar_station.launch and launch/operator_station.launch
(sim:=true, real time) as two roslaunch processes, in the devel space's environment. This script
is a ROS node watching the right arm of both stations: /avatar/right/feedback (1 kHz: the avatar
arm's state, its joints, from which the hand's position by forward kinematics of
/avatar/robot_description, the reason of its last stop, and the last command it applied),
/avatar/right/hand_pose_command (the operator's commands), /operator/right/telemetry (100 Hz: the
share of force feedback applied, the age of the last avatar feedback, the limit-avoidance scalars)
and /diagnostics. Teleoperation runs when the avatar arm follows and the operator arm applies the
whole force feedback; a kill comes after STEADY_FOLLOWING_S of uninterrupted following. Then,
each case on a running pair of stations:

 operator_manager_killed: SIGKILL to /operator/manager. Asserted from the avatar's messages: the
   avatar arm holds within its command timeout (the feedback stamp of the first holding state
   against the stamp of the last command it applied), the hand moves less than MAX_HOLD_MOTION_M
   from where it was when holding began until the restarted operator station commands again, and
   the diagnostics count the command timeout. The operator station is restarted (its roslaunch
   ended and started again): the avatar arm fades in (the length of the fade that ends in
   following, from feedback stamps: 3 s), then follows (median distance of the hand to the
   command it applied under MAX_FOLLOW_ERROR_M). A reflex stop of the robot's own checks (on a
   loaded machine: its communication check, the controller's answers late) is braking, not
   motion: it is reported, and the arm must be holding once it has recovered; a fade interrupted
   by such a stop or by a gap in the commands starts again.
 avatar_manager_killed: SIGKILL to /avatar/manager. Asserted from the operator's telemetry: the
   force-feedback share starts to fall when the feedback's age passes the operator arm's timeout
   (within one telemetry period) and reaches 0 within the timeout plus the fade time; the
   controller keeps running and limit avoidance stays on (the telemetry keeps its rate, the
   joint-limit scalars of the operator arm and of the predicted avatar arm stay finite in [0, 1],
   the avatar prediction never reports a non-finite state, which would switch its limit torque
   off); the diagnostics report stale feedback and count the timeout. The avatar station is
   restarted: the force feedback fades in again to the full share within the fade time (plus
   FEEDBACK_RETURN_MARGIN_S) of the new avatar's first feedback, and the new avatar arm fades in
   and follows.

The task: the scenario SCENARIO (config/scenarios/, `scenario:=` to both station launches; the
simulated human follows it from its plant's start, so a restarted operator station begins it
again): the hands move slowly through the workspace, and each kill comes while the operator's
hand moves (at least MIN_TASK_SPEED_M_PER_S, from its commands). --scenario "" runs with the
human at rest (no speed check).

Real time: the cases' figures presuppose that the stations keep their 1 kHz loops. Where
permitted, each station's manager runs at SCHED_RR on a core of its own (RT_PRIORITY). A case that
fails while a plant's loop rate (its diagnostics) fell below MIN_PLANT_RATE_HZ, or its wake-up
lateness p99 rose above MAX_PLANT_LATENESS_P99_US, is reported as skipped, with the figures and
what went wrong, not as passed.

Usage: /usr/bin/python3 test/scripts/test_kill_manager.py --junit FILE [--build-dir DIR]
       [--case operator|avatar] [--scenario NAME] [--keep]
"""

import argparse
import collections
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
import traceback
import xmlrpc.client

import numpy as np

from script_test_support import (Case, Chain, Failed, Processes, devel_env, find_build_dir, free_port,
                                 station_scheduling_args, realtime_permitted, require, wait_for,
                                 write_junit)

SIDE = "right"
START_TIMEOUT_S = 60.0  # master, both stations, F/T tares, the avatar's first fade (3 s)
HOLD_TIMEOUT_S = 2.0  # from the kill until the avatar reports holding
HOLD_WATCH_S = 2.0  # the stations stay apart this long before the restart
RESTART_TIMEOUT_S = 40.0  # a station's roslaunch until teleoperation resumes
RESUME_TIMEOUT_S = 20.0  # from following again until the whole force feedback is back
# Avatar arm (config/nodelets/avatar.yaml, cfg/AvatarArm.cfg defaults).
COMMAND_TIMEOUT_S = 0.1
FADE_TIME_S = 3.0
HOLD_LATENCY_MARGIN_S = 0.1  # transport and scheduling on a loaded machine, beyond the timeout
FADE_TOLERANCE_S = 0.15  # fade length measured from feedback stamps
MAX_HOLD_MOTION_M = 0.005
MAX_FOLLOW_ERROR_M = 0.010  # median, hand to the applied command once following again
MIN_TASK_SPEED_M_PER_S = 0.02  # with a scenario, the operator's hand at the kill
# Operator arm (control::OperatorArmControllerParams defaults).
FEEDBACK_TIMEOUT_S = 0.1
FEEDBACK_FADE_TIME_S = 0.5
TELEMETRY_PERIOD_S = 0.01  # config/nodelets/operator.yaml: 100 Hz
FEEDBACK_RETURN_MARGIN_S = 0.5  # a restarted avatar's feedback taken, beyond the fade-in
MIN_TELEMETRY_RATE_HZ = 50.0  # while the avatar is gone (nominal 100)
MIN_LOOP_RATE_SHARE = 0.9  # of 1 kHz, the operator loop (its diagnostics warn below)
SCENARIO = "free_motion"
PREDICTION_NON_FINITE = 2  # control::PredictionStatus::kNonFinite
# The stations run at this niceness (when allowed): their 1 kHz loops are real time, and on a
# machine shared with compilers at niceness 0 the whole-system force-feedback loop, with 20 to
# 100 ms gaps in the command stream, runs into the avatar's force reflex every few seconds. A
# restarted station starts at niceness 0 and is raised once it talks to the other station: on
# one machine its start-up (roslaunch, URDF generation, the plant's construction) would otherwise
# starve the other station's loop into the robot's communication reflex, which two computers
# would not see.
STATION_NICENESS = -10
# Where this process may (CAP_SYS_NICE, two cores or more), each station's 1 kHz threads run at
# SCHED_RR on a core of its own (launch args real_time_policy and cpus; the nodelets raise their
# own threads), as a station computer runs its loops: under the default scheduler on a two-core machine shared with this node
# and the master, the plants' loops woke up to 9 ms late at the 99th percentile and about one
# tick in twenty went without the controllers' answer; the stale torques kicked the avatar's
# wrist into the joint-velocity reflex now and then. At SCHED_RR: p99 under 0.3 ms, a few missed
# ticks in four thousand.
RT_PRIORITY = 80
SINCE_SCAN_MARGIN_S = 0.5  # Watcher.since()
# A case that fails while a plant's loop ran below this rate is skipped, not failed: the machine
# did not give the stations real time (its cores shared with other work), which is what the
# case's figures presuppose; the reason and the rates are reported.
MIN_PLANT_RATE_HZ = 950.0
# ... or while a plant's loop woke up later than this at the 99th percentile of a report window
# (the station loops' goal: a period error p99 under 0.2 ms).
MAX_PLANT_LATENESS_P99_US = 1000.0
STEADY_FOLLOWING_S = 0.5  # the kill comes after this long of uninterrupted following

HOLDING, FADING_IN, FOLLOWING, STOPPED = 0, 1, 2, 3
REFLEX_NAMES = {1: "joint torque", 2: "joint velocity", 3: "Cartesian force",
                4: "communication", 5: "joint limit", 6: "Cartesian torque"}  # ArmState.REFLEX_*
STATE_NAMES = {HOLDING: "holding", FADING_IN: "fading in", FOLLOWING: "following",
               STOPPED: "stopped"}


# ------------------------------------------------------------------ the watching node
class Watcher:
    """Subscriptions of this node; each sample is kept with its stamp (or receipt time)."""

    def __init__(self, rospy, msgs):
        self.rospy = rospy
        self.lock = threading.Lock()
        n = 120000  # 2 minutes at 1 kHz
        self.arm_states = collections.deque(maxlen=n)  # (stamp [s], q)
        self.reflexes = collections.deque(maxlen=1000)  # (stamp, REFLEX_*) at each stop
        self.last_state = None
        # (stamp, state, last command stamp, seq, receipt time)
        self.feedback = collections.deque(maxlen=n)
        self.commands = collections.deque(maxlen=n)  # (stamp, seq, position in torso)
        self.telemetry = collections.deque(maxlen=n // 10)  # (receipt time, data)
        self.diagnostics = collections.deque(maxlen=2000)  # (receipt time, name, {key: value})
        self.labels = None
        ns_a, ns_o = "/avatar/%s/" % SIDE, "/operator/%s/" % SIDE
        sub = rospy.Subscriber
        self.subs = [
            sub(ns_a + "feedback", msgs.AvatarFeedback, self.on_feedback, queue_size=2000,
                tcp_nodelay=True),
            sub(ns_a + "hand_pose_command", msgs.HandPoseCommand, self.on_command,
                queue_size=2000, tcp_nodelay=True),
            sub(ns_o + "telemetry", msgs.Float64MultiArray, self.on_telemetry, queue_size=50),
            sub("/diagnostics", msgs.DiagnosticArray, self.on_diagnostics, queue_size=50),
        ]

    def on_feedback(self, msg):
        now = self.rospy.get_time()
        stamp = msg.header.stamp.to_sec()
        with self.lock:
            self.feedback.append((stamp, msg.state, msg.last_command_stamp.to_sec(),
                                  msg.last_command_seq, now))
            # The feedback carries the joints of the state it answered and the reason of the
            # last stop: no 1 kHz arm-state subscription (this node shares the machine's two
            # cores with both stations' real-time loops).
            self.arm_states.append((stamp, tuple(msg.q)))
            if msg.state == STOPPED and self.last_state != STOPPED:
                self.reflexes.append((stamp, msg.stop_reason))
            self.last_state = msg.state

    def on_command(self, msg):
        p = msg.pose_torso_hand.position
        with self.lock:
            self.commands.append((msg.header.stamp.to_sec(), msg.seq, (p.x, p.y, p.z)))

    def on_telemetry(self, msg):
        now = self.rospy.get_time()
        with self.lock:
            if self.labels is None and msg.layout.dim:
                self.labels = msg.layout.dim[0].label.split(",")
            self.telemetry.append((now, tuple(msg.data)))

    def on_diagnostics(self, msg):
        now = self.rospy.get_time()
        with self.lock:
            for status in msg.status:
                values = dict((kv.key, kv.value) for kv in status.values)
                self.diagnostics.append((now, status.name, values))

    # --- queries ------------------------------------------------------------------------------
    def last(self, name):
        with self.lock:
            d = getattr(self, name)
            return d[-1] if d else None

    def since(self, name, t0, t1=float("inf")):
        """The samples stamped in [t0, t1], oldest first. Read from the newest end: the queries
        ask for recent windows, and the waits poll them every few ms, so a scan of the whole
        two minutes would take this node a core of the two the stations' loops need. Stamps
        only grow (a restarted station stamps later); SINCE_SCAN_MARGIN_S past t0 allows for
        samples that came out of order."""
        out = []
        stop = t0 - SINCE_SCAN_MARGIN_S
        with self.lock:
            for s in reversed(getattr(self, name)):
                if s[0] < stop:
                    break
                if t0 <= s[0] <= t1:
                    out.append(s)
        out.reverse()
        return out

    def field(self, sample, label):
        return sample[1][self.labels.index(label)]

    def diagnostics_of(self, suffix, t0):
        """The first status named ...suffix received after t0, or None."""
        with self.lock:
            for stamp, name, values in self.diagnostics:
                if stamp > t0 and name.endswith(suffix):
                    return values
        return None


def wait_for_sample(w, name, t0, predicate, timeout_s, period_s=0.02):
    """The first of w's samples `name` stamped at t0 or later for which predicate holds, or None
    after timeout_s; each poll reads only what came since the last (and SINCE_SCAN_MARGIN_S)."""
    start = [t0]

    def poll():
        samples = w.since(name, start[0])
        hit = next((s for s in samples if predicate(s)), None)
        if hit is None and samples:
            start[0] = max(start[0], samples[-1][0] - SINCE_SCAN_MARGIN_S)
        return hit
    return wait_for(poll, timeout_s, period_s)


# ------------------------------------------------------------------ the two stations
class Stations:
    def __init__(self, procs, env, scenario_args):
        self.procs = procs
        self.env = env
        self.scenario_args = scenario_args
        self.launches = {}
        self.starts = collections.Counter()
        rt = realtime_permitted(RT_PRIORITY)
        self.scheduling_args = station_scheduling_args("rr" if rt else "default")
        self.scheduling = (
            "1 kHz threads: operator %s, avatar %s" % (" ".join(self.scheduling_args["operator"]),
                                                       " ".join(self.scheduling_args["avatar"]))
            if rt else
            "default scheduler at niceness %d (SCHED_RR not permitted here, or one core)"
            % STATION_NICENESS)

    def start(self, station):
        self.starts[station] += 1
        niceness = STATION_NICENESS if self.starts[station] == 1 else 0
        args = ["nice", "-n", str(niceness), "roslaunch", "avatar_telemanip",
                "%s_station.launch" % station, "sim:=true", "output:=log"]
        args += self.scenario_args
        args += self.scheduling_args[station]
        self.launches[station] = self.procs.start("%s_launch" % station, args, self.env)

    def stop(self, station):
        Processes.end(self.launches.pop(station))

    def raise_priority(self, station):
        """Every thread of station's roslaunch and its nodes to STATION_NICENESS (best effort)."""
        root = self.launches[station].pid
        parents = {}
        for entry in os.listdir("/proc"):
            if entry.isdigit():
                try:
                    with open("/proc/%s/stat" % entry) as f:
                        parents[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
                except (OSError, IndexError, ValueError):
                    pass
        tree = set([root])
        grown = True
        while grown:
            more = set(pid for pid, parent in parents.items() if parent in tree) - tree
            tree |= more
            grown = bool(more)
        for pid in tree:
            try:
                for tid in os.listdir("/proc/%d/task" % pid):
                    os.setpriority(os.PRIO_PROCESS, int(tid), STATION_NICENESS)
            except (OSError, ValueError):
                pass

    def manager_alive(self, station):
        try:
            os.kill(self.manager_pid(station), 0)
            return True
        except (Failed, OSError):
            return False

    def ensure_running(self, station):
        """Starts station again when its manager is not running (an earlier case failed)."""
        p = self.launches.get(station)
        if p is not None and p.poll() is None and self.manager_alive(station):
            return
        if p is not None:
            self.stop(station)
        self.start(station)
        time.sleep(5.0)  # past the start-up burst (the case waits for teleoperation)
        self.raise_priority(station)

    def manager_pid(self, station):
        master = xmlrpc.client.ServerProxy(self.env["ROS_MASTER_URI"])
        code, text, uri = master.lookupNode("/kill_manager_test", "/%s/manager" % station)
        require(code == 1, "the master does not know /%s/manager: %s" % (station, text))
        code, text, pid = xmlrpc.client.ServerProxy(uri).getPid("/kill_manager_test")
        require(code == 1, "getPid of /%s/manager: %s" % (station, text))
        return pid

    def log(self, station):
        return self.procs.log("%s_launch" % station)


def teleoperating(w):
    """True when the avatar arm follows and the operator arm applies the whole force feedback."""
    fb = w.last("feedback")
    tm = w.last("telemetry")
    if fb is None or tm is None or w.labels is None:
        return False
    fresh = time.time() - tm[0] < 0.5 and w.rospy.get_time() - fb[0] < 0.5
    return fresh and fb[1] == FOLLOWING and w.field(tm, "feedback_fade") >= 1.0


def steady_teleoperation(w, timeout_s, moving=False):
    """Waits for teleoperation with the avatar arm following for STEADY_FOLLOWING_S without a
    break and, when moving, the operator's hand moving (the scenario's keyframes are moments of
    rest); True on success."""
    def steady():
        if not teleoperating(w):
            return False
        now = w.rospy.get_time()
        recent = w.since("feedback", now - STEADY_FOLLOWING_S)
        if len(recent) < 0.5 * 1000.0 * STEADY_FOLLOWING_S or \
                any(s[1] != FOLLOWING for s in recent):
            return False
        return not moving or hand_speed(w, now) >= 3 * MIN_TASK_SPEED_M_PER_S
    return wait_for(steady, timeout_s, 0.005)


def follow_errors(w, chain, t0, t1):
    """Distances [m] between the avatar hand (arm states stamped in [t0, t1]) and the position of
    the command the arm applied at that tick (its feedback of the same stamp names it)."""
    states = dict((round(stamp, 6), q) for stamp, q in w.since("arm_states", t0, t1))
    positions = dict((seq, p) for _, seq, p in w.since("commands", t0 - 5.0, t1))
    errors = []
    for stamp, _, _, seq, _ in w.since("feedback", t0, t1)[::5]:
        q = states.get(round(stamp, 6))
        if q is not None and seq in positions:
            errors.append(float(np.linalg.norm(chain.position(q) - np.array(positions[seq]))))
    require(len(errors) > 20, "too few arm states matched to applied commands between %.2f and "
            "%.2f (%d)" % (t0, t1, len(errors)))
    return errors


def hand_speed(w, t_end, window_s=0.1):
    """The operator hand's speed [m/s] from its commands over window_s before t_end."""
    commands = w.since("commands", t_end - window_s, t_end)
    if len(commands) < 2:
        return 0.0
    (t0, _, p0), (t1, _, p1) = commands[0], commands[-1]
    return float(np.linalg.norm(np.array(p1) - np.array(p0))) / max(1e-3, t1 - t0)


def transitions(samples):
    """(stamp, state) at each change of state in feedback samples."""
    out = []
    for s in samples:
        if not out or out[-1][1] != s[1]:
            out.append((s[0], s[1]))
    return out


def fade_in_after(w, t0, case, who):
    """Waits for the avatar arm to fade in and follow after t0; checks the length of the fade
    that ended in following, from feedback stamps; returns the stamp following began. A fade
    interrupted (a gap in the commands longer than the timeout, a reflex stop) starts again:
    reported, not failed."""
    fading = wait_for_sample(w, "feedback", t0, lambda s: s[1] == FADING_IN,
                             RESTART_TIMEOUT_S)
    require(fading, "the avatar arm did not fade in within %.0f s of the %s restart"
            % (RESTART_TIMEOUT_S, who))
    following = wait_for_sample(w, "feedback", fading[0], lambda s: s[1] == FOLLOWING,
                                3 * FADE_TIME_S + 5.0)
    changes = transitions(w.since("feedback", fading[0], w.rospy.get_time()))
    reflexes = ["%s at %.3f s" % (REFLEX_NAMES.get(r, str(r)), t - fading[0])
                for t, r in w.since("reflexes", fading[0])]
    operator = w.diagnostics_of("operator/plant: plant", w.rospy.get_time() - 1.5) or {}
    reflex_report = ("avatar %s arm reflexes (the robot's reason): %s; operator plant: %s"
                     % (SIDE, reflexes, dict((k, v) for k, v in operator.items()
                                             if "reflex" in k)))
    require(following, "the avatar arm faded in but did not follow within %.0f s; states: %s; %s"
            % (3 * FADE_TIME_S + 5.0, [(round(t - fading[0], 3), STATE_NAMES[x])
                                       for t, x in changes], reflex_report))
    before = [c for c in changes if c[0] < following[0]]
    require(before and before[-1][1] == FADING_IN, "following began without a fade: %s"
            % [(round(t - fading[0], 3), STATE_NAMES[x]) for t, x in changes])
    fade_s = following[0] - before[-1][0]
    case.note("avatar arm fade-in after the %s restart: %.3f s (feedback stamps; nominal %.1f s); "
              "states from the first fade to following: %s"
              % (who, fade_s, FADE_TIME_S,
                 ["%s at %.3f s" % (STATE_NAMES[x], t - fading[0]) for t, x in before]))
    case.note(reflex_report)
    require(abs(fade_s - FADE_TIME_S) <= FADE_TOLERANCE_S,
            "the fade-in took %.3f s (nominal %.1f s +- %.2f)"
            % (fade_s, FADE_TIME_S, FADE_TOLERANCE_S))
    return following[0]


def check_follows(w, chain, t_following, case):
    time.sleep(1.0)  # one second of following to look at
    changes = transitions(w.since("feedback", t_following, t_following + 1.0))
    stops = ["%s at %.3f s" % (REFLEX_NAMES.get(r, str(r)), t - t_following)
             for t, r in w.since("reflexes", t_following, t_following + 1.0)]
    require(all(state == FOLLOWING for _, state in changes),
            "the avatar arm left following within 1 s: %s; reflex stops: %s"
            % (["%s at %.3f s" % (STATE_NAMES.get(st, str(st)), t - t_following)
                for t, st in changes], stops))
    errors = follow_errors(w, chain, t_following + 0.2, t_following + 1.0)
    median = float(np.median(errors))
    case.note("avatar hand to the position of the command applied, while following again: "
              "median %.2f mm, max %.2f mm (limit of the median %.0f mm); operator hand %.3f m/s"
              % (1e3 * median, 1e3 * max(errors), 1e3 * MAX_FOLLOW_ERROR_M,
                 hand_speed(w, t_following + 1.0)))
    require(median < MAX_FOLLOW_ERROR_M, "the avatar hand does not follow the operator: median "
            "%.2f mm from the command applied" % (1e3 * median))


def check_mid_task(w, t_kill, case, moving):
    time.sleep(0.2)  # the commands sent before the kill have arrived
    last = w.since("commands", t_kill - 1.0, t_kill)
    speed = hand_speed(w, last[-1][0]) if last else 0.0
    case.note("operator hand speed just before the kill: %.3f m/s" % speed)
    if moving:
        require(speed >= MIN_TASK_SPEED_M_PER_S, "the kill did not come mid-task: the operator "
                "hand moved %.3f m/s (scenario given: at least %.2f)"
                % (speed, MIN_TASK_SPEED_M_PER_S))


def case_operator_killed(w, chain, stations, case):
    stations.ensure_running("avatar")
    stations.ensure_running("operator")
    before = w.diagnostics_of("avatar %s arm" % SIDE, w.rospy.get_time() - 1.0) or \
        w.diagnostics_of("avatar %s arm" % SIDE, 0.0)
    require(steady_teleoperation(w, RESTART_TIMEOUT_S, stations.scenario_args != []),
            "no steady teleoperation (and hand motion) to begin with")
    pid = stations.manager_pid("operator")
    t_kill = w.rospy.get_time()
    os.kill(pid, signal.SIGKILL)
    case.note("SIGKILL to /operator/manager (pid %d)" % pid)
    check_mid_task(w, t_kill, case, stations.scenario_args != [])
    left = wait_for_sample(w, "feedback", t_kill - 0.2, lambda s: s[1] != FOLLOWING,
                           HOLD_TIMEOUT_S)
    require(left, "the avatar arm still follows %.1f s after the kill" % HOLD_TIMEOUT_S)
    t_hold, state, last_command_stamp, last_seq, _ = left
    latency = t_hold - last_command_stamp
    stall = max(s[4] - s[0] for s in w.since("feedback", t_kill - 0.5, t_kill + 0.5))
    case.note("largest delay of the avatar arm's feedback (receipt - stamp) within 0.5 s of the "
              "kill: %.1f ms" % (1e3 * stall))
    if state == STOPPED:
        # The robot's own reflex (its answers came late) brakes the arm: safe, not the hold.
        diag = wait_for(lambda: w.diagnostics_of("avatar %s arm" % SIDE, t_hold), 2.5, 0.1)
        case.note("a reflex stopped the avatar arm %.1f ms after the last command it applied "
                  "(last stop reason: %s); it holds after the recovery"
                  % (1e3 * latency, (diag or {}).get("last stop reason")))
        hold = wait_for_sample(w, "feedback", t_hold, lambda s: s[1] == HOLDING,
                               HOLD_TIMEOUT_S + 2.0)
        require(hold, "the avatar arm did not hold after the reflex stop")
        require(set(s[1] for s in w.since("feedback", t_hold, hold[0])) <= {STOPPED, HOLDING},
                "the avatar arm moved on from the reflex stop without commands")
    else:
        require(state == HOLDING, "the avatar arm went from following to %s after the kill"
                % STATE_NAMES.get(state, state))
        case.note("avatar arm holding %.1f ms after the stamp of the last command it applied "
                  "(seq %d; timeout %.0f ms, limit %.0f ms)"
                  % (1e3 * latency, last_seq, 1e3 * COMMAND_TIMEOUT_S,
                     1e3 * (COMMAND_TIMEOUT_S + HOLD_LATENCY_MARGIN_S)))
        require(latency <= COMMAND_TIMEOUT_S + HOLD_LATENCY_MARGIN_S,
                "the avatar arm held %.1f ms after the last command" % (1e3 * latency))
    time.sleep(HOLD_WATCH_S)
    stations.stop("operator")
    case.note("operator station ended (%.1f s after the kill)" % (w.rospy.get_time() - t_kill))
    t_restart = w.rospy.get_time()
    stations.start("operator")
    # The first command of the new operator station ends the hold.
    # The hold lasts until the avatar arm applies the restarted station's first command (its
    # feedback names a command stamped after the restart).
    first = wait_for_sample(w, "feedback", t_restart, lambda s: s[2] >= t_restart,
                            RESTART_TIMEOUT_S)
    require(first, "the avatar arm applied no command of the restarted operator station within "
            "%.0f s:\n%s" % (RESTART_TIMEOUT_S, stations.log("operator")))
    stations.raise_priority("operator")
    first = (first[0] - 1e-6,) + first[1:]  # the window ends just before that tick
    states = w.since("arm_states", t_hold, first[0])
    require(len(states) > 1000 * HOLD_WATCH_S * 0.5, "too few avatar arm states while holding")
    p0 = chain.position(states[0][1])
    motion = max(float(np.linalg.norm(chain.position(q) - p0)) for _, q in states[::5])
    held = set(s[1] for s in w.since("feedback", t_hold, first[0]))
    case.note("avatar hand moved at most %.3f mm over the %.1f s from holding to the restarted "
              "operator's first command (limit %.0f mm); states then: %s"
              % (1e3 * motion, first[0] - t_hold, 1e3 * MAX_HOLD_MOTION_M,
                 sorted(STATE_NAMES[s] for s in held)))
    if STOPPED in held:
        t_stop = next(s[0] for s in w.since("feedback", t_hold, first[0]) if s[1] == STOPPED)
        diag = wait_for(lambda: w.diagnostics_of("avatar %s arm" % SIDE, t_stop), 2.5, 0.1)
        case.note("a reflex stopped the holding arm (last stop reason: %s): the robot's own stop, "
                  "braked, then recovered into holding" % (diag or {}).get("last stop reason"))
    require(held <= {HOLDING, STOPPED}, "the avatar arm left holding without commands: %s"
            % sorted(STATE_NAMES[s] for s in held))
    require(motion < MAX_HOLD_MOTION_M, "the avatar hand moved %.3f mm while holding"
            % (1e3 * motion))
    t_following = fade_in_after(w, t_restart, case, "operator")
    after = w.diagnostics_of("avatar %s arm" % SIDE, t_following)
    if before is not None and after is not None:
        timeouts = int(after["command timeouts"]) - int(before["command timeouts"])
        case.note("avatar diagnostics: command timeouts +%d" % timeouts)
        require(timeouts >= 1, "the command timeout is not counted in the diagnostics")
    check_follows(w, chain, t_following, case)
    # The restarted station tares, the avatar fades in (3 s) and the operator's force feedback
    # fades back in; a reflex stop of the robots on the way (1 s, then the fade again) is allowed.
    require(wait_for(lambda: teleoperating(w), RESUME_TIMEOUT_S), "teleoperation did not resume")


def case_avatar_killed(w, chain, stations, case):
    stations.ensure_running("avatar")
    stations.ensure_running("operator")
    before = w.diagnostics_of("operator %s arm" % SIDE, w.rospy.get_time() - 1.0) or \
        w.diagnostics_of("operator %s arm" % SIDE, 0.0)
    require(steady_teleoperation(w, RESTART_TIMEOUT_S, stations.scenario_args != []),
            "no steady teleoperation (and hand motion) to begin with")
    pid = stations.manager_pid("avatar")
    t_kill = w.rospy.get_time()
    os.kill(pid, signal.SIGKILL)
    case.note("SIGKILL to /avatar/manager (pid %d)" % pid)
    check_mid_task(w, t_kill, case, stations.scenario_args != [])
    faded = wait_for_sample(w, "telemetry", t_kill,
                            lambda s: w.field(s, "feedback_fade") <= 0.0,
                            FEEDBACK_TIMEOUT_S + FEEDBACK_FADE_TIME_S + 2.0)
    require(faded, "the operator's force feedback did not fade out")
    time.sleep(HOLD_WATCH_S)
    t_watch = w.rospy.get_time()
    samples = w.since("telemetry", t_kill, t_watch)
    falling = next(s for s in samples if w.field(s, "feedback_fade") < 1.0)
    age_falling = w.field(falling, "feedback_age_s")
    age_zero = w.field(faded, "feedback_age_s")
    case.note("operator force-feedback share below 1 at feedback age %.1f ms (timeout %.0f ms + "
              "one telemetry period), 0 at age %.1f ms (timeout + fade %.0f ms, loop at 1 kHz)"
              % (1e3 * age_falling, 1e3 * FEEDBACK_TIMEOUT_S, 1e3 * age_zero,
                 1e3 * (FEEDBACK_TIMEOUT_S + FEEDBACK_FADE_TIME_S)))
    # The telemetry comes every 10 ticks and the fade counts ticks: a loop slowed to
    # MIN_LOOP_RATE_SHARE of 1 kHz stretches both in stamp time.
    stretch = 1.0 / MIN_LOOP_RATE_SHARE
    require(FEEDBACK_TIMEOUT_S <= age_falling <= FEEDBACK_TIMEOUT_S + stretch * TELEMETRY_PERIOD_S,
            "the fade-out began at feedback age %.1f ms" % (1e3 * age_falling))
    require(age_zero <= FEEDBACK_TIMEOUT_S + stretch * (FEEDBACK_FADE_TIME_S + TELEMETRY_PERIOD_S),
            "the force feedback reached 0 at feedback age %.1f ms" % (1e3 * age_zero))
    # Limit avoidance: the operator controller keeps running on its own and the predicted avatar.
    after_zero = [s for s in samples if s[0] >= faded[0]]
    rate = (len(after_zero) - 1) / max(1e-3, after_zero[-1][0] - after_zero[0][0])
    alphas = [(w.field(s, "alpha_min"), w.field(s, "alpha_avatar_min")) for s in samples]
    statuses = collections.Counter(int(w.field(s, "prediction_status")) for s in samples)
    shares = [w.field(s, "feedback_fade") for s in after_zero]
    case.note("without the avatar: telemetry %.0f Hz, force-feedback share max %.3f, alpha min "
              "%.3f (operator) / %.3f (predicted avatar), prediction status counts %s"
              % (rate, max(shares), min(a for a, _ in alphas), min(b for _, b in alphas),
                 dict(statuses)))
    require(rate >= MIN_TELEMETRY_RATE_HZ, "the operator arm's loop slowed to %.0f Hz" % rate)
    require(max(shares) == 0.0, "force feedback came back without the avatar")
    require(all(0.0 <= a <= 1.0 and 0.0 <= b <= 1.0 for a, b in alphas),
            "a limit-avoidance scalar left [0, 1] (or is not finite)")
    require(statuses[PREDICTION_NON_FINITE] == 0,
            "the avatar prediction failed (its limit avoidance torque off) %d times"
            % statuses[PREDICTION_NON_FINITE])
    diag = w.diagnostics_of("operator %s arm" % SIDE, t_kill + 1.0)
    require(diag is not None, "no operator arm diagnostics after the kill")
    case.note("operator diagnostics: feedback fresh %s, feedback timeouts %s -> %s"
              % (diag["feedback fresh"], before and before["feedback timeouts"],
                 diag["feedback timeouts"]))
    require(diag["feedback fresh"] == "False", "the operator arm still reports fresh feedback")
    if before is not None:
        require(int(diag["feedback timeouts"]) > int(before["feedback timeouts"]),
                "the feedback timeout is not counted")
    stations.stop("avatar")
    t_restart = w.rospy.get_time()
    stations.start("avatar")
    first_feedback = wait_for_sample(w, "feedback", t_restart, lambda s: True,
                                     RESTART_TIMEOUT_S)
    require(first_feedback, "the restarted avatar station sent no feedback within %.0f s:\n%s"
            % (RESTART_TIMEOUT_S, stations.log("avatar")))
    t_first_feedback = first_feedback[4]
    stations.raise_priority("avatar")
    t_following = fade_in_after(w, t_restart, case, "avatar")
    back = wait_for_sample(w, "telemetry", t_restart,
                           lambda s: w.field(s, "feedback_fade") >= 1.0, 10.0)
    if not back:
        last = w.last("telemetry")
        diag = w.diagnostics_of("operator %s arm" % SIDE, w.rospy.get_time() - 1.5)
        raise Failed("the operator's force feedback did not fade in again after the avatar's "
                     "restart: share %.3f, feedback age %.3f s; diagnostics: %s"
                     % (w.field(last, "feedback_fade"), w.field(last, "feedback_age_s"), diag))
    diag = wait_for(lambda: w.diagnostics_of("operator %s arm" % SIDE, back[0]), 2.5, 0.1)
    case.note("operator force feedback back at the full share %.2f s after the avatar station's "
              "restart, %.3f s after the restarted avatar's first feedback (limit: the fade %.1f s "
              "+ %.1f s); operator diagnostics then: feedback rejected %s, last verdict %s"
              % (back[0] - t_restart, back[0] - t_first_feedback, FEEDBACK_FADE_TIME_S,
                 FEEDBACK_RETURN_MARGIN_S, (diag or {}).get("feedback rejected"),
                 (diag or {}).get("last feedback verdict")))
    require(back[0] - t_first_feedback <= FEEDBACK_FADE_TIME_S + FEEDBACK_RETURN_MARGIN_S,
            "the operator arm took %.3f s to take the restarted avatar's feedback"
            % (back[0] - t_first_feedback))
    check_follows(w, chain, t_following, case)


def dump(w, path):
    """The samples of this run, for a look after a failure: feedback state changes, gaps in the
    command stream, the telemetry's force-feedback share and feedback age."""
    with open(path, "w") as f:
        last = None
        for stamp, state, command_stamp, seq, _ in list(w.feedback):
            if state != last:
                f.write("%.4f feedback state %s (last command %.4f seq %d)\n"
                        % (stamp, STATE_NAMES.get(state, state), command_stamp, seq))
                last = state
        previous = None
        for stamp, seq, _ in list(w.commands):
            if previous is not None and (stamp - previous[0] > 0.02 or seq != previous[1] + 1):
                f.write("%.4f command seq %d after %.4f seq %d\n"
                        % (stamp, seq, previous[0], previous[1]))
            previous = (stamp, seq)
        for t, name, values in list(w.diagnostics):
            if name.endswith("%s arm" % SIDE) or name.endswith("plant"):
                f.write("%.4f diagnostics %s: %s\n" % (t, name, values))
        if w.labels:
            for t, data in list(w.telemetry)[::5]:
                f.write("%.4f telemetry fade %.3f age %.4f alpha %.3f %.3f prediction %d\n"
                        % (t, data[w.labels.index("feedback_fade")],
                           data[w.labels.index("feedback_age_s")],
                           data[w.labels.index("alpha_min")],
                           data[w.labels.index("alpha_avatar_min")],
                           int(data[w.labels.index("prediction_status")])))


def real_time_kept(w, t0, t1):
    """(kept, text): whether both plants kept their 1 kHz loops between t0 and t1 (receipt
    times), from their diagnostics: every loop rate they reported at least MIN_PLANT_RATE_HZ (a
    plant's first report after its start, rate 0, aside)."""
    with w.lock:
        reports = [(name, values) for t, name, values in w.diagnostics
                   if t0 <= t <= t1 and name.endswith("plant: plant")]
    rates = collections.defaultdict(list)
    lateness = collections.defaultdict(list)
    for name, values in reports:
        try:
            rate = float(values.get("loop rate [Hz]", "nan"))
            late_us = float(values.get("loop wake-up lateness p99 [us]", "nan"))
        except ValueError:
            continue
        if rate > 0.0:
            rates[name.split(":")[0]].append(rate)
            if math.isfinite(late_us):
                lateness[name.split(":")[0]].append(late_us)
    lowest = dict((name, min(r)) for name, r in rates.items())
    latest = dict((name, max(r)) for name, r in lateness.items())
    text = ", ".join("%s %.0f Hz" % (name, rate) for name, rate in sorted(lowest.items()))
    late_text = ", ".join("%s %.0f us" % (name, us) for name, us in sorted(latest.items()))
    kept = (bool(lowest) and min(lowest.values()) >= MIN_PLANT_RATE_HZ and
            all(us <= MAX_PLANT_LATENESS_P99_US for us in latest.values()))
    return (kept, "lowest plant loop rates %s (needed: %.0f Hz), largest wake-up lateness p99 "
            "%s (allowed: %.0f us)" % (text or "none reported", MIN_PLANT_RATE_HZ,
                                       late_text or "none reported", MAX_PLANT_LATENESS_P99_US))


def run(build_dir, cases, args):
    work = tempfile.mkdtemp(prefix="avatar_telemanip_kill_manager_")
    procs = Processes(work)
    keep = args.keep
    rospy = None
    w = None
    try:
        case = Case("both_stations_teleoperate")
        cases.append(case)
        t0 = time.time()
        port = free_port()
        ros_home = os.path.join(work, "ros_home")
        os.makedirs(ros_home)
        env = devel_env(build_dir, port, ros_home)
        # This process becomes a node of the test's master.
        os.environ.update(env)
        for path in reversed(env.get("PYTHONPATH", "").split(":")):
            if path and path not in sys.path:
                sys.path.insert(0, path)
        import rospy as rospy_module
        rospy = rospy_module
        from avatar_telemanip.msg import ArmState, AvatarFeedback, HandPoseCommand
        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import Float64MultiArray
        msgs = argparse.Namespace(ArmState=ArmState, AvatarFeedback=AvatarFeedback,
                                  HandPoseCommand=HandPoseCommand,
                                  DiagnosticArray=DiagnosticArray,
                                  Float64MultiArray=Float64MultiArray)
        procs.start("roscore", ["roscore", "-p", str(port)], env)
        master = xmlrpc.client.ServerProxy(env["ROS_MASTER_URI"])
        if not wait_for(lambda: _master_up(master), 30.0, 0.1):
            case.failure = "the master did not start:\n" + procs.log("roscore")
            return
        scenario_args = ["scenario:=%s" % args.scenario] if args.scenario else []
        stations = Stations(procs, env, scenario_args)
        stations.start("avatar")
        stations.start("operator")
        rospy.init_node("kill_manager_test", disable_signals=True)
        w = Watcher(rospy, msgs)
        if not wait_for(lambda: rospy.has_param("/avatar/robot_description"), 30.0, 0.1):
            case.failure = "no /avatar/robot_description:\n" + stations.log("avatar")
            return
        chain = Chain(rospy.get_param("/avatar/robot_description"), "avatar/torso",
                      "avatar/%s/hand" % SIDE)
        t_start = w.rospy.get_time()
        if not wait_for(lambda: teleoperating(w), START_TIMEOUT_S):
            fb, tm = w.last("feedback"), w.last("telemetry")
            kept, rates = real_time_kept(w, t_start, w.rospy.get_time())
            if not kept:
                case.skipped = ("no teleoperation within %.0f s of the start, and the machine did "
                                "not keep real time: %s" % (START_TIMEOUT_S, rates))
                print("SKIPPED %s: %s" % (case.name, case.skipped), flush=True)
                return
            case.failure = ("no teleoperation within %.0f s of the start (avatar feedback %s, "
                            "operator telemetry %s)\n--- avatar:\n%s\n--- operator:\n%s"
                            % (START_TIMEOUT_S, fb, tm, stations.log("avatar"),
                               stations.log("operator")))
            return
        case.seconds = time.time() - t0
        case.note("teleoperation after %.1f s (master port %d%s; %s)"
                  % (case.seconds, port, ", scenario " + args.scenario if args.scenario else
                     ", the human at rest", stations.scheduling))
        for name, body in (("operator_manager_killed", case_operator_killed),
                           ("avatar_manager_killed", case_avatar_killed)):
            if args.case and not name.startswith(args.case):
                continue
            case = Case(name)
            cases.append(case)
            t0 = time.time()
            t_case = w.rospy.get_time()
            try:
                body(w, chain, stations, case)
            except Failed as e:
                case.failure = str(e)
                kept, rates = real_time_kept(w, t_case, w.rospy.get_time())
                if not kept:
                    case.skipped = ("the machine did not keep real time during the case (%s); "
                                    "what went wrong then: %s" % (rates, case.failure))
                    case.failure = None
                    print("SKIPPED %s: %s" % (name, case.skipped), flush=True)
            except Exception:
                case.failure = traceback.format_exc()
            case.seconds = time.time() - t0
            if case.failure:
                print("%s: FAILED: %s" % (name, case.failure), flush=True)
                case.output += "--- avatar launch:\n%s\n--- operator launch:\n%s\n" % (
                    stations.log("avatar"), stations.log("operator"))
    finally:
        if rospy is not None:
            if any(c.failure or c.skipped for c in cases) and w is not None:
                dump(w, os.path.join(work, "samples.txt"))
            rospy.signal_shutdown("done")
        procs.stop()
        if any(c.failure for c in cases):
            keep = True
        if keep:
            print("kept", work)
        else:
            shutil.rmtree(work, ignore_errors=True)


def _master_up(master):
    try:
        master.getSystemState("/kill_manager_test")
        return True
    except OSError:
        return False


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--junit", required=True)
    parser.add_argument("--build-dir")
    parser.add_argument("--case", choices=("operator", "avatar"))
    parser.add_argument("--scenario", default=SCENARIO,
                        help="the task (config/scenarios/NAME.yaml); empty: the human rests")
    parser.add_argument("--keep", action="store_true")
    args = parser.parse_args()
    build_dir = args.build_dir or find_build_dir(args.junit)
    cases = []
    try:
        run(build_dir, cases, args)
    except Exception:
        case = Case("setup")
        case.failure = traceback.format_exc()
        cases.append(case)
    write_junit(args.junit, "kill_manager", cases)
    failed = [c for c in cases if c.failure]
    for c in failed:
        print("FAILED %s: %s" % (c.name, c.failure.splitlines()[0]))
    return 1 if failed or not cases else 0


if __name__ == "__main__":
    sys.exit(main())
