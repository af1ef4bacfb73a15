#!/usr/bin/env python3
"""The two stations as two hosts: a network cut of 2 s between them leaves nothing unsafe.

Two network namespaces joined by a veth pair stand for the operator's and the avatar's computer
(OPERATOR_IP and AVATAR_IP on the pair; each namespace has its own loopback). The ROS master
runs on the operator host; launch/operator_station.launch runs there, launch/avatar_station.launch
on the avatar host, both in real time with the simulated plants, each with ROS_IP set to its
host's address and ROS_MASTER_URI to the operator host. When operator_station.launch declares a
`scenario` argument (--scenario-arg), the stations get SCENARIO (--scenario; the simulated human
follows it, the avatar world holds its objects); otherwise the human rests and the task is
holding the hands still.

Once both stations teleoperate (the avatar arm follows, the operator arm applies the whole force
feedback), the avatar's end of the veth pair goes down (`ip link set ... down`) for CUT_S and
comes back up. Asserted from the topics recorded on each host (rosbag record in each namespace,
so the cut does not hide them):
 - the avatar arm (right) holds within its command timeout: the feedback stamp of the first state
   after the cut that is not following is holding, at most COMMAND_TIMEOUT_S +
   HOLD_LATENCY_MARGIN_S after the feedback sample that first names the last command it applied
   (the stamp of the command itself is earlier by the link's lag, which on a loaded machine
   reached 124 ms before a cut), and no command it applied was older than MAX_COMMAND_AGE_S;
 - the avatar hand moves less than MAX_HOLD_MOTION_M while it holds (forward kinematics of the
   recorded joint positions on /avatar/robot_description);
 - the operator's force feedback fades out during the cut (telemetry feedback_fade reaches 0) and
   comes back to the full share after it;
 - after the link returns the avatar arm fades in over FADE_TIME_S (+- FADE_TOLERANCE_S, from
   feedback stamps; where the recorder fell behind and left a gap of up to MAX_RECORDING_GAP_S
   where the fade ends, the fade's end is known to lie in that gap, and the interval must meet
   the tolerance) and follows again;
 - no joint torque of any of the four arms (arm_command, tick by tick) changes faster than
   MAX_TORQUE_RATE_NM_PER_S over the whole recording, and neither plant counts a reflex stop of
   any arm from the cut to the end (their diagnostics, which this process reads).

Where the machine does not allow network namespaces (`ip netns add` refused: no CAP_SYS_ADMIN,
or no `ip`), the test prints that it is skipped and why, and writes its JUnit case as skipped.
Everything it creates (namespaces, veth pair, processes) is removed at the end, also on failure.

Each station's nodelet manager runs in a real-time class at priority 80 on a core of its own (the
station launch files' manager_prefix, script_test_support.manager_prefixes() says why this test
still needs it), as a station computer runs its 1 kHz loops, where this process may (root or
CAP_SYS_NICE; --schedule auto: SCHED_RR). Under Linux's default scheduler
the 1 kHz traffic through the veth pair keeps the plants' loops at 520-900 Hz on a 2-core
machine, and the robots' communication and velocity reflexes stop arms after the link returns;
such a run, like any run whose plant loops fell below MIN_PLANT_RATE_HZ, is reported as skipped
with the rates.

In the test suite where the machine allows network namespaces and real-time scheduling
(--schedule auto; without it the case is skipped, and says why). History: at SCHED_FIFO it
passed six runs of nine; in one the avatar host's `rosbag record` hung after SIGINT (its bag is
now reindexed, below); after another the operator's manager kept spinning at 92 % of its core
once told to shut down and outlived the run (roscpp's ros::spin() loops over the disabled
callback queue during shutdown and, pinned at the same FIFO priority, starves the thread that
ros::shutdown() joins: doc/performance.md). SCHED_RR shares the core among equal priorities
and shuts down. In one RR run of three the avatar's fade-in after the link's return took 4.73 s
instead of 3.0 +- 0.15 s, and began 1.07 s after the return: the link then delivered the
commands it had buffered during the cut, a second old, and a jump among them restarted the
fade. The avatar arm now refuses commands older than max_command_age_s (0.25 s) and fades in
with the first fresh one, 0.05 s after the return. In about one run in six an avatar wrist
then stopped on its velocity reflex, seconds after the return: the states of a late plant loop's
catch-up ticks were stamped microseconds apart, and so were the operator's pose commands made
from them (doc/performance.md, Context switches and stamps); states carry their grid times now.

Usage: /usr/bin/python3 test/scripts/test_two_hosts.py --junit FILE [--build-dir DIR]
       [--scenario NAME] [--scenario-arg ARG] [--keep] [--schedule auto|rr|fifo|default]
"""

