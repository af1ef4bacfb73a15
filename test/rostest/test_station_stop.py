#!/usr/bin/env python3
"""The station stop holds the arm whatever it is commanded, until every stop is released.

Against station_stop.test (the avatar plant, the right AvatarArm and the avatar's StationStop in
one manager). This node is the operator: it streams commands at the hand's pose until the arm
follows, then:
 - calls /avatar/station_stop/stop and moves its commands 3 cm away: the arm holds within 0.2 s
   and the hand moves less than 2 mm in 1.5 s;
 - sets the other station's request (/operator/station_stop_request, latched, as the operator's
   StationStop publishes it) and releases the avatar's own stop: the release says the other stop
   stands, and the arm still holds (hand < 2 mm in 1.5 s);
 - clears the other station's request: the arm fades in toward the commands (the hand moves more
   than 5 mm within 4 s).
"""
import os
import sys
import unittest

import rospy
import rostest
from avatar_telemanip.msg import AvatarFeedback
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_avatar_arm_bad_input import (ArmStation, BAD_OFFSET_M, MAX_HAND_MOTION_M,  # noqa: E402
                                       distance, offset)

PKG = "avatar_telemanip"


class StationStop(unittest.TestCase):
    def test_a_stop_holds_the_arm_until_every_stop_is_released(self):
        self.station = s = ArmStation("right")
        remote = rospy.Publisher("/operator/station_stop_request", Bool, queue_size=1, latch=True)
        remote.publish(Bool(data=False))
        reference = s.start_following(self)
        for name in ("stop", "release"):
            rospy.wait_for_service("/avatar/station_stop/" + name, timeout=10.0)
        stop = rospy.ServiceProxy("/avatar/station_stop/stop", Trigger)
        release = rospy.ServiceProxy("/avatar/station_stop/release", Trigger)
        self.assertTrue(stop().success)
        stopped_at = rospy.get_time()
        with s.lock:
            s.goal = offset(reference, BAD_OFFSET_M)  # the operator moves on
        while s.state() != AvatarFeedback.STATE_HOLDING and rospy.get_time() < stopped_at + 2.0:
            rospy.sleep(0.005)
        held_after = rospy.get_time() - stopped_at
        worst_stopped, states_stopped = self.station.watch(reference, 1.5)
        # The other station's stop stands: a local release does not let the arm go.
        remote.publish(Bool(data=True))
        rospy.sleep(0.3)
        reply = release()
        worst_remote, states_remote = self.station.watch(reference, 1.5)
        remote.publish(Bool(data=False))
        released_at = rospy.get_time()
        moved = 0.0
        while rospy.get_time() < released_at + 4.0 and moved <= 0.005:
            moved = distance(s.hand_pose(), reference)
            rospy.sleep(0.02)
        print("FIGURE: station stop: holding %.3f s after the call; hand moved %.3f mm in 1.5 s "
              "stopped (states %s), %.3f mm with only the other station's stop (states %s, release "
              "said '%s'); %.1f mm within %.2f s of the last release"
              % (held_after, 1e3 * worst_stopped, sorted(states_stopped), 1e3 * worst_remote,
                 sorted(states_remote), reply.message, 1e3 * moved, rospy.get_time() - released_at))
        self.assertLess(held_after, 0.2)
        self.assertLess(worst_stopped, MAX_HAND_MOTION_M)
        self.assertEqual(states_stopped, {AvatarFeedback.STATE_HOLDING})
        self.assertFalse(reply.success, reply.message)
        self.assertLess(worst_remote, MAX_HAND_MOTION_M)
        self.assertEqual(states_remote, {AvatarFeedback.STATE_HOLDING})
        self.assertGreater(moved, 0.005, "released everywhere, the arm fades in to the commands")


if __name__ == "__main__":
    rospy.init_node("test_station_stop")
    rostest.rosrun(PKG, "station_stop", StationStop)
