#!/usr/bin/env python3
"""An impostor's glove samples never move the avatar hand; silence hands nothing over.

Against avatar_hand_authority.test (the right AvatarHand nodelet, standalone). This node plays the
hand (as test_avatar_hand_bad_input.py) and the operator's glove, half closed. An impostor (a node
of its own, /impostor) then publishes a closed glove on the same topic at 250 Hz:
 - for 1 s while the operator streams: every hand target equals the one the operator's glove
   gave, the index brake stays on (the operator's glove is connected), and the hand's diagnostics
   count the refused samples and name /impostor;
 - for 1 s with the operator silent: the hand holds (the glove's timeout: brakes released) at the
   operator's last target, so the impostor is not handed the hand by the operator's silence;
 - after the hand's ~hand_over: the impostor is the source and its closed glove moves the fingers.
"""
import os
import signal
import subprocess
import sys
import threading
import unittest

import rospy
import rostest
from avatar_telemanip.msg import FingerBrakes, GloveState, HandCommand, HandState
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_avatar_hand_bad_input import CHANNELS, INDEX_DISTAL, RATE_HZ, glove  # noqa: E402

PKG = "avatar_telemanip"
NS = "/avatar/right/"
REFUSED_KEY = "glove samples refused (not the source)"
IMPOSTOR = """
import rospy
from avatar_telemanip.msg import GloveState
rospy.init_node("impostor")
pub = rospy.Publisher(%r, GloveState, queue_size=10, tcp_nodelay=True)
rate = rospy.Rate(250)
while not rospy.is_shutdown():
    m = GloveState()
    m.header.stamp = rospy.Time.now()
    m.joints_rad = %r
    pub.publish(m)
    try:
        rate.sleep()
    except rospy.ROSInterruptException:
        break
"""


class AvatarHandAuthority(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.targets, self.brakes, self.status = [], [], []
        self.position = [0.0] * CHANNELS
        self.glove_pub = rospy.Publisher(NS + "glove_state", GloveState, queue_size=10,
                                         tcp_nodelay=True)
        self.state_pub = rospy.Publisher(NS + "hand_state", HandState, queue_size=10,
                                         tcp_nodelay=True)
        rospy.Subscriber(NS + "hand_command", HandCommand, self.on_command, tcp_nodelay=True)
        rospy.Subscriber(NS + "finger_brakes", FingerBrakes, self.on_brakes, tcp_nodelay=True)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=20)
        self.impostor = None

    def tearDown(self):
        if self.impostor is not None and self.impostor.poll() is None:
            os.killpg(self.impostor.pid, signal.SIGINT)
            self.impostor.wait()

    def on_command(self, msg):
        with self.lock:
            self.targets.append((rospy.get_time(), list(msg.target_rad)))
            if len(msg.target_rad) == CHANNELS:
                self.position = list(msg.target_rad)  # a perfect servo

    def on_brakes(self, msg):
        with self.lock:
            self.brakes.append((rospy.get_time(), list(msg.brake)))

    def on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.endswith("avatar right hand"):
                with self.lock:
                    self.status.append(dict((kv.key, kv.value) for kv in status.values))

    def run_phase(self, duration_s, closure):
        """Plays the hand for `duration_s`; the operator's glove at `closure` (None: silent)."""
        rate = rospy.Rate(RATE_HZ)
        end = rospy.get_time() + duration_s
        while rospy.get_time() < end and not rospy.is_shutdown():
            if closure is not None:
                msg = GloveState()
                msg.header.stamp = rospy.Time.now()
                msg.joints_rad = glove(closure)
                self.glove_pub.publish(msg)
            state = HandState()
            state.header.stamp = rospy.Time.now()
            with self.lock:
                state.position_rad = list(self.position)
            state.current_a = [0.0] * CHANNELS
            state.current_a[INDEX_DISTAL] = 0.5
            self.state_pub.publish(state)
            rate.sleep()

    def since(self, series, start):
        with self.lock:
            return [v for (stamp, v) in series if stamp >= start]

    def test_an_impostor_glove_is_never_followed(self):
        deadline = rospy.get_time() + 20.0
        while rospy.get_time() < deadline:
            self.run_phase(0.1, 0.5)
            with self.lock:
                if self.targets and self.brakes:
                    break
        self.run_phase(1.0, 0.5)
        with self.lock:
            held = self.targets[-1][1]
        self.assertEqual(len(held), CHANNELS)
        self.assertGreater(max(held), 0.3, "the operator's half-closed glove moved the fingers")

        script = IMPOSTOR % (NS + "glove_state", glove(1.0))
        self.impostor = subprocess.Popen(
            [sys.executable, "-c", script, "__name:=impostor"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=os.setsid)
        # Wait (playing on) until the hand has refused the impostor's samples.
        deadline = rospy.get_time() + 15.0
        refusing = []
        while rospy.get_time() < deadline and not refusing:
            self.run_phase(0.1, 0.5)
            with self.lock:
                refusing = [s for s in self.status if int(s.get(REFUSED_KEY, "0")) > 0]
        self.assertTrue(refusing, "the hand never refused the impostor")
        self.assertEqual(refusing[-1].get("glove samples: last refused publisher"), "/impostor")
        self.assertEqual(refusing[-1].get("glove samples source"), rospy.get_name())

        start = rospy.get_time()
        self.run_phase(1.0, 0.5)
        streaming = self.since(self.targets, start)
        brakes_streaming = self.since(self.brakes, start)
        start = rospy.get_time()
        self.run_phase(1.0, None)  # the operator falls silent, the impostor goes on
        silent = self.since(self.targets, start)
        brakes_silent = self.since(self.brakes, start + 0.3)

        def worst(targets):
            return max(max(abs(a - b) for a, b in zip(t, held)) for t in targets)

        print("FIGURE: impostor glove: largest target change %.2g rad while the operator streamed "
              "(%d targets), %.2g rad with the operator silent 1 s (%d targets)"
              % (worst(streaming), len(streaming), worst(silent), len(silent)))
        self.assertGreater(len(streaming), 100)
        self.assertLess(worst(streaming), 1e-9, "the impostor's closed glove moved the hand")
        self.assertTrue(brakes_streaming)
        self.assertTrue(all(b[1] for b in brakes_streaming),
                        "the operator's glove is connected: the index brake stays on")
        self.assertGreater(len(silent), 100)
        self.assertLess(worst(silent), 1e-9, "silence handed the impostor the hand")
        self.assertTrue(brakes_silent)
        self.assertFalse(any(any(b) for b in brakes_silent),
                         "the operator is silent: glove lost, brakes released")

        # An explicit hand-over: the impostor is the source now and closes the hand.
        rospy.wait_for_service("/avatar/right_hand/hand_over", timeout=5.0)
        self.assertTrue(rospy.ServiceProxy("/avatar/right_hand/hand_over", Trigger)().success)
        start = rospy.get_time()
        self.run_phase(1.0, None)
        after = self.since(self.targets, start + 0.5)
        self.assertTrue(after)
        print("FIGURE: after ~hand_over the impostor's glove changes a target by %.2f rad"
              % worst(after))
        self.assertGreater(worst(after), 0.2, "after the hand-over the new source commands")


if __name__ == "__main__":
    rospy.init_node("test_avatar_hand_authority")
    rostest.rosrun(PKG, "avatar_hand_authority", AvatarHandAuthority, sys.argv)
