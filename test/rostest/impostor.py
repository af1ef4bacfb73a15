"""An impostor for the one-source tests: a node of its own (/impostor) that publishes one
message over and over, as a second station or a stray tool would.

start(topic, type_name, rate_hz, fields) runs it in a process group of its own and returns the
process; stop(process) ends it. `fields` fills the message as rostopic pub's YAML does
(genpy.message.fill_message_args); the impostor stamps every message now and numbers it in `seq`
or `tick` when the message has one.
"""
import json
import os
import signal
import subprocess
import sys

SCRIPT = """
import json, sys
import genpy, roslib.message, rospy
topic, type_name, rate_hz, fields = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
cls = roslib.message.get_message_class(type_name)
rospy.init_node("impostor")
pub = rospy.Publisher(topic, cls, queue_size=10, tcp_nodelay=True)
rate = rospy.Rate(rate_hz)
count = 0
while not rospy.is_shutdown():
    count += 1
    m = cls()
    genpy.message.fill_message_args(m, [json.loads(fields)])
    if hasattr(m, "header"):
        m.header.stamp = rospy.Time.now()
    for counter in ("seq", "tick"):
        if counter in cls.__slots__:
            setattr(m, counter, count)
    pub.publish(m)
    try:
        rate.sleep()
    except rospy.ROSInterruptException:
        break
"""


def start(topic, type_name, rate_hz, fields):
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, topic, type_name, str(rate_hz), json.dumps(fields),
         "__name:=impostor"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=os.setsid)


def stop(process):
    if process is not None and process.poll() is None:
        os.killpg(process.pid, signal.SIGINT)
        process.wait()
