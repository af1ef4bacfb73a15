#!/usr/bin/env python3
"""The AvatarHand nodelet rejects a bad glove message and the hand holds its last valid target.

This node plays the right SVH hand (it answers each hand command by reporting the fingers at
their targets, the index finger's motor pressing with 0.5 A, above the brake threshold) and the
operator's glove. Phase A sends a valid half-closed glove; phase B sends the bad message of the
`case` parameter (wrong_joint_count, nan or stale_stamp) of a closed glove, which would move
every finger if it were taken; phase C a valid closed glove, which does.
 - wrong_joint_count, nan: every target during phase B equals the last valid one, and the glove
   counts as connected (the index brake stays on);
 - stale_stamp: the link delivers only old samples, so after the 0.1 s timeout the hand holds
   where it is (the last valid target, since the fingers stood there) and releases the brakes.
"""
import sys
import threading
import unittest

import rospy
import rostest
from avatar_telemanip.msg import FingerBrakes, GloveState, HandCommand, HandState

PKG = "avatar_telemanip"
CHANNELS = 9
INDEX_DISTAL = 2  # HandMapping::svhChannelNames() order
RATE_HZ = 250.0


def glove(closure):
    values = [0.0] * 20
    for finger in range(5):
        values[4 * finger] = closure if finger == 0 else 0.35 * (1.0 - closure)
        for joint in (1, 2, 3):
            values[4 * finger + joint] = 1.4 * closure
    return values


class HandPlayer(object):
    """Plays the right SVH hand (a perfect servo whose index motor presses with 0.5 A) and the
    operator's glove, and records the nodelet's hand commands and finger brakes."""

    def init_player(self):
        self.lock = threading.Lock()
        self.targets = []  # (receipt time [s], targets)
        self.brakes = []   # (receipt time [s], brake list)
        self.position = [0.0] * CHANNELS
        ns = "/avatar/right/"
        self.glove_pub = rospy.Publisher(ns + "glove_state", GloveState, queue_size=10,
                                         tcp_nodelay=True)
        self.state_pub = rospy.Publisher(ns + "hand_state", HandState, queue_size=10,
                                         tcp_nodelay=True)
        rospy.Subscriber(ns + "hand_command", HandCommand, self.on_command, tcp_nodelay=True)
        rospy.Subscriber(ns + "finger_brakes", FingerBrakes, self.on_brakes, tcp_nodelay=True)

    def on_command(self, msg):
        with self.lock:
            self.targets.append((rospy.get_time(), list(msg.target_rad)))
            if len(msg.target_rad) == CHANNELS:
                self.position = list(msg.target_rad)  # a perfect servo

    def on_brakes(self, msg):
        with self.lock:
            self.brakes.append((rospy.get_time(), list(msg.brake)))

    def run_phase(self, duration_s, make_glove):
        """Plays the hand for duration_s; the glove sends make_glove() (None: silent)."""
        rate = rospy.Rate(RATE_HZ)
        end = rospy.get_time() + duration_s
        while rospy.get_time() < end and not rospy.is_shutdown():
            if make_glove is not None:
                self.glove_pub.publish(make_glove())
            state = HandState()
            state.header.stamp = rospy.Time.now()
            with self.lock:
                state.position_rad = list(self.position)
            state.current_a = [0.0] * CHANNELS
            state.current_a[INDEX_DISTAL] = 0.5
            self.state_pub.publish(state)
            rate.sleep()

    def valid(self, closure):
        def make():
            msg = GloveState()
            msg.header.stamp = rospy.Time.now()
            msg.joints_rad = glove(closure)
            return msg
        return make

    def wait_answering(self, closure):
        """Plays until the nodelet answers hand states (at most 20 s)."""
        deadline = rospy.get_time() + 20.0
        while rospy.get_time() < deadline:
            self.run_phase(0.1, self.valid(closure))
            with self.lock:
                if self.targets and self.brakes:
                    return


class AvatarHandBadInput(HandPlayer, unittest.TestCase):
    def setUp(self):
        self.case = rospy.get_param("~case")
        self.init_player()

    def bad_message(self):
        msg = GloveState()
        msg.header.stamp = rospy.Time.now()
        values = glove(1.0)
        if self.case == "wrong_joint_count":
            values = values[:19]
        elif self.case == "nan":
            values[5] = float("nan")
        elif self.case == "stale_stamp":
            msg.header.stamp = rospy.Time.now() - rospy.Duration(1.0)
        else:
            self.fail("unknown case %r" % self.case)
        msg.joints_rad = values
        return msg

    def test_bad_glove_message_is_rejected_and_the_hand_holds(self):
        self.wait_answering(0.5)
        self.run_phase(1.0, self.valid(0.5))
        with self.lock:
            held = self.targets[-1][1]
            self.assertEqual(len(held), CHANNELS)
            self.assertGreater(max(held), 0.3, "the half-closed glove moved the fingers")
            self.assertTrue(self.brakes[-1][1][1], "index brake on from its current")
        start = rospy.get_time()
        self.run_phase(1.0, self.bad_message)
        with self.lock:
            during = [t for (stamp, t) in self.targets if stamp >= start]
            brakes = [b for (stamp, b) in self.brakes if stamp >= start + 0.3]
        self.assertGreater(len(during), 100)
        worst = max(max(abs(a - b) for a, b in zip(t, held)) for t in during)
        self.assertLess(worst, 1e-9, "the hand holds its last valid target (%s)" % self.case)
        self.assertTrue(brakes)
        if self.case == "stale_stamp":
            self.assertFalse(any(any(b) for b in brakes), "communication lost: brakes released")
        else:
            self.assertTrue(all(b[1] for b in brakes), "glove connected: the index brake stays on")
        # A valid closed glove is taken: the node was alive and would have moved the hand.
        start = rospy.get_time()
        self.run_phase(0.5, self.valid(1.0))
        with self.lock:
            after = [t for (stamp, t) in self.targets if stamp >= start + 0.2]
        self.assertTrue(after)
        self.assertGreater(max(abs(a - b) for a, b in zip(after[-1], held)), 0.2)


if __name__ == "__main__":
    rospy.init_node("test_avatar_hand_bad_input")
    rostest.rosrun(PKG, "avatar_hand_bad_input", AvatarHandBadInput, sys.argv)