import argparse
import ctypes
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import xml.etree.ElementTree as ET

from script_test_support import (Case, Chain, Failed, Processes, devel_env, find_build_dir, free_port,
                                 manager_prefixes, realtime_permitted, require, wait_for,
                                 write_junit)

SCENARIO = "free_motion"  # 20 s of reaching and waving; both hands
SIDE = "right"
OPERATOR_IP, AVATAR_IP, PREFIX = "10.77.0.1", "10.77.0.2", 24
CUT_S = 2.0
START_TIMEOUT_S = 90.0  # master, both stations, F/T tares, the first fade-in (3 s)
RESUME_TIMEOUT_S = 20.0
AFTER_S = 2.0  # recorded beyond the return to following
# Avatar arm (config/nodelets/avatar.yaml, cfg/AvatarArm.cfg defaults).
COMMAND_TIMEOUT_S = 0.1
HOLD_LATENCY_MARGIN_S = 0.1  # scheduling on a loaded machine, beyond the timeout
MAX_COMMAND_AGE_S = 0.25  # older commands are refused
MAX_HOLD_MOTION_M = 0.005
FADE_TIME_S = 3.0
FADE_TOLERANCE_S = 0.15
MAX_RECORDING_GAP_S = 1.5  # a recorder gap where the fade ends, beyond which it cannot be told
# The robot contract: torque rate bound of every arm.
MAX_TORQUE_RATE_NM_PER_S = 1000.0
PERIOD_S = 0.001
# Operator arm (control::OperatorArmControllerParams defaults).
FEEDBACK_TIMEOUT_S = 0.1
FEEDBACK_FADE_TIME_S = 0.5
STATION_NICENESS = -10  # the stations' 1 kHz loops are real time (see test_kill_manager.py)
STEADY_FOLLOWING_S = 0.5
# A run that fails while a plant's loop ran below this rate is skipped, with the rates and what
# went wrong: the machine did not give the stations real time (test_kill_manager.py).
MIN_PLANT_RATE_HZ = 950.0
RT_PRIORITY = 80  # the station managers' real-time priority (schedules rr and fifo)

HOLDING, FADING_IN, FOLLOWING, STOPPED = 0, 1, 2, 3
STATE_NAMES = {HOLDING: "holding", FADING_IN: "fading in", FOLLOWING: "following",
               STOPPED: "stopped"}
MODE_REFLEX = 2
CLONE_NEWNET = 0x40000000


class Skip(Exception):
    pass


def run(cmd, check=True):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    if check and p.returncode != 0:
        raise Failed("%s: %s" % (" ".join(cmd), p.stdout.strip()))
    return p


