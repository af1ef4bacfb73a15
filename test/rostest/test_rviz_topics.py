#!/usr/bin/env python3
"""The topics rviz draws beyond the robot models, with both stations at rest.

 1. /avatar/<side>/hand_goal (PoseStamped in avatar/<side>/link0, 50 Hz, at least 20 Hz here):
    the goal lies within 2 cm of the avatar's hand as tf gives it;
 2. /avatar/<side>/wrench_hand (WrenchStamped in avatar/<side>/hand): the fed-back sensor wrench,
    bias and load removed: under 2 N with the hand in free air (the raw reading carries the
    hand's weight, 10-13 N);
 3. /operator/predicted_avatar_arm (Marker per side): the predicted arm's last point (the hand)
    within 3 cm of the avatar's hand, its first at the base.
"""
import math
import sys
import threading
import unittest

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, WrenchStamped
from visualization_msgs.msg import Marker

from waiting import wait_for

PKG = "avatar_telemanip"
SIDES = ("left", "right")


def distance(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


class RvizTopics(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.goal, self.wrench, self.arm, self.counts = {}, {}, {}, {}
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        for side in SIDES:
            rospy.Subscriber("/avatar/%s/hand_goal" % side, PoseStamped, self.on_goal, side)
            rospy.Subscriber("/avatar/%s/wrench_hand" % side, WrenchStamped, self.on_wrench,
                             side)
        rospy.Subscriber("/operator/predicted_avatar_arm", Marker, self.on_arm)

    def on_goal(self, msg, side):
        with self.lock:
            self.goal[side] = msg
            self.counts[side] = self.counts.get(side, 0) + 1

    def on_wrench(self, msg, side):
        with self.lock:
            self.wrench[side] = msg

    def on_arm(self, msg):
        with self.lock:
            self.arm[msg.ns.split()[2]] = msg  # "predicted avatar <side> arm"

    def hand(self, side):
        t = self.buffer.lookup_transform("avatar/%s/link0" % side, "avatar/%s/hand" % side,
                                         rospy.Time(0), rospy.Duration(5.0)).transform.translation
        return (t.x, t.y, t.z)

    def goal_error(self, side):
        with self.lock:
            g = self.goal.get(side)
        if g is None:
            return float("inf")
        try:
            return distance((g.pose.position.x, g.pose.position.y, g.pose.position.z),
                            self.hand(side))
        except tf2_ros.TransformException:
            return float("inf")

    def test_goal_wrench_and_prediction_agree_with_the_avatar(self):
        wait_for(self, self.lock, lambda: len(self.goal) == 2 and len(self.wrench) == 2 and
                 len(self.arm) == 2, 90.0, "hand_goal, wrench_hand of both arms and both "
                 "predicted arms")
        deadline = rospy.get_time() + 40.0  # the 3 s fade-in, after the tare
        while rospy.get_time() < deadline and max(self.goal_error(s) for s in SIDES) > 0.02:
            rospy.sleep(0.2)
        for side in SIDES:
            with self.lock:
                goal, wrench, arm = self.goal[side], self.wrench[side], self.arm[side]
            self.assertEqual(goal.header.frame_id, "avatar/%s/link0" % side)
            self.assertLess(self.goal_error(side), 0.02, side)
            self.assertEqual(wrench.header.frame_id, "avatar/%s/hand" % side)
            f = wrench.wrench.force
            self.assertLess(math.sqrt(f.x ** 2 + f.y ** 2 + f.z ** 2), 2.0, side)
            self.assertEqual(arm.header.frame_id, "avatar/%s/link0" % side)
            last = arm.points[-1]
            self.assertLess(distance((last.x, last.y, last.z), self.hand(side)), 0.03, side)
            first = arm.points[0]
            self.assertLess(distance((first.x, first.y, first.z), (0, 0, 0)), 1e-6, side)
        # 50 Hz each: at least 20 Hz over 2 s (real time on a shared machine).
        with self.lock:
            self.counts = {}
        rospy.sleep(2.0)
        with self.lock:
            counts = dict(self.counts)
        rospy.loginfo("hand_goal messages in 2 s: %s; goal errors %s m", counts,
                      [round(self.goal_error(s), 4) for s in SIDES])
        for side in SIDES:
            self.assertGreaterEqual(counts.get(side, 0), 40, side)


if __name__ == "__main__":
    rospy.init_node("test_rviz_topics")
    rostest.rosrun(PKG, "rviz_topics", RvizTopics, sys.argv)
