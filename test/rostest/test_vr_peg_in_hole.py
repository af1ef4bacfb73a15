#!/usr/bin/env python3
"""Operator mode 3 (VR controller) driven through the interactive marker topic as rviz drives it.

The avatar station runs simulated with the peg-in-hole world (avatar_station.launch sim:=true
scenario:=peg_in_hole) and the operator station in mode 3 (operator_station.launch mode:=3: the
VrController nodelet instead of the operator arms and gloves). This node plays rviz: it reads the
markers from <server>/update_full and sends visualization_msgs/InteractiveMarkerFeedback on
<server>/feedback with the fields rviz fills (client_id, marker_name, control_name, event_type,
pose in the marker's frame, mouse_point): MOUSE_DOWN on the right marker, POSE_UPDATEs at 30 Hz
along the right hand's path of config/scenarios/peg_in_hole.yaml (home -> above the bar in its
stand -> down to it), MOUSE_UP, the menu entry "open / close hand" to close, a second drag that lifts, and a click
on the button sphere to open.

Asserted:
 - the avatar's right hand (tf avatar/torso -> avatar/right/hand) reaches the path's hover point
   and the lift point within POSITION_TOLERANCE_M: it follows the marker's motion while the mouse
   is held;
 - a pose update that arrives while the mouse is released (not a drag) moves nothing;
 - the menu entry closes the right hand (its channels rise by at least CLOSE_RISE_RAD) and the
   button opens it again;
 - the avatar hand reaches each point even when an arm stopped on the way (on a loaded
   machine the 1 kHz loops miss ticks: the robot's communication reflex, then recovery and fade
   in); the stops are printed.
The state of the bar and the part is printed (FIGURE lines) when the avatar plant publishes the
world objects (<avatar>/objects, names in <avatar>/plant/object_names), with the insertion figures
of test/system/test_peg_in_hole.cpp.
"""
import math
import os
import sys
import threading
import unittest

import rospy
import rostest
import tf2_ros
import yaml
from avatar_telemanip.msg import AvatarFeedback, HandState
from visualization_msgs.msg import InteractiveMarkerFeedback

import rviz_marker_client as rviz

PKG = "avatar_telemanip"
SIDE = "right"
DRAG_RATE_HZ = 30.0           # rviz sends pose updates about this often while dragging
POSITION_TOLERANCE_M = 0.02   # hand position at a path point
STILL_TOLERANCE_M = 0.005     # hand motion from a pose update without a held mouse
CLOSE_RISE_RAD = 0.3          # mean channel rise when the hand closes
SETTLE_S = 1.5                # after a drag or a toggle, before the hand is measured
# Real time on a loaded machine: a late controller tick trips the robot's communication reflex,
# and a stopped arm fades in again (3 s) after its recovery, so a path point may be reached late.
REACH_TIMEOUT_S = 15.0


def scenario_keyframes(side):
    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    with open(os.path.join(source, "config", "scenarios", "peg_in_hole.yaml")) as f:
        return yaml.safe_load(f)["hands"][side]


