"""Waiting in a rostest for what its callbacks collect.

wait_for(test, lock, condition, timeout_s, what): polls condition() under lock every 50 ms of ROS
time until it is true, and fails the unittest case `test` naming `what` when timeout_s pass
first (or ROS shuts down).
"""
import rospy


def wait_for(test, lock, condition, timeout_s, what):
    deadline = rospy.get_time() + timeout_s
    while rospy.get_time() < deadline and not rospy.is_shutdown():
        with lock:
            if condition():
                return
        rospy.sleep(0.05)
    test.fail("timed out after %.0f s waiting for %s" % (timeout_s, what))
