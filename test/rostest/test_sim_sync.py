#!/usr/bin/env python3
"""sim.launch sync:=true: /clock advances 1 ms per tick only when every input of the step is
there, so both stations report every tick, two runs of one scenario give identical joint
trajectories (the second with an impostor publishing on the operator's link topics, which the
operator's plant refuses: the one-source rule), the nodelets' run equals the whole-system simulation's (system::TeleopSystem,
tools/teleop_trace) at every tick from the same start, and a controller that stops answering
stalls each step by no more than the wall-clock bound (the step proceeds as a missed tick and
the plant says so).

Each run is sim.launch started by this script against the test's master, stopped once /clock
has reached RUN_MS; this node records the four arm_state streams (the plants queue up to 2000
states per subscriber in the synchronized mode, so a recorder that lags does not lose any).
"""
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from rosgraph_msgs.msg import Log

from avatar_telemanip.msg import ArmState

PKG = "avatar_telemanip"
SCENARIO = "free_motion"
SCENARIO_START_S = 0.5  # [s] the human starts moving while the controllers fade in
RUN_MS = 3000           # [ms] of simulated time per run
STATE_TOPICS = ["/%s/%s/arm_state" % (station, side)
                for station in ("avatar", "operator") for side in ("left", "right")]
START_TIMEOUT_S = 180.0  # [s] wall: both stations load (URDFs, Simbody, controllers)
RUN_TIMEOUT_S = 300.0    # [s] wall for RUN_MS of simulated time on a loaded machine
# A run that proceeds only after the wall-clock bound on every tick (1 s) has a real-time
# factor below 0.01; a synchronized run without stalls, measured here between 0.35 (load average
# 10) and about 2.
MIN_REAL_TIME_FACTOR = 0.05
IMPOSTOR_FROM_MS = 1000  # [ms] of simulated time: the impostor starts publishing
# Wall-clock stamps and its own numbering, at 100 Hz: were its messages carried to the avatar,
# the right arm would be pulled 0.3 m and the right hand closed.
IMPOSTOR = """
import rospy
from avatar_telemanip.msg import GloveState, HandPoseCommand
rospy.init_node("impostor")
pose = rospy.Publisher("/operator/link/right/hand_pose_command", HandPoseCommand, queue_size=10)
glove = rospy.Publisher("/operator/link/right/glove_state", GloveState, queue_size=10)
seq = 0
while not rospy.is_shutdown():
    seq += 1
    m = HandPoseCommand()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = "torso"
    m.seq = seq
    m.pose_torso_hand.position.x, m.pose_torso_hand.position.y = 0.6, -0.5
    m.pose_torso_hand.position.z = 0.3
    m.pose_torso_hand.orientation.w = 1.0
    pose.publish(m)
    g = GloveState()
    g.header.stamp = m.header.stamp
    g.joints_rad = [1.4] * 20
    glove.publish(g)
    try:
        rospy.sleep(rospy.Duration(0.01))
    except rospy.ROSInterruptException:
        break
"""


class Watch(object):
    """/clock, the plants' diagnostics and the warnings on /rosout, as they arrive."""

    def __init__(self):
        self.lock = threading.Lock()
        self.clock_ms = -1
        self.first_clock_wall = None
        self.diagnostics = {}  # hardware_id -> {key: value}
        self.warnings = []
        self.states = {topic: {} for topic in STATE_TOPICS}  # topic -> {tick: (q, dq)}
        for topic in STATE_TOPICS:
            rospy.Subscriber(topic, ArmState, self.on_state, callback_args=topic, queue_size=None,
                             tcp_nodelay=True)
        rospy.Subscriber("/clock", Clock, self.on_clock, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=100)
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=1000)

    def reset(self):
        with self.lock:
            self.clock_ms = -1
            self.first_clock_wall = None
            self.diagnostics = {}
            self.warnings = []
            self.states = {topic: {} for topic in STATE_TOPICS}

    def on_state(self, msg, topic):
        with self.lock:
            self.states[topic][msg.tick] = tuple(msg.q) + tuple(msg.dq)

    def on_clock(self, msg):
        with self.lock:
            if self.first_clock_wall is None:
                self.first_clock_wall = time.time()
            self.clock_ms = max(self.clock_ms, int(round(msg.clock.to_sec() * 1000.0)))

    def on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                if status.hardware_id.endswith("_plant"):
                    self.diagnostics[status.hardware_id] = {v.key: v.value for v in status.values}

    def on_log(self, msg):
        if msg.level >= Log.WARN:
            with self.lock:
                self.warnings.append(msg.msg)

    def wait_clock(self, target_ms, timeout_s):
        end = time.time() + timeout_s
        while time.time() < end:
            with self.lock:
                if self.clock_ms >= target_ms:
                    return True
            time.sleep(0.02)
        return False


