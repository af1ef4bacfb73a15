"""What the script tests share: their JUnit XML (catkin_test_results reads it: one testsuite of
cases, each with a name, a duration, an optional failure text and captured output), the build
folder above the result file, a free port for a test's own ROS master, the devel space's
environment for that master, and child processes in their own process groups."""
import os
import signal
import socket
import subprocess
import xml.etree.ElementTree as ET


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
