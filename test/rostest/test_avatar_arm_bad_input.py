#!/usr/bin/env python3
"""The AvatarArm nodelet rejects a bad hand pose command, counts it, and the hand stays put.

This node plays the operator station against the simulated avatar station
(avatar_arm_station.launch: the plant and one AvatarArm nodelet). It streams valid commands at
the hand's current pose (tf: avatar/torso -> avatar/<side>/hand, from the plant's joint states)
until the arm's feedback reports following, then, for one second, sends the bad command of the
`case` parameter between the valid ones. Every bad command asks for a hand pose 3 cm away from
the current one (below the goal-jump threshold, so a command taken by mistake would move the hand
instead of starting a fade):
 - non_finite: a NaN in the position;
 - quaternion_not_unit: the orientation quaternion scaled by 1.5;
 - wrong_frame: header.frame_id "world" instead of "torso";
 - stale_stamp: stamped 0.5 s before the last valid command;
 - future_stamp: stamped 1 s ahead (the tolerance is 0.02 s, after the command's receipt);
 - second_publisher: another node (rostopic pub) commands the same topic at 100 Hz;
 - duplicate_sequence: once the arm has applied a valid command (its feedback names that
   sequence number), the same sequence number and stamp again (a replay), before the next valid
   command;
 - reordered_sequence: a command held back while the next one is sent; once the arm has applied
   that next one, the held-back command arrives (its sequence number and stamp are older).
The valid stream pauses around each duplicated or reordered command, so that the arm checks
that command against the one it just applied (within one tick, the newest command replaces an
unchecked one).
Asserted from <side>/feedback and /diagnostics: the arm kept following and applied valid commands
only (the feedback's last_command_seq never names a bad one; second_publisher: it holds and
applies none, reports the conflict and names the other publisher, and fades in again once that
one has gone),
the hand moved less than 2 mm, and the diagnostics counter of the rejection reason rose while no
other rejection counter did.
A flood (case flood) is not bad input: this node commands the arm FLOOD_HZ (10 kHz) valid
commands for FLOOD_S toward a pose 3 cm away. Asserted: the arm keeps following (no hold, no
fade), the hand reaches the flood's pose, the applied sequence numbers never go back, the
arm validates every command that reaches it (the avatar arm queues them and takes every queued
one at its tick, in order: at most 1 % refused by its full queue of 32 in the flood's bursts,
at least 90 % of those sent accepted, no rejection counted) and applies at most one per tick (distinct applied commands no more than its
ticks), the flood's last command is applied within APPLY_TIMEOUT_S (no backlog), and its
loop keeps the plant's rate (its ticks per second during the flood against the plant's, from
diagnostics in the same windows).
Last (bad input cases), valid commands at the bad commands' pose move the hand (more than 5 mm
in 1 s): the arm and the measurement were alive.
"""
import math
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from avatar_telemanip.msg import AvatarFeedback, HandPoseCommand
from diagnostic_msgs.msg import DiagnosticArray

PKG = "avatar_telemanip"
STREAM_HZ = 250.0          # valid operator commands [Hz]
BAD_PERIOD_S = 0.02        # one bad command every 20 ms during the bad phase
BAD_PHASE_S = 1.0          # [s]
BAD_OFFSET_M = 0.03        # [m] the pose a bad command asks for, from the current one
MAX_HAND_MOTION_M = 0.002  # [m]
TORSO = "torso"            # the commands' frame (HandPoseCommand.msg)
FLOOD_HZ = 10000.0         # [Hz] commands of the flood
FLOOD_S = 3.0              # [s]
FLOOD_BATCH_S = 0.0005     # [s] the flood sends what is due every 0.5 ms (catching up when late)
MAX_FLOOD_GOAL_ERROR_M = 0.003  # [m] the hand to the flood's pose at its end
MIN_LOOP_RATE_SHARE = 0.97  # of the plant's rate: controller ticks per second during the flood
APPLY_TIMEOUT_S = 0.05     # [s] a valid command is applied within this (command timeout 0.1 s)
STEADY_FOLLOWING_S = 0.5   # [s] the bad input starts after this long of uninterrupted following
START_ATTEMPTS = 3
# A case in which the arm left following while the plant's loop ran below this rate is skipped,
# not failed: the machine did not give the station real time (its cores shared with other work),
# which the case presupposes; the rates and the stop reason are reported.
MIN_PLANT_RATE_HZ = 950.0

