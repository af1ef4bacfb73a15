#!/usr/bin/env python3
"""The simulated robot takes one controlling client, as a Franka's FCI does.

Against plant_controlling_client.test (the avatar plant with the right AvatarArm, as
avatar_arm_station.launch). Once the arm follows this node's commands, an impostor (a node of its
own, /impostor) publishes torque commands of 20 Nm on every joint to the plant's
/avatar/right/arm_command at 500 Hz for 2 s: the plant refuses them (its diagnostics count the
refused commands and name /impostor, the AvatarArm's manager stays the controlling client), the
arm keeps following and the hand moves less than 2 mm. A recover call from this node (not the
client) is refused, naming the caller; the plant's ~hand_over answers.
"""
import os
import sys
import unittest

import rospy
import rostest
from avatar_telemanip.msg import AvatarFeedback
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import impostor  # noqa: E402
from test_avatar_arm_bad_input import ArmStation, MAX_HAND_MOTION_M  # noqa: E402

PKG = "avatar_telemanip"
REFUSED_KEY = "right commands refused (not the controlling client)"


class PlantControllingClient(unittest.TestCase):
    def setUp(self):
        self.station = ArmStation("right")
        self.impostor = None

    def tearDown(self):
        impostor.stop(self.impostor)

    def refusing(self):
        with self.station.lock:
            return [v for _, v in self.station.plant_diagnostics
                    if int(v.get(REFUSED_KEY, "0")) > 0]

    def test_only_the_controlling_client_commands_the_robot(self):
        s = self.station
        reference = s.start_following(self)
        self.impostor = impostor.start("/avatar/right/arm_command", "avatar_telemanip/ArmCommand",
                                       500, {"tau": [20.0] * 7})
        deadline = rospy.get_time() + 15.0
        while rospy.get_time() < deadline and not self.refusing():
            worst, _ = self.station.watch(reference, 0.1)
            self.assertLess(worst, MAX_HAND_MOTION_M)
        refusing = self.refusing()
        self.assertTrue(refusing, "the plant never refused the impostor's torques")
        self.assertEqual(refusing[-1].get("right last refused client"), "/impostor")
        self.assertEqual(refusing[-1].get("right controlling client"), "/avatar/manager")
        worst, states = self.station.watch(reference, 2.0)
        print("FIGURE: impostor torques (20 Nm per joint, 500 Hz) to the plant: hand moved %.3f mm "
              "in 2 s (states %s), %s commands refused"
              % (1e3 * worst, sorted(states), self.refusing()[-1].get(REFUSED_KEY)))
        self.assertLess(worst, MAX_HAND_MOTION_M)
        self.assertEqual(states, {AvatarFeedback.STATE_FOLLOWING})
        # Recover is the controlling client's too.
        rospy.wait_for_service("/avatar/right/recover", timeout=5.0)
        answer = rospy.ServiceProxy("/avatar/right/recover", Trigger)()
        self.assertFalse(answer.success)
        self.assertIn(rospy.get_name(), answer.message)
        self.assertIn("not the arm's controlling client", answer.message)
        rospy.wait_for_service("/avatar/plant/hand_over", timeout=5.0)
        self.assertTrue(rospy.ServiceProxy("/avatar/plant/hand_over", Trigger)().success)


if __name__ == "__main__":
    rospy.init_node("test_plant_controlling_client")
    rostest.rosrun(PKG, "plant_controlling_client", PlantControllingClient)
