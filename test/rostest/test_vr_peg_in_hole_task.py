#!/usr/bin/env python3
"""The peg-in-hole task in operator mode 3, driven through the interactive marker topic as rviz
drives it, in real time.

The avatar station runs simulated with the peg-in-hole world and the operator station in mode 3
(vr_peg_in_hole_task.test). This node plays rviz with both markers: MOUSE_DOWN on each, then
POSE_UPDATEs at 30 Hz along that hand's path of config/scenarios/peg_in_hole.yaml (the keyframes'
timing, smooth between keyframes as the scenario interpolates), the marker's menu entry "open /
close hand" when the script's grip closes and its button sphere when it opens, MOUSE_UP at the
end. The set hand poses are the script's grips (vr_peg_in_hole_task.test sets closed_glove_rad per
hand): the right hand's thumb-index pinch, the left hand's 0.8 grip.

Asserted, from the avatar plant's world objects (<avatar>/objects) after the script: the bar is
in the part's hole (the rule of test/system/test_peg_in_hole.cpp: its axis within 15 deg of the
hole's, passing within 6 mm of the hole's centre line at the top face, its lower end at least
10 mm below that face), and neither avatar arm stopped. The bar's and the part's poses are
printed (FIGURE lines) at the start, after the part was set down and at the end.
"""
import math
import os
import sys
import threading
import unittest

import rospy
import rostest
import yaml
from avatar_telemanip.msg import AvatarFeedback
from visualization_msgs.msg import InteractiveMarkerFeedback

import rviz_marker_client as rviz

PKG = "avatar_telemanip"
DRAG_RATE_HZ = 30.0
SETTLE_S = 2.0                     # after the script, before the world is judged
PEG_HALF_LENGTH_M = 0.075          # the bar: 20 x 20 x 150 mm, frame at its centre, axis its x
HOLE_DEPTH_M = 0.028               # the part's top face above its base; the hole along its z
MAX_TILT_RAD = math.radians(15.0)
MAX_LATERAL_M = 0.006
MIN_DEPTH_M = 0.010


def rotate(q, v):
    """v rotated by the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 q_vec x v; v' = v + w t + q_vec x t
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def conjugate(q):
    return (q[0], -q[1], -q[2], -q[3])


def insertion(peg, part):
    """(tilt [rad], lateral [m], depth [m]) of the bar in the part's hole, poses as Pose."""
    qp = (part.orientation.w, part.orientation.x, part.orientation.y, part.orientation.z)
    qb = (peg.orientation.w, peg.orientation.x, peg.orientation.y, peg.orientation.z)
    d = (peg.position.x - part.position.x, peg.position.y - part.position.y,
         peg.position.z - part.position.z)
    centre = rotate(conjugate(qp), d)  # the bar's centre in the part's frame
    axis = rotate(conjugate(qp), rotate(qb, (1.0, 0.0, 0.0)))
    if axis[2] > 0.0:
        axis = (-axis[0], -axis[1], -axis[2])  # toward the bar's lower end
    tilt = math.acos(min(1.0, -axis[2]))
    lower = [centre[i] + PEG_HALF_LENGTH_M * axis[i] for i in range(3)]
    depth = HOLE_DEPTH_M - lower[2]
    lateral = float("inf")
    if abs(axis[2]) > 1e-6:
        s = (HOLE_DEPTH_M - centre[2]) / axis[2]
        lateral = math.hypot(centre[0] + s * axis[0], centre[1] + s * axis[1])
    return tilt, lateral, depth


def smooth_step(x):
    """The scenario's interpolation between keyframes (plant/scenario.cpp, smooth)."""
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


class Script:
    """One hand's keyframes: the pose and the grip at time t."""

    def __init__(self, keyframes):
        self.keys = keyframes

    def duration(self):
        return self.keys[-1]["t"]

    def closure(self, keyframe):
        f = keyframe.get("fingers", 0.0)
        return max(f) if isinstance(f, list) else f

    def at(self, t):
        keys = self.keys
        if t <= keys[0]["t"]:
            return keys[0]["position"], keys[0]["rpy"], self.closure(keys[0])
        for a, b in zip(keys, keys[1:]):
            if t <= b["t"]:
                s = smooth_step((t - a["t"]) / max(b["t"] - a["t"], 1e-9))
                closure = self.closure(a) + s * (self.closure(b) - self.closure(a))
                position = [a["position"][i] + s * (b["position"][i] - a["position"][i])
                            for i in range(3)]
                return position, a["rpy"], closure
        return keys[-1]["position"], keys[-1]["rpy"], self.closure(keys[-1])


