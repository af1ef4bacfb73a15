#!/usr/bin/env python3
"""A simulator failure stops the plant, not the manager.

Against plant_step_failure.test (the avatar plant and the right AvatarArm nodelet in one
manager, the plant's ~fault_injection on): once the plant publishes arm states and the arm's
diagnostics come, the next simulator step is made to throw (~inject_step_failure). Asserted:
 - no arm state of either arm is published from 0.1 s after the failure on, for 2 s (the robot
   contract's communication reflex and the controllers' holds take over; nothing is stepped);
 - the plant's diagnostics report ERROR, naming the failure;
 - the manager survives: the AvatarArm nodelet in it goes on publishing its diagnostics, and the
   plant's diagnostics keep coming.
"""
import os
import sys
import threading
import unittest

import rospy
import rostest
from avatar_telemanip.msg import ArmState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import waiting  # noqa: E402

PKG = "avatar_telemanip"


class PlantStepFailure(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.states = []  # receipt times [s] (wall clock) of arm states, both arms
        self.plant = []   # (receipt time, level, message) of the plant's status
        self.arm = []     # receipt times of the AvatarArm's status
        for side in ("left", "right"):
            rospy.Subscriber("/avatar/%s/arm_state" % side, ArmState, self.on_state,
                             queue_size=2000)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=50)

    def on_state(self, _msg):
        with self.lock:
            self.states.append(rospy.get_time())

    def on_diagnostics(self, msg):
        now = rospy.get_time()
        with self.lock:
            for status in msg.status:
                if status.name.endswith(": plant"):
                    self.plant.append((now, status.level, status.message))
                elif "right_arm" in status.name:
                    self.arm.append(now)

    def wait_for(self, condition, timeout_s, what):
        waiting.wait_for(self, self.lock, condition, timeout_s, what)

    def test_a_failed_step_stops_the_plant_and_the_manager_survives(self):
        self.wait_for(lambda: len(self.states) > 1000, 30.0, "1000 arm states")
        self.wait_for(lambda: len(self.arm) > 0, 30.0, "the AvatarArm's diagnostics")
        rospy.wait_for_service("/avatar/plant/inject_step_failure", timeout=10.0)
        reply = rospy.ServiceProxy("/avatar/plant/inject_step_failure", Trigger)()
        self.assertTrue(reply.success, reply.message)
        failed_at = rospy.get_time()
        rospy.sleep(2.1)
        with self.lock:
            late = [t for t in self.states if t > failed_at + 0.1]
            before = [t for t in self.states if t <= failed_at]
            plant_after = [p for p in self.plant if p[0] > failed_at]
            arm_after = [t for t in self.arm if t > failed_at]
        print("FIGURE: simulator step failure: %d arm states before, %d later than 0.1 s after; "
              "plant diagnostics after it: %s; AvatarArm diagnostics after it: %d" %
              (len(before), len(late),
               [(DiagnosticStatus.ERROR == lv, m) for _, lv, m in plant_after[-1:]],
               len(arm_after)))
        self.assertGreater(len(before), 1000)
        self.assertEqual(late, [], "the plant went on publishing arm states after its failure")
        self.assertTrue(plant_after, "no plant diagnostics after the failure (manager gone?)")
        _, level, message = plant_after[-1]
        self.assertEqual(level, DiagnosticStatus.ERROR, message)
        self.assertIn("injected step failure", message)
        self.assertGreaterEqual(len(arm_after), 1,
                                "the AvatarArm in the same manager stopped reporting")


if __name__ == "__main__":
    rospy.init_node("test_plant_step_failure")
    rostest.rosrun(PKG, "plant_step_failure", PlantStepFailure)
