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
import sys
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import impostor  # noqa: E402
from test_avatar_hand_bad_input import CHANNELS, HandPlayer, glove  # noqa: E402

PKG = "avatar_telemanip"
NS = "/avatar/right/"
REFUSED_KEY = "glove samples refused (not the source)"


class AvatarHandAuthority(HandPlayer, unittest.TestCase):
    def setUp(self):
        self.init_player()
        self.status = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=20)
        self.impostor = None

    def tearDown(self):
        impostor.stop(self.impostor)

    def on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.endswith("avatar right hand"):
                with self.lock:
                    self.status.append(dict((kv.key, kv.value) for kv in status.values))

    def since(self, series, start):
        with self.lock:
            return [v for (stamp, v) in series if stamp >= start]

    def test_an_impostor_glove_is_never_followed(self):
        self.wait_answering(0.5)
        self.run_phase(1.0, self.valid(0.5))
        with self.lock:
            held = self.targets[-1][1]
        self.assertEqual(len(held), CHANNELS)
        self.assertGreater(max(held), 0.3, "the operator's half-closed glove moved the fingers")

        self.impostor = impostor.start(NS + "glove_state", "avatar_telemanip/GloveState", 250,
                                       {"joints_rad": glove(1.0)})
        # Wait (playing on) until the hand has refused the impostor's samples.
        deadline = rospy.get_time() + 15.0
        refusing = []
        while rospy.get_time() < deadline and not refusing:
            self.run_phase(0.1, self.valid(0.5))
            with self.lock:
                refusing = [s for s in self.status if int(s.get(REFUSED_KEY, "0")) > 0]
        self.assertTrue(refusing, "the hand never refused the impostor")
        self.assertEqual(refusing[-1].get("glove samples: last refused publisher"), "/impostor")
        self.assertEqual(refusing[-1].get("glove samples source"), rospy.get_name())

        start = rospy.get_time()
        self.run_phase(1.0, self.valid(0.5))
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
