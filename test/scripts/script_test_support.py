"""What the script tests share: their JUnit XML (catkin_test_results reads it: one testsuite of
cases, each with a name, a duration, an optional failure text and captured output), the build
folder above the result file, a free port for a test's own ROS master, the devel space's
environment for that master, child processes in their own process groups, a test case with
its notes, and the forward kinematics of a URDF chain."""
import argparse
import math
import os
import signal
import socket
import subprocess
import time
import xml.etree.ElementTree as ET

import numpy as np


def find_build_dir(junit_path):
    d = os.path.dirname(os.path.abspath(junit_path))
    while d != "/":
        if os.path.exists(os.path.join(d, "CMakeCache.txt")):
            return d
        d = os.path.dirname(d)
    raise RuntimeError("no CMakeCache.txt above %s: pass --build-dir" % junit_path)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def write_junit(path, suite_name, cases):
    """cases: objects with name, seconds, failure (text or empty) and output (text or empty),
    and optionally skipped (the reason a case did not run: text or empty)."""
    skipped = [c for c in cases if getattr(c, "skipped", "") and not c.failure]
    suite = ET.Element("testsuite", name=suite_name, tests=str(len(cases)),
                       failures=str(sum(1 for c in cases if c.failure)), errors="0",
                       skipped=str(len(skipped)))
    for c in cases:
        tc = ET.SubElement(suite, "testcase", classname=suite_name, name=c.name,
                           time="%.2f" % c.seconds)
        if c.failure:
            ET.SubElement(tc, "failure", message=c.failure.splitlines()[0][:200]).text = c.failure
        elif c in skipped:
            ET.SubElement(tc, "skipped", message=c.skipped.splitlines()[0][:200]).text = c.skipped
        if c.output:
            ET.SubElement(tc, "system-out").text = c.output
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def devel_env(build_dir, port, ros_home, extra=None):
    """The environment of the build's devel space, with a master on 127.0.0.1:port and ROS_HOME
    (logs included) in ros_home; extra: more variables."""
    setup = os.path.join(build_dir, "devel", "setup.sh")
    if not os.path.exists(setup):
        raise RuntimeError("no devel space: %s is missing (build the package first)" % setup)
    base = {"PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin",
            "HOME": os.environ.get("HOME", "/tmp")}
    out = subprocess.run(["/bin/sh", "-c", '. "$0" && env -0', setup], env=base,
                         stdout=subprocess.PIPE, check=True).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    env.update({
        "ROS_HOME": ros_home,
        "ROS_LOG_DIR": os.path.join(ros_home, "log"),
        "ROS_MASTER_URI": "http://127.0.0.1:%d" % port,
        "ROS_IP": "127.0.0.1",
    })
    env.update(extra or {})
    return env


class Processes:
    """Children in their own process groups, each logging to <work>/<name>.log, ended group by
    group (SIGINT, then SIGKILL)."""

    def __init__(self, work):
        self.work = work
        self.procs = []

    def start(self, name, cmd, env, **kwargs):
        log = open(os.path.join(self.work, name + ".log"), "a")
        kwargs.setdefault("stdout", log)
        p = subprocess.Popen(cmd, env=env, stderr=log, start_new_session=True, **kwargs)
        self.procs.append((name, p))
        return p

    def log(self, name, chars=3000):
        try:
            with open(os.path.join(self.work, name + ".log"), errors="replace") as f:
                return f.read()[-chars:]
        except OSError:
            return ""

    @staticmethod
    def end(p, timeout_s=15.0):
        """Ends p's process group: SIGINT, after timeout_s SIGKILL."""
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        try:  # a finished leader may leave children in its group
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def stop(self):
        for _, p in reversed(self.procs):
            self.end(p)