def program(name):
    """A program of this package in the devel space or install prefix (CMAKE_PREFIX_PATH)."""
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep):
        path = os.path.join(prefix, "lib", PKG, name)
        if prefix and os.access(path, os.X_OK):
            return path
    raise RuntimeError("%s not found under CMAKE_PREFIX_PATH lib/%s" % (name, PKG))


def stop(process, timeout_s=30.0):
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


class SimSync(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_sync")
        cls.watch = Watch()
        cls.dir = tempfile.mkdtemp(prefix="sim_sync_")
        cls.runs = {}

    def launch(self, name, extra_args=()):
        """Starts sim.launch (its output in the test's temporary folder)."""
        self.watch.reset()
        log = open(os.path.join(self.dir, name + ".log"), "w")
        args = ["roslaunch", PKG, "sim.launch", "sync:=true", "scenario:=" + SCENARIO,
                "scenario_start:=%g" % SCENARIO_START_S, "output:=log"] + list(extra_args)
        return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)

    def record_run(self, name, impostor=False):
        """One run of RUN_MS; returns ({topic: {tick: q}}, real-time factor, diagnostics). With
        `impostor`, a node of its own publishes a pose command 0.3 m off and a closed glove on
        the operator's link topics from IMPOSTOR_FROM_MS on."""
        launch = self.launch(name)
        intruder = None
        try:
            self.assertTrue(self.watch.wait_clock(1, START_TIMEOUT_S),
                            "%s: /clock did not start within %.0f s" % (name, START_TIMEOUT_S))
            started = self.watch.first_clock_wall
            if impostor:
                # After the operator's controllers have sent their first messages (their
                # streams' source).
                self.assertTrue(self.watch.wait_clock(IMPOSTOR_FROM_MS, RUN_TIMEOUT_S))
                intruder = subprocess.Popen(
                    [sys.executable, "-c", IMPOSTOR, "__name:=impostor"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=os.setsid)
            self.assertTrue(self.watch.wait_clock(RUN_MS, RUN_TIMEOUT_S),
                            "%s: /clock stopped at %d ms" % (name, self.watch.clock_ms))
            wall_s = time.time() - started
            # Let this recorder and the diagnostics catch up (the run goes on meanwhile).
            time.sleep(3.0)
            with self.watch.lock:
                diagnostics = dict(self.watch.diagnostics)
                trajectories = {t: dict(v) for t, v in self.watch.states.items()}
            if not hasattr(self.__class__, "urdfs"):
                # The stations' descriptions as the plants were given them.
                self.__class__.urdfs = {station: rospy.get_param("/%s/robot_description" % station)
                                        for station in ("avatar", "operator")}
        finally:
            if intruder is not None and intruder.poll() is None:
                os.killpg(intruder.pid, signal.SIGINT)
                intruder.wait()
            stop(launch)
        return trajectories, RUN_MS / 1000.0 / wall_s, diagnostics

    def run_once(self, name, impostor=False):
        if name not in self.runs:
            self.runs[name] = self.record_run(name, impostor)
        return self.runs[name]

    def test_1_every_tick_of_both_stations_without_missed_ticks(self):
        trajectories, rtf, diagnostics = self.run_once("first")
        sys.stderr.write("\nsynchronized run: real-time factor %.2f over %d ms\n" % (rtf, RUN_MS))
        for topic in STATE_TOPICS:
            ticks = trajectories[topic]
            missing = [k for k in range(1, RUN_MS + 1) if k not in ticks]
            self.assertEqual(missing[:10], [], "%s: ticks missing in 1..%d: %d (first %s)" %
                             (topic, RUN_MS, len(missing), missing[:10]))
        for plant in ("avatar_plant", "operator_plant"):
            self.assertIn(plant, diagnostics)
            self.assertEqual(diagnostics[plant]["sync: missed ticks (stalled inputs)"], "0",
                             "%s stalled: %s" % (plant, diagnostics[plant]))
        self.assertGreater(rtf, MIN_REAL_TIME_FACTOR)

    def test_2_two_runs_give_identical_joint_trajectories(self):
        """The second run with an impostor on the operator's link topics: the plant refuses it
        (the one-source rule), so not one tick differs from the first run."""
        first, _, _ = self.run_once("first")
        second, _, diagnostics = self.run_once("second", impostor=True)
        plant = diagnostics.get("operator_plant", {})
        refused = int(plant.get("sync: link messages refused (not the source)", "0"))
        sys.stderr.write("\nimpostor on the operator's link topics: %d messages refused (%s)\n"
                         % (refused, plant.get("sync: last refused publisher")))
        self.assertGreater(refused, 0, "the operator's plant did not refuse the impostor")
        self.assertEqual(plant.get("sync: last refused publisher"), "/impostor")
        for topic in STATE_TOPICS:
            differing = [k for k in range(1, RUN_MS + 1) if first[topic].get(k) != second[topic].get(k)]
            if differing:
                k = differing[0]
                worst = max(abs(a - b) for a, b in zip(first[topic][k], second[topic][k])) \
                    if k in first[topic] and k in second[topic] else float("nan")
                self.fail("%s: %d of %d ticks differ, first at tick %d (max |dq| %.3g)" %
                          (topic, len(differing), RUN_MS, k, worst))

    def test_3_the_nodelets_run_equals_the_whole_system_simulation_at_every_tick(self):
        nodelets, _, _ = self.run_once("first")
        for station, xml in self.urdfs.items():
            with open(os.path.join(self.dir, station + ".urdf"), "w") as f:
                f.write(xml)
        trace = os.path.join(self.dir, "teleop_trace.txt")
        source_dir = subprocess.check_output(["rospack", "find", PKG], text=True).strip()
        subprocess.check_call(
            [program("teleop_trace"), "--source-dir", source_dir, "--urdf-dir", self.dir,
             "--scenario", SCENARIO, "--scenario-start", "%g" % SCENARIO_START_S,
             "--delay-ms", "1", "--ticks", str(RUN_MS), "--output", trace])
        system = {topic: {} for topic in STATE_TOPICS}
        with open(trace) as f:
            for line in f:
                fields = line.split()
                station, side = fields[0].split("/")
                system["/%s/%s/arm_state" % (station, side)][int(fields[1])] = \
                    tuple(float.fromhex(v) for v in fields[2:])
        worst = []
        for topic in STATE_TOPICS:
            differing = [k for k in range(1, RUN_MS + 1)
                         if nodelets[topic].get(k) != system[topic].get(k)]
            if differing:
                k = differing[0]
                a, b = nodelets[topic].get(k), system[topic].get(k)
                gap = max(abs(x - y) for x, y in zip(a, b)) if a and b else float("nan")
                worst.append("%s: %d of %d ticks differ, first at tick %d (max |difference| %.3g)"
                             % (topic, len(differing), RUN_MS, k, gap))
        sys.stderr.write("\nnodelets against TeleopSystem over %d ticks of %s: %s\n"
                         % (RUN_MS, SCENARIO, "; ".join(worst) or "bit-identical"))
        self.assertEqual(worst, [])

    def test_4_stalled_controller_proceeds_after_the_bound_and_says_so(self):
        bound_s = 0.05
        launch = self.launch("stall", ["sync_timeout:=%g" % bound_s])
        try:
            self.assertTrue(self.watch.wait_clock(1000, START_TIMEOUT_S + RUN_TIMEOUT_S))
            # The avatar's left arm controller goes away in the middle of the run.
            subprocess.check_call(["rosnode", "kill", "/avatar/left_arm"],
                                  stdout=subprocess.DEVNULL)
            at_kill = self.watch.clock_ms
            self.assertTrue(self.watch.wait_clock(at_kill + 500, 60.0),
                            "/clock stopped at %d ms after the controller went away (%d ms)" %
                            (self.watch.clock_ms, at_kill))
            time.sleep(2.0)  # the next diagnostics (1 s wall)
            with self.watch.lock:
                avatar = dict(self.watch.diagnostics.get("avatar_plant", {}))
                warnings = list(self.watch.warnings)
        finally:
            stop(launch)
        self.assertGreaterEqual(int(avatar.get("sync: stalled by the left arm controller", 0)), 1,
                                avatar)
        self.assertEqual(avatar.get("sync: stalled by the right arm controller"), "0", avatar)
        self.assertGreaterEqual(int(avatar.get("sync: missed ticks (stalled inputs)", 0)), 1)
        self.assertTrue(any("proceeded after %.0f ms" % (1000 * bound_s) in w for w in warnings),
                        "no stall warning among %d warnings" % len(warnings))


if __name__ == "__main__":
    rostest.rosrun(PKG, "sim_sync", SimSync, sys.argv)
