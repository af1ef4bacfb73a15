#!/usr/bin/env python3
"""dynamic_reconfigure of the AvatarArm nodelet mid-run: applied smoothly, out-of-range refused.

This node plays the operator station against the simulated avatar station
(avatar_arm_station.launch). Once the arm follows valid commands at the hand's pose, with
dynamic_reconfigure's client on the nodelet's private namespace:
 1. translational_stiffness 2000 -> 1500 N/m: the server replies 1500; the applied stiffness
    (diagnostics) passes through intermediate values and is within 1 % of 1500 N/m 2.5 s later
    (time constant 0.5 s). The torque steps on <side>/arm_command are logged, not asserted: the
    goal stands still, so the hand sits at it and a retuning changes no torque (the smoothness
    of a retuning under load is test_avatar_arm_controller_safety's, on the model plant);
 2. 10000 N/m, above the cfg's 4000: the server clamps it to 4000 and replies so; the applied
    stiffness never exceeds 4000 and settles there;
 3. NaN, which passes the server's clamp: the nodelet refuses it (logged on /rosout, the applied
    stiffness stays 4000) and the server reports the tuning in force, not the NaN; a later change
    of another parameter (rotational_stiffness) is accepted.
The arm follows throughout.
"""
import sys
import threading
import unittest

import rospy
import rostest
from avatar_telemanip.msg import ArmCommand
from dynamic_reconfigure.client import Client
from rosgraph_msgs.msg import Log

from test_avatar_arm_bad_input import ArmStation

PKG = "avatar_telemanip"
SETTLE_S = 2.5            # 5 time constants of the tuning filter
END_FOLLOWING_TIMEOUT_S = 6.0  # a reflex stop: 1 s wait for recovery, 3 s fade-in, margin
KEY = "translational stiffness [N/m]"