class VrPegInHole(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.watch = rviz.StationWatch(self.lock)
        self.hand_positions = None
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.feedback_pub = rospy.Publisher(rviz.SERVER + "/feedback", InteractiveMarkerFeedback,
                                            queue_size=100)
        rospy.Subscriber("/avatar/%s/hand_state" % SIDE, HandState, self.on_hand_state,
                         queue_size=10)

    # --- subscribers ---------------------------------------------------------------------
    def on_hand_state(self, msg):
        with self.lock:
            self.hand_positions = list(msg.position_rad)

    # --- rviz ------------------------------------------------------------------------------
    def send(self, event, marker_pose, control="drag", menu_entry=0):
        self.feedback_pub.publish(rviz.feedback(self.marker, event, marker_pose, control,
                                                menu_entry))

    def pose_of(self, keyframe):
        return rviz.pose(keyframe["position"], keyframe["rpy"])

    def drag(self, start, path):
        """MOUSE_DOWN at start, POSE_UPDATEs along the keyframes of path (linear, their timing),
        MOUSE_UP at the end."""
        self.send(InteractiveMarkerFeedback.MOUSE_DOWN, self.pose_of(start))
        rate = rospy.Rate(DRAG_RATE_HZ)
        previous = start
        for keyframe in path:
            duration = max(keyframe["t"] - previous["t"], 0.1)
            steps = int(duration * DRAG_RATE_HZ)
            a = previous["position"]
            b = keyframe["position"]
            for k in range(1, steps + 1):
                s = float(k) / steps
                frame = dict(keyframe)
                frame["position"] = [a[i] + s * (b[i] - a[i]) for i in range(3)]
                self.send(InteractiveMarkerFeedback.POSE_UPDATE, self.pose_of(frame))
                rate.sleep()
            previous = keyframe
        self.send(InteractiveMarkerFeedback.MOUSE_UP, self.pose_of(previous))

    def wait_until_reached(self, label, target):
        start = rospy.get_time()
        error = float("inf")
        while not rospy.is_shutdown() and rospy.get_time() < start + REACH_TIMEOUT_S:
            error = math.dist(self.hand_position(), target)
            if error < POSITION_TOLERANCE_M:
                break
            rospy.sleep(0.05)
        print("FIGURE: %s: error %.4f m, %.2f s after the drag ended"
              % (label, error, rospy.get_time() - start))
        self.assertLess(error, POSITION_TOLERANCE_M, label)

    def wait_for_hand(self, label, predicate):
        start = rospy.get_time()
        while not rospy.is_shutdown() and rospy.get_time() < start + REACH_TIMEOUT_S:
            if predicate():
                print("FIGURE: hand %s within %.2f s" % (label, rospy.get_time() - start))
                return
            rospy.sleep(0.05)
        self.fail("hand not %s within %.0f s (mean channel position %.3f rad)"
                  % (label, REACH_TIMEOUT_S, self.mean_channels()))

    def hand_position(self):
        t = self.tf_buffer.lookup_transform("avatar/torso", "avatar/%s/hand" % SIDE, rospy.Time(0),
                                            rospy.Duration(1.0))
        p = t.transform.translation
        return (p.x, p.y, p.z)

    def mean_channels(self):
        with self.lock:
            return sum(self.hand_positions) / len(self.hand_positions)

    def wait_for(self, what, predicate, timeout_s):
        if not rviz.wait_for(self.lock, predicate, timeout_s):
            self.fail("timed out waiting for " + what)

    def print_objects(self, label):
        with self.lock:
            objects = self.watch.objects
        names = rospy.get_param("/avatar/plant/object_names", [])
        if objects is None or "peg" not in names or "hole_part" not in names:
            print("FIGURE: %s: the avatar plant publishes no world objects" % label)
            return
        peg = objects.poses[names.index("peg")].position
        part = objects.poses[names.index("hole_part")].position
        print("FIGURE: %s: peg at (%.3f, %.3f, %.3f), part at (%.3f, %.3f, %.3f) [avatar/world]"
              % (label, peg.x, peg.y, peg.z, part.x, part.y, part.z))

    # --- the test --------------------------------------------------------------------------
    def test_marker_drags_move_the_avatar_hand_and_the_menu_and_button_close_and_open_it(self):
        name = SIDE + "_controller"
        self.wait_for("the marker server", lambda: name in self.watch.markers, 60.0)
        with self.lock:
            self.marker = self.watch.markers[name]
        # The avatar arms follow the VR commands once tared and faded in.
        following = AvatarFeedback.STATE_FOLLOWING
        self.wait_for("both avatar arms following",
                      lambda: all(s == following for s in self.watch.states.values()), 90.0)
        with self.lock:
            self.watch.reset_stops()
        self.wait_for("the right hand's state", lambda: self.hand_positions is not None, 10.0)
        self.print_objects("start")
        keys = scenario_keyframes(SIDE)
        # home, above the bar in its stand, down to it, closed, closed and held, lifted
        home, hover, down, lift = keys[0], keys[1], keys[2], keys[5]

        # A pose update without a held mouse is not a drag: the hand stays.
        before = self.hand_position()
        moved = dict(hover)
        self.send(InteractiveMarkerFeedback.POSE_UPDATE, self.pose_of(moved))
        rospy.sleep(SETTLE_S)
        after = self.hand_position()
        self.assertLess(math.dist(before, after), STILL_TOLERANCE_M,
                        "a pose update while released moved the hand")

        # Drag 1: home -> above the bar (checked) -> down to it.
        self.drag(home, [hover])
        self.wait_until_reached("hover point", hover["position"])
        self.drag(hover, [down])
        rospy.sleep(SETTLE_S)

        # Close by the menu entry.
        open_mean = self.mean_channels()
        self.send(InteractiveMarkerFeedback.MENU_SELECT, self.pose_of(down), control="",
                  menu_entry=rviz.MENU_TOGGLE_ENTRY)
        self.wait_for_hand("closed by the menu entry",
                          lambda: self.mean_channels() - open_mean > CLOSE_RISE_RAD)
        rospy.sleep(SETTLE_S)
        print("FIGURE: mean channel position open %.3f rad, closed %.3f rad"
              % (open_mean, self.mean_channels()))

        # Drag 2: lift.
        self.drag(down, [lift])
        self.wait_until_reached("lift point", lift["position"])
        self.print_objects("after the lift")

        # Open by the button sphere (rviz: a click on a BUTTON control).
        self.send(InteractiveMarkerFeedback.BUTTON_CLICK, self.pose_of(lift), control="toggle_hand")
        self.wait_for_hand("opened by the button", lambda: self.mean_channels() - open_mean < 0.1)
        with self.lock:
            print("FIGURE: avatar arm stops during the test: left %d, right %d"
                  % (self.watch.stops["left"], self.watch.stops["right"]))


if __name__ == "__main__":
    rospy.init_node("test_vr_peg_in_hole")
    rostest.rosrun(PKG, "vr_peg_in_hole", VrPegInHole, sys.argv)
