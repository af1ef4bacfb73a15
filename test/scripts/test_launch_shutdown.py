#!/usr/bin/env python3
"""`roslaunch avatar_telemanip sim.launch` (its defaults: real time, the nodelets' own real-time
threads) stopped as Ctrl-C stops it, CYCLES times in a row: each time the launch ends by itself
after SIGINT, no process of it is left, and no node had to be escalated to SIGTERM or SIGKILL.

Each cycle starts roslaunch (which starts its own master on a free port) in a session of its
own, waits until both stations' arm controllers are up (the master lists the publishers of
/avatar/<side>/feedback and /operator/<side>/telemetry, advertised at the end of each arm
nodelet's start-up) and the teleoperation has run for RUN_S, then sends SIGINT to the session
(a terminal's Ctrl-C reaches roslaunch alone: it starts its nodes in sessions of their own and
stops them itself). Asserted per cycle: roslaunch exits within ESCALATION_S (roslaunch's own
bound, after which it escalates to SIGTERM; its log says so, and that is asserted too), and no
process carrying this cycle's master URI in its environment is left afterwards. The seconds from
SIGINT to exit are reported per cycle (FIGURE), with their maximum against the 5 s goal.

Usage: /usr/bin/python3 test/scripts/test_launch_shutdown.py --junit FILE [--build-dir DIR]
       [--cycles N]
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
import xmlrpc.client

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import (Case, Failed, Processes, devel_env, find_build_dir,  # noqa: E402
                                 free_port, report, require, wait_for)

CYCLES = 10
RUN_S = 3.0          # of teleoperation before the Ctrl-C
START_TIMEOUT_S = 120.0
ESCALATION_S = 15.0  # roslaunch's SIGINT timeout before it escalates to SIGTERM
GOAL_S = 5.0
TOPICS = ["/avatar/right/feedback", "/avatar/left/feedback", "/operator/right/telemetry",
          "/operator/left/telemetry"]


def published(port):
    """The topics with publishers on the master at port (empty while it is not up)."""
    try:
        master = xmlrpc.client.ServerProxy("http://127.0.0.1:%d" % port)
        code, _, state = master.getSystemState("/shutdown_test")
        return {topic for topic, publishers in state[0] if publishers} if code == 1 else set()
    except (OSError, xmlrpc.client.Error):
        return set()


def leftovers(port):
    """Pids of processes whose environment names this cycle's master."""
    needle = ("ROS_MASTER_URI=http://127.0.0.1:%d" % port).encode()
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open("/proc/%s/environ" % entry, "rb") as f:
                if needle in f.read().split(b"\0"):
                    pids.append(int(entry))
        except OSError:
            continue
    return pids


def command_line(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")[:200]
    except OSError:
        return "?"


def cycle(k, build_dir, work, procs, case):
    port = free_port()
    ros_home = os.path.join(work, "ros_home_%d" % k)
    env = devel_env(build_dir, port, ros_home)
    name = "launch_%d" % k
    p = procs.start(name, ["roslaunch", "--disable-title", "-p", str(port), "avatar_telemanip",
                           "sim.launch", "scenario:=free_motion", "output:=log"], env)
    up = wait_for(lambda: set(TOPICS) <= published(port) or p.poll() is not None,
                  START_TIMEOUT_S, 0.2)
    require(p.poll() is None, "cycle %d: roslaunch ended before the stations were up:\n%s"
            % (k, procs.log(name)))
    require(up, "cycle %d: the arm controllers were not up within %.0f s (topics with publishers: "
            "%s)" % (k, START_TIMEOUT_S, sorted(published(port))))
    time.sleep(RUN_S)
    sent = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)
    try:
        p.wait(timeout=ESCALATION_S + 20.0)
    except subprocess.TimeoutExpired:
        pass  # the requirement below says so
    took = time.monotonic() - sent
    ended = p.poll() is not None
    Processes.end(p, 1.0)  # whatever is left of its group
    log = procs.log(name, 200000)
    escalated = [line for line in log.splitlines() if "escalating to SIG" in line]
    wait_for(lambda: not leftovers(port), 2.0, 0.1)  # the last ones may still be exiting
    left = leftovers(port)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    case.note("FIGURE: cycle %d: Ctrl-C to the end of roslaunch %.2f s; %d escalations; %d "
              "processes left" % (k, took, len(escalated), len(left)))
    require(ended, "cycle %d: roslaunch still running %.0f s after SIGINT" % (k, took))
    require(not escalated, "cycle %d: roslaunch escalated: %s" % (k, "; ".join(escalated)))
    require(not left, "cycle %d: processes left after the launch ended: %s"
            % (k, "; ".join("%d %s" % (pid, command_line(pid)) for pid in left)))
    require(took < ESCALATION_S, "cycle %d: %.1f s from SIGINT to the end" % (k, took))
    return took


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--junit", required=True)
    ap.add_argument("--build-dir")
    ap.add_argument("--cycles", type=int, default=CYCLES)
    args = ap.parse_args()
    build_dir = args.build_dir or find_build_dir(args.junit)
    case = Case("ctrl_c_ends_the_launch_and_leaves_nothing")
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="avatar_shutdown_") as work:
        procs = Processes(work)
        times = []
        try:
            for k in range(args.cycles):
                times.append(cycle(k, build_dir, work, procs, case))
            case.note("FIGURE: %d of %d launches ended by Ctrl-C alone; Ctrl-C to the end: "
                      "median %.2f s, max %.2f s (goal %.0f s)"
                      % (len(times), args.cycles, sorted(times)[len(times) // 2], max(times),
                         GOAL_S))
        except Failed as e:
            case.failure = str(e)
        finally:
            procs.stop()
    case.seconds = time.monotonic() - start
    return report(args.junit, "launch_shutdown", [case])


if __name__ == "__main__":
    sys.exit(main())
