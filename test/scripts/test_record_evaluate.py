#!/usr/bin/python3
"""A recorded run evaluated: `sim.launch sync:=true scenario:=free_motion record:=true` writes a
bag; `evaluate_bag` computes the main job's figures from it, and they are those of
`teleop_sim --scenarios free_motion` (the same system, synchronized) within what the bag lost.

The launch runs until the simulated clock passes the task's end (its 4 s start and 20 s of
motion), then gets Ctrl-C (SIGINT), as a person stops it; the bag must then be closed (named
PREFIX_<date>.bag, no .active left). Asserted: per arm, at least 19,900 evaluated ticks of the
20,001, the mean error within 1 % of teleop_sim's, the same latency at the minimum, no stop; the
1 kHz CSV and summary.json written. The recorder runs at SCHED_FIFO beside the stations'
real-time threads (scripts/real_time_prefix.sh); where the machine does not permit it, it drops
messages and the test is skipped, saying so.

    /usr/bin/python3 test/scripts/test_record_evaluate.py --junit FILE [--build-dir DIR]
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import (Processes, devel_env, free_port, run_cases,  # noqa: E402
                                 script_arguments)

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
TASK = "free_motion"
START_S, END_S = 4.0, 24.0  # the launch files' scenario_start; + the task's 20 s
WALL_BOUND_S = 600.0  # the synchronized run's wall time bound (it runs 0.5-3x real time here)
TICKS = 20001  # the task's ticks, both ends included
MIN_TICKS = 19900  # a recorder at SCHED_FIFO took all 20,001 in every run here


def recorder_real_time():
    """True where the launch files' recorder runs at SCHED_FIFO (scripts/real_time_prefix.sh)."""
    return subprocess.run(["chrt", "-f", "78", "true"], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL).returncode == 0


def clock_s(env):
    out = subprocess.run(["rostopic", "echo", "-n1", "/clock/clock/secs"], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                         universal_newlines=True, timeout=30)
    try:
        return float(out.stdout.split()[0])
    except (IndexError, ValueError):
        return -1.0


def check(case, build_dir):
    bin_dir = os.path.join(build_dir, "devel", "lib", "avatar_telemanip")
    with tempfile.TemporaryDirectory() as work:
        port = free_port()
        env = devel_env(build_dir, port, os.path.join(work, "ros"))
        procs = Processes(work)
        prefix = os.path.join(work, "run")
        try:
            launch = procs.start("launch", [
                "roslaunch", "--disable-title", "-p", str(port), "avatar_telemanip", "sim.launch",
                "sync:=true", "scenario:=" + TASK, "record:=true", "bag_prefix:=" + prefix,
                "output:=log"], env)
            deadline = time.time() + WALL_BOUND_S
            t = -1.0
            while time.time() < deadline and launch.poll() is None:
                t = clock_s(env)
                if t >= END_S + 0.5:
                    break
                time.sleep(2.0)
            if t < END_S + 0.5:
                case.failure = "the simulated clock reached %.1f s of %.1f within %.0f s:\n%s" % (
                    t, END_S + 0.5, WALL_BOUND_S, procs.log("launch"))
                return
        finally:
            procs.stop()
        bags = glob.glob(prefix + "_*.bag")
        active = glob.glob(prefix + "_*.bag.active")
        if len(bags) != 1 or active:
            case.failure = "expected one closed bag, found %s (active: %s)" % (bags, active)
            return
        out = os.path.join(work, "eval")
        evaluated = subprocess.run(
            [os.path.join(bin_dir, "evaluate_bag"), bags[0], "--output-dir", out, "--name", TASK,
             "--from-s", str(START_S), "--to-s", str(END_S)], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, universal_newlines=True, timeout=300)
        case.output = evaluated.stdout[-3000:]
        if evaluated.returncode != 0:
            case.failure = "evaluate_bag failed:\n" + evaluated.stdout[-3000:]
            return
        sim_out = os.path.join(work, "sim")
        sim = subprocess.run(
            [os.path.join(bin_dir, "teleop_sim"), "--source-dir", ROOT, "--urdf-dir",
             os.path.join(build_dir, "devel", "share", "avatar_telemanip", "urdf"),
             "--output-dir", sim_out, "--scenarios", TASK, "--no-csv"], env=env,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
            timeout=300)
        if sim.returncode != 0:
            case.failure = "teleop_sim failed:\n" + sim.stdout[-3000:]
            return
        bag = {r["arm"]: r for r in json.load(open(os.path.join(out, "summary.json")))["rows"]}
        ref = {r["arm"]: r for r in json.load(open(os.path.join(sim_out, "summary.json")))["rows"]}
        problems = []
        if not recorder_real_time():
            case.skipped = ("the recorder cannot run at SCHED_FIFO here (chrt -f 78 refused: no "
                            "CAP_SYS_NICE or rtprio limit): beside the real-time stations it drops "
                            "messages, and the bag cannot match teleop_sim to 1 %%; measured: %s" %
                            "; ".join("%s %.3f mm" % (a, bag[a]["mean_error_mm"]) for a in bag))
            return
        if not os.path.getsize(os.path.join(out, TASK + ".csv")):
            problems.append("no 1 kHz CSV")
        for arm in ("left", "right"):
            b, r = bag.get(arm), ref[arm]
            if b is None:
                problems.append("%s: not in the bag's evaluation" % arm)
                continue
            line = "%s: bag %.3f mm, latency %d ms, %d ticks; teleop_sim %.3f mm, %d ms" % (
                arm, b["mean_error_mm"], b["latency_ms"], b["ticks"], r["mean_error_mm"],
                r["latency_ms"])
            case.output += "\n" + line
            print(line)
            if b["ticks"] < MIN_TICKS:
                problems.append("%s: %d ticks evaluated of %d" % (arm, b["ticks"], TICKS))
            if abs(b["mean_error_mm"] - r["mean_error_mm"]) > 0.01 * r["mean_error_mm"]:
                problems.append(line + ": the mean error differs by more than 1 %")
            if b["latency_ms"] != r["latency_ms"]:
                problems.append(line + ": the latency differs")
            if sum(b["stops"]):
                problems.append("%s: stops %s" % (arm, b["stops"]))
        case.failure = "\n".join(problems) if problems else None


def main():
    junit, build_dir = script_arguments(__doc__)
    return run_cases(junit, "record_evaluate",
                     [("a_recorded_run_gives_the_synchronized_figures",
                       lambda case: check(case, build_dir))])


if __name__ == "__main__":
    sys.exit(main())