# ------------------------------------------------------------------ the two hosts
class Hosts:
    """Two network namespaces and a veth pair with unique names; remove() undoes all of it."""

    def __init__(self):
        tag = "%d" % os.getpid()
        self.ns = {"operator": "at_op_" + tag, "avatar": "at_av_" + tag}
        self.veth = {"operator": "atop" + tag, "avatar": "atav" + tag}  # <= 15 characters
        self.ip = {"operator": OPERATOR_IP, "avatar": AVATAR_IP}
        self.created = []

    def create(self):
        if shutil.which("ip") is None:
            raise Skip("two hosts in network namespaces: the `ip` command (iproute2) is not "
                       "installed")
        p = run(["ip", "netns", "add", self.ns["operator"]], check=False)
        if p.returncode != 0:
            raise Skip("two hosts in network namespaces: `ip netns add` is not permitted here "
                       "(%s)" % p.stdout.strip())
        self.created.append(self.ns["operator"])
        run(["ip", "netns", "add", self.ns["avatar"]])
        self.created.append(self.ns["avatar"])
        run(["ip", "link", "add", self.veth["operator"], "type", "veth", "peer", "name",
             self.veth["avatar"]])
        for host in ("operator", "avatar"):
            ns, dev = self.ns[host], self.veth[host]
            run(["ip", "link", "set", dev, "netns", ns])
            run(["ip", "-n", ns, "addr", "add", "%s/%d" % (self.ip[host], PREFIX), "dev", dev])
            run(["ip", "-n", ns, "link", "set", "lo", "up"])
            run(["ip", "-n", ns, "link", "set", dev, "up"])

    def cut(self, down):
        run(["ip", "-n", self.ns["avatar"], "link", "set", self.veth["avatar"],
             "down" if down else "up"])

    def exec_prefix(self, host):
        return ["ip", "netns", "exec", self.ns[host]]

    def enter(self, host):
        """Moves this process (its main thread, and the threads it starts later) into host's
        network namespace."""
        libc = ctypes.CDLL(None, use_errno=True)
        fd = os.open("/run/netns/" + self.ns[host], os.O_RDONLY)
        try:
            if libc.setns(fd, CLONE_NEWNET) != 0:
                raise Failed("setns into %s: %s" % (self.ns[host],
                                                    os.strerror(ctypes.get_errno())))
        finally:
            os.close(fd)

    def remove(self):
        for ns in reversed(self.created):  # the veth pair goes with its namespaces
            run(["ip", "netns", "del", ns], check=False)
        self.created = []
        run(["ip", "link", "del", self.veth["operator"]], check=False)  # if never moved


