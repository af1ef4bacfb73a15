#!/usr/bin/env python3
"""A stalled plant loop stamps the ticks it catches up with their own sample times.

Against plant_stall.test (the avatar plant and the right AvatarArm nodelet in one manager, the
plant's ~fault_injection on): once the plant publishes arm states, its loop thread is made to
sleep StationPlantNodelet::kInjectedStallMs = 5 ms before a tick (~inject_stall), half its
overrun_resync of 10 ms, so it runs the missed ticks back to back. Asserted, over the states of
the right arm from 0.5 s before the stall to 0.5 s after it:
 - the stall happened: a gap of at least 3.75 ms between two states' receipt times, and the plant
   caught up: the three states after the gap came within 1.5 ms;
 - those catch-up states are stamped 1 ms (+- 0.05 ms) after the state of the tick before them,
   and no state of the window less than 0.9 ms after the one before it (a loop that drops a
   longer backlog, overrun_resync, leaves a longer step, which is not a fault). Stamped when they
   ran, the catch-up states were 0.18 ms apart, and the controllers, which differentiate over the
   stamps, saw a hand moving several times as fast (the operator's pose commands after such a
   stall stopped the avatar's wrist on its velocity reflex).
"""
import os
import sys
import threading
import unittest

import rospy
import rostest
from avatar_telemanip.msg import ArmState
from std_srvs.srv import Trigger

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import waiting  # noqa: E402

PKG = "avatar_telemanip"
STALL_S = 0.005
WINDOW_S = 0.5


class PlantStall(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.states = []  # (receipt time [s] wall clock, tick, stamp [s])
        rospy.Subscriber("/avatar/right/arm_state", ArmState, self.on_state, queue_size=5000,
                         tcp_nodelay=True)

    def on_state(self, msg):
        now = rospy.get_time()
        with self.lock:
            self.states.append((now, int(msg.tick), msg.header.stamp.to_sec()))

    def wait_for(self, condition, timeout_s, what):
        waiting.wait_for(self, self.lock, condition, timeout_s, what)

    def test_catch_up_ticks_keep_their_sample_times(self):
        self.wait_for(lambda: len(self.states) > 2000, 30.0, "2000 arm states")
        rospy.wait_for_service("/avatar/plant/inject_stall", timeout=10.0)
        stalled_at = rospy.get_time()
        reply = rospy.ServiceProxy("/avatar/plant/inject_stall", Trigger)()
        self.assertTrue(reply.success, reply.message)
        rospy.sleep(WINDOW_S + 0.2)
        with self.lock:
            window = [s for s in self.states
                      if stalled_at - WINDOW_S <= s[0] <= stalled_at + WINDOW_S]
        self.assertGreater(len(window), 500, "too few arm states around the stall")
        pairs = [(a, b) for a, b in zip(window, window[1:]) if b[1] - a[1] == 1]
        gaps = [b[0] - a[0] for a, b in zip(window, window[1:])]
        g = max(range(len(gaps)), key=lambda i: gaps[i])
        after = window[g + 1:g + 5]  # the first state after the gap and three more
        catch_up = [b[2] - a[2] for a, b in zip(after, after[1:]) if b[1] - a[1] == 1]
        stamp_steps = sorted(b[2] - a[2] for a, b in pairs)
        print("FIGURE: injected plant stall of %.0f ms: largest gap between receipts %.1f ms, the "
              "next three states within %.2f ms; their stamp steps %s ms; stamp step between "
              "consecutive ticks (%d pairs) min %.3f / median %.3f / max %.3f ms"
              % (1e3 * STALL_S, 1e3 * gaps[g], 1e3 * (after[-1][0] - after[0][0]),
                 ", ".join("%.3f" % (1e3 * s) for s in catch_up), len(pairs),
                 1e3 * stamp_steps[0], 1e3 * stamp_steps[len(stamp_steps) // 2],
                 1e3 * stamp_steps[-1]))
        self.assertGreaterEqual(gaps[g], 0.75 * STALL_S,
                                "no stall seen in the states' receipt times")
        self.assertEqual(len(after), 4)
        self.assertLess(after[-1][0] - after[0][0], 0.0015,
                        "the plant did not run the missed ticks back to back after the stall")
        self.assertEqual(len(catch_up), 3)
        for step in catch_up:
            self.assertAlmostEqual(step, 0.001, delta=0.00005,
                                   msg="a catch-up tick was stamped %.3f ms after the tick before "
                                   "it" % (1e3 * step))
        self.assertGreaterEqual(stamp_steps[0], 0.0009,
                                "a tick was stamped %.3f ms after the tick before it"
                                % (1e3 * stamp_steps[0]))


if __name__ == "__main__":
    rospy.init_node("test_plant_stall")
    rostest.rosrun(PKG, "plant_stall", PlantStall)
