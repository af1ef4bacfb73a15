#!/usr/bin/env python3
"""An impostor's commands are never followed through the relay, silence hands nothing over.

Against relay_authority.test: this node is the operator, commanding the right avatar arm at the
hand's pose through the LinkRelay (/operator/link/right/hand_pose_command, 20 ms of delay).
Once the arm follows, an impostor (rostopic pub, node /impostor) publishes commands 3 cm away to
the relay's input at 100 Hz:
 - for 2 s while the operator streams: the arm keeps following (unless this node's own stream
   stalled beyond the arm's command timeout: then it may hold and fade in again, said in a NOTE),
   the hand moves less than 2 mm, the relay refuses the impostor (its diagnostics count and name
   it);
 - for 2 s with the operator silent: the arm holds (command timeout), the hand moves less than
   2 mm: the impostor is not handed the arm by the operator's silence;
 - after the relay's ~hand_over: the impostor is the source, and the arm (the AvatarArm sees one
   publisher, the relay) fades in toward its pose: the hand moves more than 5 mm.
"""
import os
import sys
import unittest

import rospy
import rostest
from avatar_telemanip.msg import AvatarFeedback, HandPoseCommand
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import impostor  # noqa: E402
from test_avatar_arm_bad_input import (ArmStation, BAD_OFFSET_M, MAX_HAND_MOTION_M,  # noqa: E402
                                       TORSO, offset)

PKG = "avatar_telemanip"
COMMAND_TIMEOUT_S = 0.1  # the AvatarArm's (config/nodelets/avatar.yaml)
RELAY_INPUT = "/operator/link/right/hand_pose_command"


class RelayAuthority(unittest.TestCase):
    def setUp(self):
        self.station = ArmStation("right")
        # Not to the arm directly (a second publisher on its topic would be a conflict there).
        self.station.pub.unregister()
        self.station.pub = rospy.Publisher(RELAY_INPUT, HandPoseCommand, queue_size=50,
                                           tcp_nodelay=True)
        self.relay = []  # the relay's status values
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=20)
        self.impostor = None

    def tearDown(self):
        impostor.stop(self.impostor)

    def on_diagnostics(self, msg):
        for status in msg.status:
            if "link to_avatar" in status.name:
                self.relay.append((rospy.get_time(), status.level,
                                   dict((kv.key, kv.value) for kv in status.values)))

    def test_an_impostor_is_never_followed_through_the_relay(self):
        s = self.station
        reference = s.start_following(self)
        (x, y, z), (qx, qy, qz, qw) = offset(reference, BAD_OFFSET_M)
        # A node of its own (its own caller id), numbering and stamping its commands as an
        # operator would.
        self.impostor = impostor.start(RELAY_INPUT, "avatar_telemanip/HandPoseCommand", 100, {
            "header": {"frame_id": TORSO},
            "pose_torso_hand": {"position": {"x": x, "y": y, "z": z},
                                "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}})
        # The impostor's node takes a moment to start and connect: wait for the relay to refuse.
        deadline = rospy.get_time() + 15.0
        while rospy.get_time() < deadline and not any(
                int(v.get("messages refused (not the source)", "0")) > 0 for _, _, v in self.relay):
            worst, _ = self.station.watch(reference, 0.1)
            self.assertLess(worst, MAX_HAND_MOTION_M)
        refusing = [v for _, _, v in self.relay
                    if int(v.get("messages refused (not the source)", "0")) > 0]
        self.assertTrue(refusing, "the relay never refused the impostor")
        self.assertEqual(refusing[-1].get("last refused publisher"), "/impostor")
        self.assertEqual(refusing[-1].get("source"), rospy.get_name())
        s.reset_gap()
        worst_streaming, states_streaming = self.station.watch(reference, 2.0)
        stream_gap_s = s.max_stream_gap_s
        # The arm's own account of the window (why it left following, if it did).
        counters = dict((k, v) for k, v in (s.diagnostics_after(rospy.get_time()) or {}).items()
                        if k in ("fades started", "goal jumps (fade started again)",
                                 "command timeouts", "commands accepted"))
        # The operator falls silent; the impostor goes on.
        s.pause_stream()
        worst_silent, states_silent = self.station.watch(reference, 2.0)
        print("FIGURE: impostor through the relay (20 ms): hand moved %.3f mm while the operator "
              "streamed (states %s), %.3f mm with the operator silent 2 s (states %s)"
              % (1e3 * worst_streaming, sorted(states_streaming), 1e3 * worst_silent,
                 sorted(states_silent)))
        self.assertLess(worst_streaming, MAX_HAND_MOTION_M)
        if stream_gap_s < COMMAND_TIMEOUT_S:
            self.assertEqual(states_streaming, {AvatarFeedback.STATE_FOLLOWING},
                             "this node's largest stream gap %.0f ms; the arm's counters %s"
                             % (1e3 * stream_gap_s, counters))
        else:
            # This node stalled beyond the arm's timeout (a loaded machine): the arm held and
            # faded in again toward the operator's pose, which the hand motion bounds above.
            print("NOTE: this node's own stream stalled %.0f ms (timeout %.0f ms): the arm held "
                  "and faded in again" % (1e3 * stream_gap_s, 1e3 * COMMAND_TIMEOUT_S))
            self.assertIn(AvatarFeedback.STATE_FOLLOWING, states_streaming)
            self.assertLessEqual(states_streaming, {AvatarFeedback.STATE_HOLDING,
                                                    AvatarFeedback.STATE_FADING_IN,
                                                    AvatarFeedback.STATE_FOLLOWING})
        self.assertLess(worst_silent, MAX_HAND_MOTION_M)
        self.assertEqual(s.state(), AvatarFeedback.STATE_HOLDING,
                         "the silent operator's arm holds; the impostor does not take it")
        # An explicit hand-over: the impostor is the relay's source now.
        rospy.wait_for_service("/avatar/link_to_avatar/hand_over", timeout=5.0)
        self.assertTrue(rospy.ServiceProxy("/avatar/link_to_avatar/hand_over", Trigger)().success)
        worst_after, _ = self.station.watch(reference, 2.0)
        print("FIGURE: after ~hand_over the impostor's commands move the hand %.1f mm in 2 s"
              % (1e3 * worst_after))
        self.assertGreater(worst_after, 0.005, "after the hand-over the new source commands")


if __name__ == "__main__":
    rospy.init_node("test_relay_authority")
    rostest.rosrun(PKG, "relay_authority", RelayAuthority)