DIAGNOSTICS_STATES = {
    "holding": AvatarFeedback.STATE_HOLDING,
    "fading in": AvatarFeedback.STATE_FADING_IN,
    "following": AvatarFeedback.STATE_FOLLOWING,
    "stopped": AvatarFeedback.STATE_STOPPED,
}

REJECTION_KEYS = {
    "non_finite": "rejected: non-finite value",
    "quaternion_not_unit": "rejected: quaternion far from unit length",
    "wrong_frame": "rejected: wrong frame",
    "stale_stamp": "rejected: stamp older than the last accepted",
    "future_stamp": "rejected: stamp in the future",
    "second_publisher": "rejected: more than one publisher",
    "duplicate_sequence": "rejected: duplicate sequence number",
    "reordered_sequence": "rejected: stamp older than the last accepted",
    "flood": None,
}
ALL_REJECTION_KEYS = sorted(set(k for k in REJECTION_KEYS.values() if k))


class ArmStation(object):
    """The operator's side of one avatar arm: command stream, feedback, hand pose, diagnostics."""

    def __init__(self, side, feedback=True, queue_size=50):
        """feedback=False: no 1 kHz feedback subscription (less load on this node); the state
        then comes from the diagnostics (1 Hz). queue_size=None: commands are written to the
        connection in publish() (none dropped in this node)."""
        self.side = side
        self.ns = "/avatar/%s/" % side
        self.lock = threading.Lock()
        self.seq = 0
        self.goal = None  # ((x, y, z), (x, y, z, w)) the valid stream commands
        self.motion = None  # or a function of time [s] giving that pose
        self.last_valid_stamp = rospy.Time(0)
        self.last_valid_wall = None  # when the stream last published [s, wall]
        self.max_stream_gap_s = 0.0  # largest gap between two stream commands since reset_gap()
        self.feedback = None
        self.feedback_count = 0
        self.states_seen = set()  # feedback states since the last clear_states()
        self.applied_seqs = set()  # feedback last_command_seq since the last clear_states()
        self.diagnostics = []  # (receipt time [s], {key: value}) of this arm's status
        self.plant_diagnostics = []  # (receipt time [s], {key: value}) of the plant's status
        self.streaming = False
        self.paused = False  # the stream thread skips its commands
        self.stream_lock = threading.Lock()  # held by the stream thread while it publishes
        self.applied_went_back = False  # feedback last_command_seq decreased
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.pub = rospy.Publisher(self.ns + "hand_pose_command", HandPoseCommand,
                                   queue_size=queue_size, tcp_nodelay=True)
        if feedback:
            rospy.Subscriber(self.ns + "feedback", AvatarFeedback, self.on_feedback,
                             queue_size=100, tcp_nodelay=True)
        self.use_feedback = feedback
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=20)
        self.diag_name = "avatar %s arm" % side

    # --- subscriptions ------------------------------------------------------------------------
    def on_feedback(self, msg):
        with self.lock:
            if self.feedback is not None and msg.last_command_seq < self.feedback.last_command_seq:
                self.applied_went_back = True
            self.feedback = msg
            self.feedback_count += 1
            self.states_seen.add(msg.state)
            self.applied_seqs.add(msg.last_command_seq)

    def on_diagnostics(self, msg):
        now = rospy.get_time()
        for status in msg.status:
            if status.name.endswith(self.diag_name):
                values = dict((kv.key, kv.value) for kv in status.values)
                with self.lock:
                    self.diagnostics.append((now, values))
            elif status.name.endswith(": plant"):
                values = dict((kv.key, kv.value) for kv in status.values)
                with self.lock:
                    self.plant_diagnostics.append((now, values))

    # --- queries ------------------------------------------------------------------------------
    def watch(self, reference, duration_s):
        """For duration_s: the largest distance of the hand from `reference` and the states seen
        (sampled every 20 ms)."""
        worst, states = 0.0, set()
        end = rospy.get_time() + duration_s
        while rospy.get_time() < end and not rospy.is_shutdown():
            worst = max(worst, distance(self.hand_pose(), reference))
            states.add(self.state())
            rospy.sleep(0.02)
        return worst, states

    def state(self):
        with self.lock:
            if self.use_feedback:
                return None if self.feedback is None else self.feedback.state
            if not self.diagnostics:
                return None
            return DIAGNOSTICS_STATES.get(self.diagnostics[-1][1].get("state"))

    def clear_states(self):
        with self.lock:
            self.states_seen = set()
            self.applied_seqs = set()
            self.applied_went_back = False

    def seen_states(self):
        with self.lock:
            return set(self.states_seen)

    def seen_applied_seqs(self):
        with self.lock:
            return set(self.applied_seqs)

    def hand_pose(self):
        """The hand's pose in the torso frame, ((x, y, z), (x, y, z, w)), or None."""
        try:
            t = self.tf_buffer.lookup_transform("avatar/torso", "avatar/%s/hand" % self.side,
                                                rospy.Time(0)).transform
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException,
                tf2_ros.ExtrapolationException):
            return None
        return ((t.translation.x, t.translation.y, t.translation.z),
                (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w))

    def diagnostics_after(self, t_s, timeout_s=3.0):
        """The first diagnostics of this arm received after t_s (waits for it)."""
        deadline = rospy.get_time() + timeout_s
        while not rospy.is_shutdown():
            with self.lock:
                for stamp, values in self.diagnostics:
                    if stamp > t_s:
                        return values
            if rospy.get_time() > deadline:
                return None
            rospy.sleep(0.02)

    def diagnostics_between(self, t0_s, t1_s):
        with self.lock:
            return [values for stamp, values in self.diagnostics if t0_s < stamp <= t1_s]

    def plant_diagnostics_between(self, t0_s, t1_s):
        with self.lock:
            return [values for stamp, values in self.plant_diagnostics if t0_s < stamp <= t1_s]

    # --- commands -----------------------------------------------------------------------------
    def make_command(self, position, orientation, stamp=None, frame_id=TORSO):
        """A command with the next sequence number (call with the lock held)."""
        self.seq += 1
        msg = HandPoseCommand()
        msg.header.stamp = rospy.Time.now() if stamp is None else stamp
        msg.header.frame_id = frame_id
        msg.seq = self.seq
        p = msg.pose_torso_hand.position
        p.x, p.y, p.z = position
        o = msg.pose_torso_hand.orientation
        o.x, o.y, o.z, o.w = orientation
        return msg

    def publish_valid(self):
        with self.lock:
            if self.goal is None:
                return
            goal = self.goal if self.motion is None else self.motion(rospy.get_time())
            msg = self.make_command(*goal)
            self.last_valid_stamp = msg.header.stamp
            self.pub.publish(msg)
            now = time.monotonic()
            if self.last_valid_wall is not None:
                self.max_stream_gap_s = max(self.max_stream_gap_s, now - self.last_valid_wall)
            self.last_valid_wall = now

    def reset_gap(self):
        """Starts a new window for max_stream_gap_s (this node's own stalls)."""
        with self.lock:
            self.max_stream_gap_s = 0.0

    def publish(self, build):
        """Publishes build(station) (called with the lock held, so the sequence stays ordered)."""
        with self.lock:
            self.pub.publish(build(self))

    def start_stream(self, goal):
        with self.lock:
            self.goal = goal
        self.streaming = True
        self.thread = threading.Thread(target=self.stream)
        self.thread.daemon = True
        self.thread.start()

    def stop_stream(self):
        self.streaming = False
        self.thread.join()

    def stream(self):
        rate = rospy.Rate(STREAM_HZ)
        try:
            while self.streaming and not rospy.is_shutdown():
                with self.stream_lock:
                    if not self.paused:
                        self.publish_valid()
                rate.sleep()
        except (rospy.ROSException, rospy.ROSInterruptException):
            pass  # shutting down

    def pause_stream(self):
        """The stream thread sends nothing until resume_stream() (none is in flight on return)."""
        with self.stream_lock:
            self.paused = True

    def resume_stream(self):
        self.paused = False

    def wait_applied(self, seq, timeout_s=APPLY_TIMEOUT_S):
        """Waits until the arm's feedback names seq as the last command applied."""
        deadline = rospy.get_time() + timeout_s
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if self.feedback is not None and self.feedback.last_command_seq == seq:
                    return True
            rospy.sleep(0.0005)
        return False

    def wait_ticks(self, ticks, timeout_s=APPLY_TIMEOUT_S):
        """Waits for `ticks` more feedback messages (controller ticks)."""
        with self.lock:
            target = self.feedback_count + ticks
        deadline = rospy.get_time() + timeout_s
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if self.feedback_count >= target:
                    return True
            rospy.sleep(0.0005)
        return False

    # --- the common start -----------------------------------------------------------------------
    def start_following(self, test, timeout_s=40.0):
        """Waits for the station, streams commands at the hand's pose until the arm has followed
        them for STEADY_FOLLOWING_S; returns the hand's pose then.

        A reflex stop before the bad input (the machine's load can starve the controller into
        the robot's communication reflex) is logged with its reason; the arm recovers by itself
        and the start is tried again, at most START_ATTEMPTS times."""
        deadline = rospy.get_time() + timeout_s
        pose = None
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            pose = self.hand_pose()
            if pose is not None and self.state() is not None:
                break
            rospy.sleep(0.05)
        test.assertIsNotNone(pose, "the hand's pose on tf")
        test.assertIsNotNone(self.state(), "the arm's feedback")
        rospy.sleep(0.3)  # the tf of the standing arm settles
        self.start_stream(self.hand_pose())
        for attempt in range(1, START_ATTEMPTS + 1):
            # The fade takes 3 s; a reflex stop waits 1 s before the recovery.
            deadline = rospy.get_time() + 8.0
            while self.state() != AvatarFeedback.STATE_FOLLOWING and rospy.get_time() < deadline:
                rospy.sleep(0.02)
            test.assertEqual(self.state(), AvatarFeedback.STATE_FOLLOWING,
                             "valid commands at the hand's pose: the arm follows after the fade")
            self.clear_states()
            t0 = rospy.get_time()
            rospy.sleep(STEADY_FOLLOWING_S)
            # Without the 1 kHz feedback the state comes from the 1 Hz diagnostics.
            steady = (self.seen_states() == {AvatarFeedback.STATE_FOLLOWING} if self.use_feedback
                      else self.state() == AvatarFeedback.STATE_FOLLOWING)
            if steady:
                return self.hand_pose()
            status = self.diagnostics_after(t0) or {}
            rospy.logwarn("attempt %d: the arm left following before the bad input (states %s, "
                          "last stop reason %s, plant loop %s Hz); starting again", attempt,
                          sorted(self.seen_states()), status.get("last stop reason"),
                          self.plant_rates_between(t0 - 1.0))
            deadline = rospy.get_time() + 8.0
            while self.state() == AvatarFeedback.STATE_STOPPED and rospy.get_time() < deadline:
                rospy.sleep(0.02)
            pose = self.hand_pose()
            with self.lock:  # the stream goes on at the hand's pose after the recovery
                self.goal = pose
        test.fail("the arm did not follow for %.1f s in %d attempts"
                  % (STEADY_FOLLOWING_S, START_ATTEMPTS))

    def plant_rates_between(self, t0_s, t1_s=float("inf")):
        """The plant's loop rates [Hz] in its diagnostics received in (t0_s, t1_s]."""
        return [float(d["loop rate [Hz]"]) for d in self.plant_diagnostics_between(t0_s, t1_s)]

    def real_time_kept(self, t0_s, t1_s):
        """(kept, rates): whether every plant diagnostics window received in [t0_s, t1_s + 1.5 s]
        shows the plant's loop at MIN_PLANT_RATE_HZ or more (the machine gave the station real
        time; the windows are 1 s, reported up to 1 s late)."""
        deadline = rospy.get_time() + 3.0
        while not self.plant_diagnostics_between(t1_s + 1.0, float("inf")) and \
                rospy.get_time() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.05)
        rates = self.plant_rates_between(t0_s, t1_s + 1.5)
        return all(r >= MIN_PLANT_RATE_HZ for r in rates), rates


