#!/usr/bin/env python3
"""A refused retune of the OperatorArm nodelet restores the configuration in force.

With dynamic_reconfigure's client on /operator/right_arm:
 1. command_gain NaN (the server's clamp lets a NaN through): the nodelet refuses it (an ERROR
    on /rosout naming the parameter) and the server replies with the gain in force, 3;
 2. feedback_gain 0.5 next: taken, and command_gain is still 3 (the refused NaN does not ride
    along with the later change).
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from dynamic_reconfigure.client import Client
from rosgraph_msgs.msg import Log

PKG = "avatar_telemanip"


class OperatorArmReconfigure(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.errors = []
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=100)

    def on_log(self, msg):
        if msg.level >= Log.ERROR:
            with self.lock:
                self.errors.append(msg.msg)

    def test_a_refused_value_restores_the_configuration_in_force(self):
        client = Client("/operator/right_arm", timeout=60.0)
        start = client.get_configuration(timeout=30.0)
        self.assertEqual(start["command_gain"], 3.0)

        reply = client.update_configuration({"command_gain": float("nan")})
        self.assertFalse(math.isnan(reply["command_gain"]), "the server reports the NaN")
        self.assertEqual(reply["command_gain"], 3.0)
        deadline = time.time() + 10.0
        while time.time() < deadline:
            with self.lock:
                if any("tuning refused" in e and "command_gain" in e for e in self.errors):
                    break
            time.sleep(0.05)
        with self.lock:
            self.assertTrue(any("tuning refused" in e and "command_gain" in e for e in self.errors),
                            "no refusal naming command_gain on /rosout: %s" % self.errors)

        reply = client.update_configuration({"feedback_gain": 0.5})
        self.assertEqual(reply["feedback_gain"], 0.5)
        self.assertEqual(reply["command_gain"], 3.0)
        self.assertEqual(client.get_configuration(timeout=10.0)["command_gain"], 3.0)


if __name__ == "__main__":
    rospy.init_node("test_operator_arm_reconfigure")
    rostest.rosrun(PKG, "operator_arm_reconfigure", OperatorArmReconfigure, sys.argv)