def script_arguments(doc, needs_build_dir=True):
    """A script test's arguments: --junit FILE (required) and --build-dir DIR (default: the build
    folder above FILE). Returns (junit path, build folder; None when not needs_build_dir)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--junit", required=True)
    if needs_build_dir:
        parser.add_argument("--build-dir")
    args = parser.parse_args()
    if not needs_build_dir:
        return args.junit, None
    return args.junit, args.build_dir or find_build_dir(args.junit)


def run_cases(junit_path, suite_name, named_checks):
    """Runs each (name, check) as a Case: check(case) notes what it saw and sets case.failure;
    an exception it raises is its failure. Writes the JUnit file; the exit status of report()."""
    cases = []
    for name, check in named_checks:
        case = Case(name)
        cases.append(case)
        t0 = time.time()
        try:
            check(case)
        except Exception as e:  # reported as the case's failure
            case.failure = "%s: %s" % (type(e).__name__, e)
        case.seconds = time.time() - t0
    return report(junit_path, suite_name, cases)


def report(junit_path, suite_name, cases):
    """Writes the JUnit file, prints a line per case; the exit status (1 when a case failed)."""
    write_junit(junit_path, suite_name, cases)
    for c in cases:
        print("%s: %s" % (c.name, "FAILED\n" + c.failure if c.failure else "ok"))
    return 1 if any(c.failure for c in cases) else 0


class Case:
    def __init__(self, name):
        self.name = name
        self.failure = None
        self.skipped = ""
        self.seconds = 0.0
        self.output = ""

    def note(self, text):
        print("%s: %s" % (self.name, text), flush=True)
        self.output += text + "\n"


class Failed(Exception):
    pass


def require(condition, text):
    if not condition:
        raise Failed(text)


# ------------------------------------------------------------------ forward kinematics
def _rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _axis_angle(axis, angle):
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k.dot(k)


class Chain:
    """The joints from root_link to tip_link of a URDF: the tip's position in the root frame
    for the 7 arm joints (the chain's revolute joints, in order)."""

    def __init__(self, urdf_xml, root_link, tip_link):
        joints = {}
        for joint in ET.fromstring(urdf_xml).iter("joint"):
            child = joint.find("child").get("link")
            joints[child] = joint
        steps = []
        link = tip_link
        while link != root_link:
            require(link in joints, "no chain from %s to %s in the URDF" % (root_link, tip_link))
            joint = joints[link]
            origin = joint.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None
                                      else "0 0 0").split()]
            t = np.eye(4)
            t[:3, :3] = _rpy(*rpy)
            t[:3, 3] = xyz
            axis = None
            if joint.get("type") != "fixed":
                axis_el = joint.find("axis")
                axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None
                                                    else "1 0 0").split()])
                axis = axis / np.linalg.norm(axis)
            steps.append((t, axis))
            link = joint.find("parent").get("link")
        self.steps = list(reversed(steps))
        require(sum(1 for _, a in self.steps if a is not None) == 7,
                "the chain %s -> %s has not 7 joints" % (root_link, tip_link))

    def position(self, q):
        t = np.eye(4)
        i = 0
        for origin, axis in self.steps:
            t = t.dot(origin)
            if axis is not None:
                r = np.eye(4)
                r[:3, :3] = _axis_angle(axis, q[i])
                t = t.dot(r)
                i += 1
        return t[:3, 3].copy()


def realtime_permitted(priority=80):
    """Whether this process may run a child in a real-time class (root or CAP_SYS_NICE), and
    has the two cores or more that station_scheduling_args() gives the stations one each."""
    if (os.cpu_count() or 1) < 2:
        return False
    try:
        return subprocess.run(["chrt", "-r", str(priority), "true"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0
    except OSError:
        return False


def manager_prefixes(schedule, priority=80):
    """Each station's manager launch-prefix (the whole process in a real-time class, roscpp's
    threads included; the nodelets' own threads then keep that inherited priority): with `rr` or
    `fifo` at priority and a core of its own (the operator's the first, the avatar's the last);
    empty with `default`. test_two_hosts.py runs so: with its recorders taking every 1 kHz topic
    over the veth pair, the stations kept real time only so (with the nodelets raising only their
    1 kHz threads and roscpp's poll thread, the plants' loops fell to 819-933 Hz there)."""
    if schedule not in ("rr", "fifo"):
        return {"operator": "", "avatar": ""}
    last = max(0, (os.cpu_count() or 1) - 1)
    policy = "-r" if schedule == "rr" else "-f"
    return {"operator": "taskset -c 0 chrt %s %d" % (policy, priority),
            "avatar": "taskset -c %d chrt %s %d" % (last, policy, priority)}


def station_scheduling_args(schedule):
    """Each station's launch arguments for its 1 kHz threads, which the nodelets raise themselves
    (config/nodelets/*.yaml, real_time): with `rr` or `fifo` that policy and a core of its own
    (the operator's the first, the avatar's the last), as each station computer runs its loops;
    with `default` Linux's default scheduler (real_time_policy:=other). No launch prefix: one
    would raise roscpp's own threads too."""
    if schedule not in ("rr", "fifo"):
        return {"operator": ["real_time_policy:=other"], "avatar": ["real_time_policy:=other"]}
    last = max(0, (os.cpu_count() or 1) - 1)
    return {"operator": ["real_time_policy:=%s" % schedule, "cpus:=[0]"],
            "avatar": ["real_time_policy:=%s" % schedule, "cpus:=[%d]" % last]}


def wait_for(predicate, timeout_s, period_s=0.02):
    """predicate()'s first true value within timeout_s (polled every period_s), else its last."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()
