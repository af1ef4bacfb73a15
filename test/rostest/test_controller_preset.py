#!/usr/bin/env python3
"""sim.launch controller:=paper runs the paper preset on every arm of both stations.

 1. each of the four arm nodelets reports "controller: paper" in its diagnostics;
 2. the operator arms' dynamic_reconfigure servers start at the preset's values (command gain 1,
    torque feedback scale 1, no display filter, the predicted avatar's t_v 40 deg/s), not at
    cfg/OperatorArm.cfg's defaults (3, 0.3, 10 Hz, 1 rad/s).
"""
import math
import sys
import threading
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.client import Client

from waiting import wait_for

PKG = "avatar_telemanip"
ARMS = ("avatar left arm", "avatar right arm", "operator left arm", "operator right arm")


class ControllerPreset(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.presets = {}  # diagnostics status name -> its "controller" value
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=100)

    def on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                for kv in status.values:
                    if kv.key == "controller":
                        self.presets[status.name] = kv.value

    def arm_presets(self):
        return {arm: value for name, value in self.presets.items() for arm in ARMS
                if name.endswith(arm)}

    def test_every_arm_runs_the_paper_preset(self):
        wait_for(self, self.lock, lambda: len(self.arm_presets()) == len(ARMS), 90.0,
                 "the four arms' diagnostics with their controller preset")
        with self.lock:
            self.assertEqual(self.arm_presets(), {arm: "paper" for arm in ARMS})

    def test_the_operator_arms_tuning_starts_at_the_presets_values(self):
        for side in ("left", "right"):
            config = Client("/operator/%s_arm" % side, timeout=60.0).get_configuration(
                timeout=30.0)
            self.assertEqual(config["command_gain"], 1.0, side)
            self.assertEqual(config["torque_feedback_scale"], 1.0, side)
            self.assertEqual(config["feedback_cutoff"], 0.0, side)
            self.assertAlmostEqual(config["avatar_velocity_threshold"], math.radians(40.0),
                                   places=9, msg=side)


if __name__ == "__main__":
    rospy.init_node("test_controller_preset")
    rostest.rosrun(PKG, "controller_preset", ControllerPreset, sys.argv)