class AvatarArmReconfigure(unittest.TestCase):
    def setUp(self):
        # The arm's state from the diagnostics: this node takes arm_command at 1 kHz already.
        self.station = ArmStation(rospy.get_param("~side", "right"), feedback=False)
        self.lock = threading.Lock()
        self.torques = []  # (tick, tau) of arm_command
        self.logs = []     # /rosout messages
        rospy.Subscriber(self.station.ns + "arm_command", ArmCommand, self.on_command,
                         queue_size=200, tcp_nodelay=True)
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=100)

    def tearDown(self):
        if self.station.streaming:
            self.station.stop_stream()

    def on_command(self, msg):
        with self.lock:
            self.torques.append((msg.tick, tuple(msg.tau), rospy.get_time()))

    def on_log(self, msg):
        with self.lock:
            self.logs.append(msg)

    def largest_torque_step(self):
        """Largest per-tick change of any joint torque [Nm] over consecutive ticks received so
        far, the number of tick pairs compared, and the largest torque change over the record."""
        with self.lock:
            torques = list(self.torques)
            self.torques = []
        worst, pairs = 0.0, 0
        for (tick_a, tau_a, _), (tick_b, tau_b, t_b) in zip(torques, torques[1:]):
            if tick_b == tick_a + 1:
                d = max(abs(b - a) for a, b in zip(tau_a, tau_b))
                worst = max(worst, d)
                pairs += 1
        span = max(max(t[1][j] for t in torques) - min(t[1][j] for t in torques)
                   for j in range(7)) if torques else 0.0
        return worst, pairs, span

    def applied_after(self, t_s):
        values = self.station.diagnostics_after(t_s)
        self.assertIsNotNone(values, "diagnostics of the arm")
        return float(values[KEY]), values

    def settle(self, changed_at, target):
        """Waits SETTLE_S; returns the applied stiffnesses the diagnostics reported meanwhile and
        the one after."""
        rospy.sleep(SETTLE_S)
        seen = [float(v[KEY]) for v in
                self.station.diagnostics_between(changed_at, rospy.get_time())]
        final, values = self.applied_after(rospy.get_time())
        self.assertEqual(values["state"], "following",
                         "diagnostics: %s" % values)
        self.assertLess(abs(final - target), 0.01 * target,
                        "applied within %.1f s: %.1f N/m, target %.1f N/m" % (SETTLE_S, final,
                                                                              target))
        return seen, final

    def test_stiffness_change_is_smooth_and_out_of_range_refused(self):
        s = self.station
        reference = s.start_following(self)
        client = Client(rospy.resolve_name("/avatar/%s_arm" % s.side), timeout=10.0)
        start_config = client.get_configuration(timeout=5.0)
        self.assertEqual(start_config["translational_stiffness"], 2000.0)
        rospy.sleep(1.0)
        applied, start_values = self.applied_after(rospy.get_time())
        self.assertLess(abs(applied - 2000.0), 1.0, "the start value is applied")
        before_step, before_pairs, before_span = self.largest_torque_step()

        # 1. In range: applied smoothly.
        changed_at = rospy.get_time()
        reply = client.update_configuration({"translational_stiffness": 1500.0})
        self.assertEqual(reply["translational_stiffness"], 1500.0)
        seen, final = self.settle(changed_at, 1500.0)
        step, pairs, span = self.largest_torque_step()
        rospy.loginfo("2000 -> 1500 N/m: applied %s then %.1f N/m; largest torque step %.3f Nm "
                      "over %d ticks (before the change %.3f Nm over %d ticks); torque span "
                      "%.2f Nm (before %.2f Nm)", ["%.0f" % v for v in seen], final, step,
                      pairs, before_step, before_pairs, span, before_span)
        self.assertTrue(any(1515.0 < v < 2985.0 for v in seen),
                        "the stiffness moves toward the new value, not in a step: %s" % seen)
        self.assertGreater(pairs, 1000, "arm_command received")

        # 2. Above the cfg's range: clamped by the server to its maximum.
        changed_at = rospy.get_time()
        reply = client.update_configuration({"translational_stiffness": 10000.0})
        self.assertEqual(reply["translational_stiffness"], 4000.0,
                         "the server clamps 10000 N/m to the cfg's maximum")
        seen, final = self.settle(changed_at, 4000.0)
        self.assertTrue(all(v <= 4000.0 + 1e-9 for v in seen + [final]), seen)
        step, pairs, span = self.largest_torque_step()
        rospy.loginfo("10000 N/m asked: reply %.1f, applied %s then %.1f N/m; largest torque "
                      "step %.3f Nm over %d ticks", reply["translational_stiffness"],
                      ["%.0f" % v for v in seen], final, step, pairs)
        self.assertGreater(pairs, 1000)

        # 3. Not a number: passes the server's clamp, refused by the nodelet.
        changed_at = rospy.get_time()
        reply = client.update_configuration({"translational_stiffness": float("nan")})
        rospy.sleep(0.5)
        with self.lock:
            refusals = [m.msg for m in self.logs
                        if m.level >= Log.ERROR and "tuning refused" in m.msg]
        rospy.loginfo("NaN asked: reply %r; refusals logged: %s",
                      reply["translational_stiffness"], refusals)
        self.assertEqual(len(refusals), 1, "the nodelet logs the refusal")
        self.assertIn("translational_stiffness", refusals[0])
        self.assertEqual(reply["translational_stiffness"], 4000.0,
                         "the server reports the stiffness in force, not the refused NaN")
        seen, final = self.settle(changed_at, 4000.0)
        self.assertTrue(all(abs(v - 4000.0) < 0.01 * 4000.0 for v in seen + [final]), seen)
        reply = client.update_configuration({"rotational_stiffness": 120.0})
        self.assertEqual(reply["rotational_stiffness"], 120.0)
        rospy.sleep(0.5)
        with self.lock:
            refusals = [m.msg for m in self.logs
                        if m.level >= Log.ERROR and "tuning refused" in m.msg]
        self.assertEqual(len(refusals), 1, "a later valid change is taken: %s" % refusals)
        step, pairs, span = self.largest_torque_step()
        # Following at the end: a reflex stop of the robot on the way (real time on a shared
        # machine) is recovered after 1 s and faded in over 3 s, so wait that long for it.
        deadline = rospy.get_time() + END_FOLLOWING_TIMEOUT_S
        _, end_values = self.applied_after(rospy.get_time())
        while end_values["state"] != "following" and rospy.get_time() < deadline:
            rospy.sleep(0.2)
            _, end_values = self.applied_after(rospy.get_time())
        self.assertEqual(end_values["state"], "following")
        self.assertEqual(end_values["command timeouts"], start_values["command timeouts"],
                         "the arm follows throughout")


if __name__ == "__main__":
    rospy.init_node("test_avatar_arm_reconfigure")
    rostest.rosrun(PKG, "avatar_arm_reconfigure", AvatarArmReconfigure, sys.argv)