def distance(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a[0], b[0])))


def offset(pose, dx_m):
    (x, y, z), q = pose
    return ((x + dx_m, y, z), q)


class AvatarArmBadInput(unittest.TestCase):
    def setUp(self):
        self.case = rospy.get_param("~case")
        self.assertIn(self.case, REJECTION_KEYS)
        self.station = ArmStation(rospy.get_param("~side", "right"),
                                  queue_size=None if self.case == "flood" else 50)
        self.other = None
        self.bad_seqs = set()

    def tearDown(self):
        if self.station.streaming:
            self.station.stop_stream()
        if self.other is not None and self.other.poll() is None:
            os.killpg(self.other.pid, signal.SIGINT)
            self.other.wait()

    def bad_command(self, station):
        msg = self.make_bad_command(station)
        self.bad_seqs.add(msg.seq)
        return msg

    def make_bad_command(self, station):
        position, orientation = offset(station.goal, BAD_OFFSET_M)
        if self.case == "non_finite":
            position = (float("nan"), position[1], position[2])
            return station.make_command(position, orientation)
        if self.case == "quaternion_not_unit":
            return station.make_command(position, tuple(1.5 * c for c in orientation))
        if self.case == "wrong_frame":
            return station.make_command(position, orientation, frame_id="world")
        if self.case == "stale_stamp":
            return station.make_command(position, orientation,
                                        stamp=station.last_valid_stamp - rospy.Duration(0.5))
        if self.case == "future_stamp":
            return station.make_command(position, orientation,
                                        stamp=rospy.Time.now() + rospy.Duration(1.0))
        self.fail("no single bad command for case %r" % self.case)

    def send_out_of_sequence(self):
        """One duplicated or reordered command (see the module's comment); True when it was sent
        right after the arm applied the valid command it repeats or follows."""
        s = self.station
        s.pause_stream()
        try:
            with s.lock:
                position, orientation = offset(s.goal, BAD_OFFSET_M)
                if self.case == "reordered_sequence":
                    held = s.make_command(position, orientation)  # sequence n, the older stamp
                    valid = s.make_command(*s.goal)  # sequence n + 1
                    valid.header.stamp = held.header.stamp + rospy.Duration(0.0001)
                else:
                    valid = s.make_command(*s.goal)
                s.last_valid_stamp = valid.header.stamp
                s.pub.publish(valid)
            applied = s.wait_applied(valid.seq)
            if self.case == "reordered_sequence":
                bad = held
                self.bad_seqs.add(bad.seq)
            else:
                bad = HandPoseCommand()
                bad.header.stamp = valid.header.stamp
                bad.header.frame_id = valid.header.frame_id
                bad.seq = valid.seq
                p, o = bad.pose_torso_hand.position, bad.pose_torso_hand.orientation
                p.x, p.y, p.z = position
                o.x, o.y, o.z, o.w = orientation
            s.pub.publish(bad)
            s.wait_ticks(3)  # the arm takes it before the next valid command
            return applied
        finally:
            s.resume_stream()

    def flood(self, goal, sent):
        """Publishes FLOOD_HZ * FLOOD_S valid commands at goal, each when due (FLOOD_HZ on
        average, catching up when late); sent = [count, duration [s], last sequence number]."""
        s = self.station
        total = int(FLOOD_HZ * FLOOD_S)
        with s.lock:
            msg = s.make_command(*goal)  # one message, serialized by each publish()
        start = rospy.get_time()
        while sent[0] < total and not rospy.is_shutdown():
            due = min(total, int((rospy.get_time() - start) * FLOOD_HZ) + 1)
            while sent[0] < due:
                with s.lock:
                    s.seq += 1
                    msg.seq = s.seq
                    msg.header.stamp = rospy.Time.now()
                    s.last_valid_stamp = msg.header.stamp
                    s.pub.publish(msg)
                sent[0] += 1
            time.sleep(FLOOD_BATCH_S)
        sent[1] = rospy.get_time() - start
        sent[2] = msg.seq

    def check_flood(self):
        s = self.station
        reference = s.start_following(self)
        goal = offset(reference, BAD_OFFSET_M)
        before = s.diagnostics_after(rospy.get_time())
        self.assertIsNotNone(before)
        s.stop_stream()
        s.clear_states()
        sent = [0, 0.0, 0]
        t0 = rospy.get_time()
        flood = threading.Thread(target=self.flood, args=(goal, sent))
        flood.start()
        flood.join()
        t1 = rospy.get_time()
        last_applied = s.wait_applied(sent[2])
        end_pose = s.hand_pose()
        states = s.seen_states()
        applied = s.seen_applied_seqs()
        s.start_stream(goal)  # the operator goes on at the flood's pose
        after = s.diagnostics_after(t1)
        self.assertIsNotNone(after)
        diagnostics = s.diagnostics_between(t0 + 1.0, t1)
        rate_hz = sent[0] / sent[1]
        error = distance(end_pose, goal)
        accepted = int(after["commands accepted"]) - int(before["commands accepted"])
        ticks = int(after["ticks"]) - int(before["ticks"])
        loop_rates = [float(d["loop rate [Hz]"]) for d in diagnostics]
        # The arm ticks once per robot state: its rate is the plant's unless the flood starves it
        # (the plant's own rate, in the same windows, is the reference: it follows the load).
        plant_rates = [float(d["loop rate [Hz]"])
                       for d in s.plant_diagnostics_between(t0 + 1.0, t1)]
        rospy.loginfo("flood: %d commands in %.3f s (%.0f Hz); arm states %s; %d distinct "
                      "commands applied; %d accepted in %d ticks; loop rate during the flood %s Hz;"
                      " hand %.2f mm from the flood's pose", sent[0], sent[1], rate_hz,
                      sorted(states), len(applied), accepted, ticks,
                      ["%.0f" % r for r in loop_rates], 1e3 * error)
        self.assertGreaterEqual(rate_hz, FLOOD_HZ * 0.99, "the flood reaches 10 kHz")
        self.assertEqual(states, {AvatarFeedback.STATE_FOLLOWING},
                         "the arm keeps following through the flood")
        self.assertFalse(s.applied_went_back, "the applied sequence numbers never go back")
        self.assertLess(error, MAX_FLOOD_GOAL_ERROR_M, "the hand reaches the flood's pose")
        lost_key = "commands lost (queue full: robot ticks stalled)"
        lost = int(after[lost_key]) - int(before[lost_key])
        rospy.loginfo("flood: %d lost to the arm's full command queue", lost)
        # The flood comes in bursts (this node sends a batch every FLOOD_BATCH_S): the arm's
        # queue of 32 per tick refuses a few of the largest and counts them.
        self.assertLessEqual(lost, 0.01 * sent[0], "at most 1 % refused by the full queue")
        self.assertGreaterEqual(accepted, 0.9 * sent[0], "the flood's commands are taken")
        self.assertTrue(last_applied, "the flood's last command is applied within %.0f ms (no "
                        "backlog)" % (1e3 * APPLY_TIMEOUT_S))
        self.assertGreater(len(applied), 0.1 * 1000.0 * FLOOD_S,
                           "the arm applies the flood's commands as they come")
        self.assertLessEqual(len(applied), ticks)
        for key in ALL_REJECTION_KEYS:
            self.assertEqual(after[key], before[key], "no %s" % key)
        self.assertTrue(loop_rates, "diagnostics during the flood")
        self.assertTrue(plant_rates, "plant diagnostics during the flood")
        arm_rate = sum(loop_rates) / len(loop_rates)
        plant_rate = sum(plant_rates) / len(plant_rates)
        rospy.loginfo("flood: arm loop %.1f Hz, plant %.1f Hz (ratio %.3f)", arm_rate, plant_rate,
                      arm_rate / plant_rate)
        self.assertGreaterEqual(arm_rate, MIN_LOOP_RATE_SHARE * plant_rate,
                                "the arm's loop keeps the plant's rate through the flood")

    def start_second_publisher(self, pose):
        (x, y, z), (qx, qy, qz, qw) = offset(pose, BAD_OFFSET_M)
        message = ("{header: {stamp: now, frame_id: %s}, seq: 1, pose_torso_hand: "
                   "{position: {x: %r, y: %r, z: %r}, orientation: {x: %r, y: %r, z: %r, w: %r}}}"
                   % (TORSO, x, y, z, qx, qy, qz, qw))
        self.other = subprocess.Popen(
            ["rostopic", "pub", "-s", "-r", "100", self.station.ns + "hand_pose_command",
             "avatar_telemanip/HandPoseCommand", message, "__name:=second_operator"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=os.setsid)

    def watch_hand(self, reference, duration_s, step):
        """Calls step() every BAD_PERIOD_S for duration_s; returns the hand's largest distance
        from reference [m] and the number of steps."""
        worst = 0.0
        steps = 0
        end = rospy.get_time() + duration_s
        while rospy.get_time() < end and not rospy.is_shutdown():
            if step is not None:
                step()
                steps += 1
            pose = self.station.hand_pose()
            self.assertIsNotNone(pose)
            worst = max(worst, distance(pose, reference))
            rospy.sleep(BAD_PERIOD_S)
        return worst, steps

    def test_bad_command_is_rejected_counted_and_the_hand_stays(self):
        if self.case == "flood":
            self.check_flood()
            return
        s = self.station
        reference = s.start_following(self)
        before = s.diagnostics_after(rospy.get_time())
        self.assertIsNotNone(before, "diagnostics of the %s arm on /diagnostics" % s.side)
        self.assertEqual(before["state"], "following")
        key = REJECTION_KEYS[self.case]
        s.clear_states()
        start = rospy.get_time()
        if self.case == "second_publisher":
            self.start_second_publisher(reference)
            # The other operator's node takes a moment to start and connect.
            deadline = start + 10.0
            while s.state() != AvatarFeedback.STATE_HOLDING and rospy.get_time() < deadline:
                worst, _ = self.watch_hand(reference, 0.1, None)
                self.assertLess(worst, MAX_HAND_MOTION_M)
            self.assertEqual(s.state(), AvatarFeedback.STATE_HOLDING,
                             "a second publisher on hand_pose_command: the arm holds")
            s.clear_states()
            worst, _ = self.watch_hand(reference, BAD_PHASE_S, None)
            during = s.seen_states()
            self.assertEqual(during, {AvatarFeedback.STATE_HOLDING},
                             "the arm holds while two publishers command it")
            self.assertEqual(len(s.seen_applied_seqs()), 1,
                             "no command is applied while holding (feedback last_command_seq)")
            conflict = s.diagnostics_after(rospy.get_time())
            self.assertIsNotNone(conflict)
            self.assertEqual(conflict["publisher conflict"], "True")
            self.assertEqual(conflict["state"], "holding")
            self.assertEqual(conflict["active publisher"], rospy.get_name())
            self.assertIn("other publisher", conflict, "the conflict names the other publisher")
            self.assertEqual(conflict["other publisher"], "/second_operator")
            # The other operator leaves: after the validator's silence time the arm fades in again.
            os.killpg(self.other.pid, signal.SIGINT)
            self.other.wait()
            deadline = rospy.get_time() + 6.0
            while s.state() == AvatarFeedback.STATE_HOLDING and rospy.get_time() < deadline:
                rospy.sleep(0.02)
            self.assertIn(s.state(), (AvatarFeedback.STATE_FADING_IN,
                                      AvatarFeedback.STATE_FOLLOWING),
                          "the only publisher left: the arm fades in again")
            end = rospy.get_time()
            worst_after, _ = self.watch_hand(reference, 0.3, None)
            after = s.diagnostics_after(end)
            sent = None
        else:
            if self.case in ("duplicate_sequence", "reordered_sequence"):
                in_time = []
                worst, sent = self.watch_hand(
                    reference, BAD_PHASE_S, lambda: in_time.append(self.send_out_of_sequence()))
                self.assertGreater(sum(in_time), 0.9 * len(in_time),
                                   "the valid command before the %s one is applied in time"
                                   % self.case)
            else:
                worst, sent = self.watch_hand(
                    reference, BAD_PHASE_S, lambda: s.publish(self.bad_command))
            end = rospy.get_time()
            worst_after, _ = self.watch_hand(reference, 0.3, None)
            during = s.seen_states()
            if during != {AvatarFeedback.STATE_FOLLOWING}:
                kept, rates = s.real_time_kept(start, end)
                status = s.diagnostics_after(end) or {}
                if not kept:
                    self.fail("the machine did not keep real time during the bad input "
                              "(plant loop %s Hz); the arm's states %s, last stop reason %s"
                              % (rates, sorted(during), status.get("last stop reason")))
                self.fail("the arm left following during the bad input (%s): states %s, last "
                          "stop reason %s, plant loop %s Hz" % (self.case, sorted(during),
                                                                status.get("last stop reason"),
                                                                rates))
            applied = s.seen_applied_seqs()
            self.assertFalse(applied & self.bad_seqs, "no bad command is applied (feedback "
                             "last_command_seq)")
            self.assertGreater(len(applied), 100, "the valid commands are applied meanwhile")
            after = s.diagnostics_after(end)
        self.assertIsNotNone(after)
        worst = max(worst, worst_after)
        rospy.loginfo("%s: hand moved at most %.3f mm; %s: %s -> %s (bad commands sent: %s)",
                      self.case, 1e3 * worst, key, before[key], after[key], sent)
        self.assertLess(worst, MAX_HAND_MOTION_M, "the hand stays (%s)" % self.case)
        rejected = int(after[key]) - int(before[key])
        self.assertGreater(rejected, 0, "the rejection is counted in diagnostics (%s)" % key)
        if sent is not None:
            # Commands arriving within one tick replace each other: most, not all, are checked.
            self.assertLessEqual(rejected, sent)
            self.assertGreaterEqual(rejected, sent // 2)
            self.assertEqual(after["state"], "following")
        for other in ALL_REJECTION_KEYS:
            if other != key:
                self.assertEqual(after[other], before[other], "no %s" % other)
        self.assertGreater(int(after["commands accepted"]), int(before["commands accepted"]),
                           "the valid commands are still taken")
        # The same pose as a valid command moves the hand: the arm was alive, the hand's pose
        # on tf was live, and the bad command would have moved it had it been taken.
        with s.lock:
            s.goal = offset(reference, BAD_OFFSET_M)
        rospy.sleep(1.0)
        moved = distance(s.hand_pose(), reference)
        rospy.loginfo("%s: a valid command 30 mm away moved the hand %.1f mm in 1 s", self.case,
                      1e3 * moved)
        self.assertGreater(moved, 0.005, "a valid command 3 cm away moves the hand")


if __name__ == "__main__":
    rospy.init_node("test_avatar_arm_bad_input")
    rostest.rosrun(PKG, "avatar_arm_bad_input", AvatarArmBadInput, sys.argv)