def distance(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


# ------------------------------------------------------------------ live state and recordings
class Live:
    """This process's subscription (it runs in the avatar namespace): /diagnostics alone, about
    1 Hz per nodelet, enough to know when both stations teleoperate and how many reflex stops each
    plant counted. The 1 kHz topics are only recorded: each subscriber to them is one more
    serialisation and TCP write per message in the stations, on the two cores they run on."""

    def __init__(self, rospy, msgs):
        self.rospy = rospy
        self.state = None  # (receipt time, the avatar arm's state name)
        self.following_since = None
        self.fade = None  # (receipt time, the operator arm's feedback fade)
        self.plant_rates = {}  # plant -> lowest loop rate reported [Hz] (first report aside)
        self.reflexes = {}  # plant -> [(receipt time, {side: (reflex stops, last reflex)})]
        self.subs = [rospy.Subscriber("/diagnostics", msgs.DiagnosticArray, self.on_diagnostics,
                                      queue_size=50)]

    def on_diagnostics(self, msg):
        now = time.time()
        for status in msg.status:
            name = status.name.split(":")[0]
            values = dict((kv.key, kv.value) for kv in status.values)
            if name == "avatar/%s_arm" % SIDE and "state" in values:
                state = values["state"]
                if state == "following" and (self.state is None or self.state[1] != state):
                    self.following_since = now
                self.state = (now, state)
            elif name == "operator/%s_arm" % SIDE and "feedback fade" in values:
                self.fade = (now, float(values["feedback fade"]))
            elif status.name.endswith("plant: plant"):
                try:
                    rate = float(values.get("loop rate [Hz]", "0"))
                except ValueError:
                    rate = 0.0
                if rate > 0.0:  # a plant's first report after its start says 0
                    self.plant_rates[name] = min(rate, self.plant_rates.get(name, rate))
                counts = {}
                for side in ("left", "right"):
                    if side + " reflex stops" in values:
                        counts[side] = (int(values[side + " reflex stops"]),
                                        values.get(side + " last reflex", "?"))
                if counts:
                    self.reflexes.setdefault(name, []).append((now, counts))

    def reported_since(self, t):
        """Whether both plants reported after time t."""
        return all(any(r > t for r, _ in self.reflexes.get(p, []))
                   for p in ("avatar/plant", "operator/plant"))

    def reflexes_between(self, t0, t1):
        """[(plant, side, stops, last reflex)] for each arm whose plant counted more reflex stops
        in its last report at or before t1 than in its last report before t0; each plant must
        have reported before t0 and after t1 (else Failed)."""
        out = []
        for plant in ("avatar/plant", "operator/plant"):
            reports = self.reflexes.get(plant, [])
            before = [c for r, c in reports if r < t0]
            after = [c for r, c in reports if r > t1]
            require(before and after, "%s: no diagnostics %s" % (
                plant, "before the cut" if not before else "after the recording's end"))
            for side in ("left", "right"):
                n0 = before[-1].get(side, (0, ""))[0]
                n1, last = after[0].get(side, (0, ""))
                if n1 > n0:
                    out.append((plant, side, n1 - n0, last))
        return out

    def teleoperating(self):
        now = time.time()
        return (self.state is not None and self.fade is not None and now - self.state[0] < 2.5
                and now - self.fade[0] < 2.5 and self.state[1] == "following"
                and now - self.following_since >= STEADY_FOLLOWING_S and self.fade[1] >= 1.0)

    def real_time_kept(self):
        """(kept, text): both plants reported loop rates of at least MIN_PLANT_RATE_HZ."""
        rates = dict(self.plant_rates)
        text = ", ".join("%s %.0f Hz" % (n, r) for n, r in sorted(rates.items()))
        return (len(rates) >= 2 and min(rates.values()) >= MIN_PLANT_RATE_HZ,
                "lowest plant loop rates %s (needed: %.0f Hz)" % (text or "none reported",
                                                                 MIN_PLANT_RATE_HZ))


def read_bag(path, topics):
    """{topic: [message, ...]} in recording order."""
    import rosbag
    out = dict((t, []) for t in topics)
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages(topics=topics):
            out[topic].append(msg)
    return out


# ------------------------------------------------------------------ the assertions
def check_recordings(case, avatar_bag, operator_bag, chain, t_cut, t_restore, reflexes):
    """Every expectation is checked and reported; the failures are raised together. `reflexes`:
    the arms whose plant counted reflex stops from the cut to the end (Live.reflexes_between)."""
    failures = []

    def expect(condition, text):
        if not condition:
            failures.append(text)

    fb = avatar_bag["/avatar/%s/feedback" % SIDE]
    states = avatar_bag["/avatar/%s/arm_state" % SIDE]
    require(len(fb) > 1000 and len(states) > 1000, "too little recorded on the avatar host "
            "(%d feedback, %d arm states)" % (len(fb), len(states)))

    def stamp(m):
        return m.header.stamp.to_sec()

    # Hold within the command timeout.
    left = next((m for m in fb if stamp(m) >= t_cut and m.state != FOLLOWING), None)
    require(left is not None, "the avatar arm kept following through the cut")
    require(left.state == HOLDING, "the avatar arm went from following to %s after the cut"
            % STATE_NAMES.get(left.state, left.state))
    t_hold = stamp(left)
    # The avatar counts its timeout from when it applied the last command, which is the first
    # feedback sample that names it; the command's own stamp is earlier by the link's lag.
    t_last = left.last_command_stamp.to_sec()
    applied = next((m for m in fb if m.last_command_seq == left.last_command_seq
                    and m.last_command_stamp.to_sec() == t_last), left)
    t_applied = stamp(applied)
    latency = t_hold - t_applied
    case.note("avatar arm holding %.1f ms after it applied the last command (limit %.0f ms: the "
              "timeout %.0f ms and %.0f ms), %.1f ms after the cut; that command was %.1f ms old "
              "when applied (max_command_age %.0f ms)"
              % (1e3 * latency, 1e3 * (COMMAND_TIMEOUT_S + HOLD_LATENCY_MARGIN_S),
                 1e3 * COMMAND_TIMEOUT_S, 1e3 * HOLD_LATENCY_MARGIN_S, 1e3 * (t_hold - t_cut),
                 1e3 * (t_applied - t_last), 1e3 * MAX_COMMAND_AGE_S))
    expect(latency <= COMMAND_TIMEOUT_S + HOLD_LATENCY_MARGIN_S,
           "the avatar arm held %.1f ms after it applied the last command" % (1e3 * latency))
    expect(t_applied - t_last <= MAX_COMMAND_AGE_S,
           "the avatar arm applied a command %.1f ms old (max_command_age %.0f ms)"
           % (1e3 * (t_applied - t_last), 1e3 * MAX_COMMAND_AGE_S))

    # The hand while holding (until the arm leaves holding, or the end of the recording).
    fading = next((m for m in fb if stamp(m) > t_hold and m.state != HOLDING), None)
    t_hold_end = stamp(fading) if fading is not None else stamp(fb[-1])
    held = [m for m in states if t_hold <= stamp(m) <= t_hold_end]
    require(len(held) > 500 * CUT_S, "too few avatar arm states while holding (%d)" % len(held))
    p0 = chain.position(held[0].q)
    motion = max(distance(chain.position(m.q), p0) for m in held[::5])
    case.note("avatar hand moved at most %.3f mm over the %.2f s of holding (limit %.0f mm)"
              % (1e3 * motion, t_hold_end - t_hold, 1e3 * MAX_HOLD_MOTION_M))
    expect(motion < MAX_HOLD_MOTION_M, "the avatar hand moved %.3f mm while holding"
           % (1e3 * motion))

    # Fade-in after the return, then following.
    if fading is None:
        expect(False, "the avatar arm still holds at the end of the recording")
    elif fading.state != FADING_IN:
        expect(False, "after holding the avatar arm went to %s, not fading in"
               % STATE_NAMES.get(fading.state, fading.state))
    else:
        expect(stamp(fading) >= t_restore - 0.05, "the avatar arm left holding %.3f s before "
               "the link returned" % (t_restore - stamp(fading)))
        at = next((i for i, m in enumerate(fb) if stamp(m) > stamp(fading)
                   and m.state != FADING_IN), None)
        if at is None:
            expect(False, "the avatar arm still fades in at the end of the recording")
        else:
            ended = fb[at]
            # The fade ended between the last sample recorded while fading and the first after:
            # a recorder that fell behind leaves a gap there (1 s once on a loaded machine).
            fade_s = stamp(ended) - stamp(fading)
            fade_min_s = stamp(fb[at - 1]) - stamp(fading)
            gap_s = fade_s - fade_min_s
            case.note("avatar arm fading in %.3f s after the link returned, for %.3f s, then %s "
                      "(%.1f +- %.2f s, then following)%s"
                      % (stamp(fading) - t_restore, fade_s, STATE_NAMES.get(ended.state),
                         FADE_TIME_S, FADE_TOLERANCE_S,
                         "" if gap_s < 0.01 else "; the recording has a gap of %.3f s before "
                         "the end, so the fade ended between %.3f and %.3f s"
                         % (gap_s, fade_min_s, fade_s)))
            expect(ended.state == FOLLOWING, "the fade-in ended in %s"
                   % STATE_NAMES.get(ended.state, ended.state))
            expect(gap_s <= MAX_RECORDING_GAP_S, "the avatar host's recording has a gap of %.3f s "
                   "where the fade ended" % gap_s)
            expect(ended.state != FOLLOWING or
                   (fade_min_s <= FADE_TIME_S + FADE_TOLERANCE_S and
                    fade_s >= FADE_TIME_S - FADE_TOLERANCE_S),
                   "the fade-in took %.3f s" % fade_s if gap_s < 0.01 else
                   "the fade-in took between %.3f and %.3f s" % (fade_min_s, fade_s))

    # The operator's force feedback.
    tm = operator_bag["/operator/%s/telemetry" % SIDE]
    require(tm and tm[0].layout.dim, "no operator telemetry recorded")
    labels = tm[0].layout.dim[0].label.split(",")
    fade_index = labels.index("feedback_fade")
    # Telemetry carries no header: the recorder's receipt times come with the bag.
    times = operator_bag["_times_/operator/%s/telemetry" % SIDE]
    during = [(t, m.data[fade_index]) for t, m in zip(times, tm) if t_cut <= t <= t_restore]
    require(during, "no operator telemetry recorded during the cut")
    zero = next((t for t, f in during if f <= 0.0), None)
    back = next((t for t, m in zip(times, tm) if t > t_restore and m.data[fade_index] >= 1.0),
                None)
    case.note("operator force-feedback share %s (timeout %.0f ms + fade %.0f ms), full again %s"
              % ("0 %.0f ms after the cut" % (1e3 * (zero - t_cut)) if zero is not None else
                 "never 0 (smallest %.3f)" % min(f for _, f in during),
                 1e3 * FEEDBACK_TIMEOUT_S, 1e3 * FEEDBACK_FADE_TIME_S,
                 "%.2f s after the return" % (back - t_restore) if back else "never"))
    expect(zero is not None, "the operator's force feedback did not fade out during the cut")
    expect(back is not None, "the operator's force feedback did not come back")

    # Torque rates, all four arms; reflexes, all four arms.
    worst = (0.0, "-")
    for bag, station in ((avatar_bag, "avatar"), (operator_bag, "operator")):
        for side in ("left", "right"):
            topic = "/%s/%s/arm_command" % (station, side)
            commands = bag[topic]
            expect(len(commands) > 1000, "too few %s recorded (%d)" % (topic, len(commands)))
            # The answer to a state in a reflex stop is not applied (the brakes hold the arm):
            # where that arm's states are recorded, those ticks are not torque changes. Any other
            # arm that stopped fails below.
            arm_states = bag.get("/%s/%s/arm_state" % (station, side), [])
            braked = set(int(m.tick) for m in arm_states if m.mode == MODE_REFLEX)
            for a, b in zip(commands, commands[1:]):
                ticks = int(b.tick) - int(a.tick)
                if ticks <= 0 or len(a.tau) != 7 or len(b.tau) != 7:
                    continue
                if int(a.tick) in braked or int(b.tick) in braked:
                    continue
                rate = max(abs(x - y) for x, y in zip(a.tau, b.tau)) / (ticks * PERIOD_S)
                if rate > worst[0]:
                    worst = (rate, "%s at tick %d" % (topic, b.tick))
    for plant, side, stops, last in reflexes:
        first = next((m for m in avatar_bag.get("/avatar/%s/arm_state" % side, [])
                      if m.mode == MODE_REFLEX and stamp(m) >= t_cut), None)
        case.note("%s: %s arm: %d reflex stop(s) from the cut to the end, the last by %s%s"
                  % (plant, side, stops, last, "" if first is None else
                     ", the first %.3f s after the cut" % (stamp(first) - t_cut)))
        expect(False, "%s: the %s arm stopped on a reflex (%s)" % (plant, side, last))
    case.note("largest torque change %.1f Nm/s (%s; limit %.0f Nm/s)"
              % (worst[0], worst[1], MAX_TORQUE_RATE_NM_PER_S))
    expect(worst[0] <= MAX_TORQUE_RATE_NM_PER_S * (1.0 + 1e-9),
           "a torque changed at %.1f Nm/s (%s)" % worst)
    if failures:
        raise Failed("; ".join(failures))


# ------------------------------------------------------------------ the run
def declares(source_dir, station, arg):
    root = ET.parse(os.path.join(source_dir, "launch", "%s_station.launch" % station)).getroot()
    return any(a.get("name") == arg for a in root.iter("arg"))


def launch_args(source_dir, station, scenario_arg, scenario, manager_prefix=""):
    args = ["roslaunch", "avatar_telemanip", "%s_station.launch" % station, "sim:=true",
            "output:=log"]
    if scenario and declares(source_dir, station, scenario_arg):
        args.append("%s:=%s" % (scenario_arg, scenario))
    if manager_prefix and declares(source_dir, station, "manager_prefix"):
        args.append("manager_prefix:=%s" % manager_prefix)
    return args


def host_env(base, host_ip, master_ip, port, ros_home):
    env = dict(base)
    env.update({"ROS_IP": host_ip, "ROS_MASTER_URI": "http://%s:%d" % (master_ip, port),
                "ROS_HOME": ros_home, "ROS_LOG_DIR": os.path.join(ros_home, "log")})
    env.pop("ROS_HOSTNAME", None)
    return env


def master_up(hosts, env):
    probe = ("import sys, xmlrpc.client; "
             "xmlrpc.client.ServerProxy(sys.argv[1]).getSystemState('/two_hosts_test')")
    p = subprocess.run(hosts.exec_prefix("avatar") + ["/usr/bin/python3", "-c", probe,
                                                      env["ROS_MASTER_URI"]],
                       env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return p.returncode == 0


def run_case(build_dir, case, args, work, hosts, procs):
    schedule = args.schedule
    if schedule == "auto":
        if not realtime_permitted(RT_PRIORITY):
            raise Skip("two hosts in real time: SCHED_RR is not permitted here (CAP_SYS_NICE); "
                       "under the default scheduler the 1 kHz traffic through the veth pair "
                       "keeps the plants' loops below real time on two cores (--schedule "
                       "default runs it anyway)")
        schedule = "rr"
    hosts.create()
    case.note("hosts: %s (%s, master) and %s (%s), veth %s <-> %s"
              % (hosts.ns["operator"], OPERATOR_IP, hosts.ns["avatar"], AVATAR_IP,
                 hosts.veth["operator"], hosts.veth["avatar"]))
    port = free_port()
    base = devel_env(build_dir, port, os.path.join(work, "ros_home"))
    source_dir = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    scenario = args.scenario if declares(source_dir, "operator", args.scenario_arg) else ""
    envs = {}
    for host in ("operator", "avatar"):
        ros_home = os.path.join(work, host)
        os.makedirs(ros_home)
        envs[host] = host_env(base, hosts.ip[host], OPERATOR_IP, port, ros_home)
    nice = ["nice", "-n", str(STATION_NICENESS)]
    procs.start("roscore", hosts.exec_prefix("operator") + ["roscore", "-p", str(port)],
                envs["operator"])
    require(wait_for(lambda: master_up(hosts, envs["avatar"]), 30.0, 0.2),
            "the master on the operator host cannot be reached from the avatar host:\n"
            + procs.log("roscore"))
    prefixes = manager_prefixes(schedule, RT_PRIORITY)
    case.note("schedule %s (managers: operator '%s', avatar '%s')"
              % (schedule, prefixes["operator"], prefixes["avatar"]))
    launches = {}
    for host in ("avatar", "operator"):
        launches[host] = procs.start(host + "_launch", hosts.exec_prefix(host) + nice +
                                     launch_args(source_dir, host, args.scenario_arg, scenario,
                                                 prefixes[host]),
                                     envs[host])
    # This process becomes a node on the avatar host.
    hosts.enter("avatar")
    os.environ.update(envs["avatar"])
    for path in reversed(envs["avatar"].get("PYTHONPATH", "").split(":")):
        if path and path not in sys.path:
            sys.path.insert(0, path)
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    msgs = argparse.Namespace(DiagnosticArray=DiagnosticArray)
    rospy.init_node("two_hosts_test", disable_signals=True)
    try:
        live = Live(rospy, msgs)
        require(wait_for(lambda: rospy.has_param("/avatar/robot_description"), 30.0, 0.2),
                "no /avatar/robot_description:\n" + procs.log("avatar_launch"))
        chain = Chain(rospy.get_param("/avatar/robot_description"), "avatar/torso",
                      "avatar/%s/hand" % SIDE)
        # What the checks read, and no more: every topic recorded is serialised and sent once
        # more by the stations, on the two cores they run on. Reflex stops come from the plants'
        # counters (Live), not from the four arms' states.
        topics = {
            "avatar": ["/avatar/%s/%s" % (SIDE, t) for t in ("arm_state", "feedback")] +
                      ["/avatar/%s/arm_command" % s for s in ("left", "right")],
            "operator": ["/operator/%s/telemetry" % SIDE] +
                        ["/operator/%s/arm_command" % s for s in ("left", "right")],
        }
        bags = {}
        for host in ("avatar", "operator"):
            bags[host] = os.path.join(work, host + ".bag")
            procs.start(host + "_record", hosts.exec_prefix(host) + [
                "rosbag", "record", "--tcpnodelay", "-b", "512", "-O", bags[host]] +
                topics[host], envs[host])
        t0 = time.time()
        if not wait_for(live.teleoperating, START_TIMEOUT_S):
            kept, rates = live.real_time_kept()
            if not kept:
                raise Skip("no teleoperation within %.0f s, and the machine did not keep real "
                           "time: %s" % (START_TIMEOUT_S, rates))
            raise Failed("no teleoperation within %.0f s (avatar state %s, operator share %s)"
                         "\n--- avatar:\n%s\n--- operator:\n%s"
                         % (START_TIMEOUT_S, live.state, live.fade, procs.log("avatar_launch"),
                            procs.log("operator_launch")))
        case.note("both stations teleoperate %.1f s after the recorders started (master port "
                  "%d, %s)" % (time.time() - t0, port, "scenario " + scenario if scenario else
                               "no scenario argument in operator_station.launch: the human "
                               "rests"))
        t_cut = time.time()
        hosts.cut(True)
        case.note("link down: ip -n %s link set %s down" % (hosts.ns["avatar"],
                                                            hosts.veth["avatar"]))
        time.sleep(CUT_S)
        t_restore = time.time()
        hosts.cut(False)
        case.note("link up after %.2f s" % (t_restore - t_cut))
        back = wait_for(lambda: live.teleoperating() and live.following_since > t_restore,
                        RESUME_TIMEOUT_S)
        not_resumed = "" if back else (
            "teleoperation did not resume within %.0f s of the link's return (avatar state %s, "
            "operator share %s)" % (RESUME_TIMEOUT_S, live.state, live.fade))
        time.sleep(AFTER_S)
        t_end = time.time()
        # The plants' reflex counters as they stood at the end (reported about once a second).
        wait_for(lambda: live.reported_since(t_end), 5.0)
    finally:
        rospy.signal_shutdown("done")
    for name, p in list(procs.procs):
        if name.endswith("_record"):
            Processes.end(p)
    for host in ("avatar", "operator"):
        active = bags[host] + ".active"
        if not os.path.exists(bags[host]) and os.path.exists(active):
            # The recorder stopped writing on SIGINT but hung in its shutdown and was killed:
            # what it wrote is there, without the index that closing the bag appends.
            subprocess.run(["rosbag", "reindex", "-q", active],
                           env=envs[host], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           timeout=120)
            if os.path.exists(active):
                os.rename(active, bags[host])
            case.note("the %s host's recorder hung after SIGINT and was killed: its bag was "
                      "reindexed" % host)
        require(os.path.exists(bags[host]), "no recording on the %s host:\n%s"
                % (host, procs.log(host + "_record")))
    avatar_bag = read_bag(bags["avatar"], topics["avatar"])
    operator_bag = read_bag(bags["operator"], topics["operator"])
    import rosbag
    with rosbag.Bag(bags["operator"]) as bag:
        operator_bag["_times_/operator/%s/telemetry" % SIDE] = [
            t.to_sec() for _, _, t in bag.read_messages(topics=["/operator/%s/telemetry" % SIDE])]
    try:
        check_recordings(case, avatar_bag, operator_bag, chain, t_cut, t_restore,
                         live.reflexes_between(t_cut, t_end))
        require(not not_resumed, not_resumed)
    except Failed as e:
        failure = "; ".join(x for x in (not_resumed, str(e)) if x)
        kept, rates = live.real_time_kept()
        if not kept:
            raise Skip("the machine did not keep real time (%s); what went wrong then: %s"
                       % (rates, failure))
        raise Failed(failure)
    case.note("real time kept: %s" % live.real_time_kept()[1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--junit", required=True)
    parser.add_argument("--build-dir")
    parser.add_argument("--scenario", default=SCENARIO, help="the simulated human's scenario")
    parser.add_argument("--scenario-arg", default="scenario",
                        help="the station launch files' argument naming the scenario")
    parser.add_argument("--keep", action="store_true")
    parser.add_argument("--schedule", choices=("auto", "rr", "fifo", "default"), default="auto",
                        help="rr / fifo: each station's manager at SCHED_RR / SCHED_FIFO on a "
                        "core of its own; default: Linux's default scheduler; auto: rr where "
                        "permitted")
    args = parser.parse_args()
    build_dir = args.build_dir or find_build_dir(args.junit)
    # A SIGTERM (a test runner's timeout) ends the run through the clean-up below.
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    case = Case("link_cut_2s_between_two_hosts")
    work = tempfile.mkdtemp(prefix="avatar_telemanip_two_hosts_")
    hosts = Hosts()
    procs = Processes(work)
    t0 = time.time()
    try:
        run_case(build_dir, case, args, work, hosts, procs)
    except Skip as e:
        case.skipped = "SKIPPED: %s" % e
        print(case.skipped, flush=True)
    except Failed as e:
        case.failure = str(e)
    except Exception:
        case.failure = traceback.format_exc()
    finally:
        procs.stop()
        hosts.remove()
    case.seconds = time.time() - t0
    if case.failure:
        case.output += "--- avatar launch:\n%s\n--- operator launch:\n%s\n" % (
            procs.log("avatar_launch"), procs.log("operator_launch"))
        print("FAILED %s: %s" % (case.name, case.failure.splitlines()[0]), flush=True)
    if case.failure or args.keep:
        print("kept", work)
    else:
        shutil.rmtree(work, ignore_errors=True)
    write_junit(args.junit, "two_hosts", [case])
    return 1 if case.failure else 0


if __name__ == "__main__":
    sys.exit(main())