class VrPegInHoleTask(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.script_start = rospy.get_time()
        self.watch = rviz.StationWatch(self.lock, on_stop=self.on_stop)
        self.feedback_pub = rospy.Publisher(rviz.SERVER + "/feedback", InteractiveMarkerFeedback,
                                            queue_size=100)
        source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
        with open(os.path.join(source, "config", "scenarios", "peg_in_hole.yaml")) as f:
            hands = yaml.safe_load(f)["hands"]
        self.scripts = {side: Script(hands[side]) for side in ("left", "right")}

    def on_stop(self, side, msg):
        print("FIGURE: %s avatar arm stopped (reason %d) at %.2f s of the script"
              % (side, msg.stop_reason, rospy.get_time() - self.script_start))

    def send(self, side, event, position, rpy, control="drag", menu_entry=0):
        marker = self.watch.markers[side + "_controller"]
        self.feedback_pub.publish(rviz.feedback(marker, event, rviz.pose(position, rpy), control,
                                                menu_entry))

    def wait_for(self, what, predicate, timeout_s):
        if not rviz.wait_for(self.lock, predicate, timeout_s):
            self.fail("timed out waiting for " + what)

    def world(self, label):
        with self.lock:
            objects = self.watch.objects
        names = rospy.get_param("/avatar/plant/object_names", [])
        self.assertIsNotNone(objects, "the avatar plant publishes no world objects")
        peg = objects.poses[names.index("peg")]
        part = objects.poses[names.index("hole_part")]
        tilt, lateral, depth = insertion(peg, part)
        print("FIGURE: %s: bar at (%.3f, %.3f, %.3f), part at (%.3f, %.3f, %.3f) [avatar/world]; "
              "tilt %.1f deg, lateral %.4f m, depth %.4f m"
              % (label, peg.position.x, peg.position.y, peg.position.z, part.position.x,
                 part.position.y, part.position.z, math.degrees(tilt), lateral, depth))
        return tilt, lateral, depth

    def test_both_markers_drive_the_task_and_the_bar_ends_in_the_hole(self):
        self.wait_for("both markers",
                      lambda: all(s + "_controller" in self.watch.markers
                                  for s in ("left", "right")),
                      60.0)
        following = AvatarFeedback.STATE_FOLLOWING
        self.wait_for("both avatar arms following",
                      lambda: all(s == following for s in self.watch.states.values()), 90.0)
        self.wait_for("the world objects", lambda: self.watch.objects is not None, 10.0)
        with self.lock:
            self.watch.reset_stops()
        self.world("start")

        closed = {"left": False, "right": False}
        for side, script in self.scripts.items():
            position, rpy, _ = script.at(0.0)
            self.send(side, InteractiveMarkerFeedback.MOUSE_DOWN, position, rpy)
        duration = max(s.duration() for s in self.scripts.values())
        rate = rospy.Rate(DRAG_RATE_HZ)
        start = rospy.get_time()
        self.script_start = start
        part_reported = False
        lifted_reported = False
        while not rospy.is_shutdown():
            t = rospy.get_time() - start
            if t > duration:
                break
            for side, script in self.scripts.items():
                position, rpy, closure = script.at(t)
                self.send(side, InteractiveMarkerFeedback.POSE_UPDATE, position, rpy)
                if (closure > 0.5) != closed[side]:
                    closed[side] = not closed[side]
                    if closed[side]:
                        self.send(side, InteractiveMarkerFeedback.MENU_SELECT, position, rpy,
                                  control="", menu_entry=rviz.MENU_TOGGLE_ENTRY)
                    else:
                        self.send(side, InteractiveMarkerFeedback.BUTTON_CLICK, position, rpy,
                                  control="toggle_hand")
            if not lifted_reported and t > 7.2:  # the bar lifted out of its stand
                self.world("bar lifted")
                lifted_reported = True
            if not part_reported and t > 13.0:  # the left hand is home again
                self.world("part set down")
                part_reported = True
            rate.sleep()
        for side, script in self.scripts.items():
            position, rpy, _ = script.at(duration)
            self.send(side, InteractiveMarkerFeedback.MOUSE_UP, position, rpy)
        rospy.sleep(SETTLE_S)
        tilt, lateral, depth = self.world("end")
        with self.lock:
            stops = dict(self.watch.stops)
        print("FIGURE: avatar arm stops during the task: left %d, right %d"
              % (stops["left"], stops["right"]))
        self.assertLessEqual(tilt, MAX_TILT_RAD, "the bar is not upright in the hole")
        self.assertLessEqual(lateral, MAX_LATERAL_M, "the bar is not in the hole")
        self.assertGreaterEqual(depth, MIN_DEPTH_M, "the bar is not in the hole deep enough")
        self.assertEqual(stops, {"left": 0, "right": 0})


if __name__ == "__main__":
    rospy.init_node("test_vr_peg_in_hole_task")
    rostest.rosrun(PKG, "vr_peg_in_hole_task", VrPegInHoleTask, sys.argv)
