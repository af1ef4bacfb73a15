#!/usr/bin/python3
"""scripts/sweep.py: a sweep file is checked, expanded, run here and as a Slurm job array, and
the merged table does not depend on where the runs ran.

  - a bad sweep file is refused with exit status 2 and a message naming the key at fault
    (unknown keys, empty or mistyped axes, unknown tasks and flags, Slurm resources);
  - expand writes one line per axis point and task (config/sweeps/presets_delays.yaml: 2 x 4 x
    3 = 24), in the same order and the same bytes each time;
  - the local runner runs config/sweeps/smoke.yaml (4 runs of the real teleop_sim, 2 at a
    time), a second `run` runs nothing, a sweep with an invalid value (delay-ms -5, which
    teleop_sim refuses) reuses the 4 runs, reports its failed lines by number with the command
    and teleop_sim's complaint, `--only` reruns exactly the lines named, and a run whose
    summary.json is gone is run again alone;
  - a one-node Slurm cluster started here (munged, slurmctld and slurmd from a slurm.conf in
    the test's folder, on free ports) runs smoke.yaml as a job array (`submit --wait`), and
    its merged.csv and merged.md are byte-identical to the local runner's.
The Slurm case is skipped only when the daemons cannot start here (slurm-wlm or munge not
installed, not root, or a daemon exits), saying which and why. The daemons are stopped by
their process ids at the end, also on failure.

    /usr/bin/python3 test/scripts/test_sweep.py --junit FILE [--build-dir DIR] [--keep DIR]

The one-node cluster alone (e.g. to submit a whole sweep to it by hand):

    /usr/bin/python3 test/scripts/test_sweep.py --start-cluster DIR   # prints SLURM_CONF=...
    /usr/bin/python3 test/scripts/test_sweep.py --stop-cluster DIR
"""
import argparse
import csv
import json
import os
import pwd
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import find_build_dir, free_port, require, run_cases  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SWEEP = os.path.join(ROOT, "scripts", "sweep.py")
SMOKE = os.path.join(ROOT, "config", "sweeps", "smoke.yaml")
PRESETS_DELAYS = os.path.join(ROOT, "config", "sweeps", "presets_delays.yaml")
SYSTEM_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
RUN_TIMEOUT_S = 300      # a sweep.py command of this test (4 runs of 2-8 s each, 2 at a time)
SLURM_WAIT_S = 300       # the smoke array on the one-node cluster (its 4 runs one at a time)
DAEMON_START_S = 20      # each daemon's pid file, and slurmctld answering
NODE_IDLE_S = 30         # the node registered and idle


# ------------------------------------------------------------------------------ the cluster
class ClusterUnavailable(Exception):
    """The one-node cluster cannot start here: the reason names what and why."""


def process_alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def read_pid(path):
    try:
        with open(path) as f:
            return int(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def tail(path, n=15):
    try:
        with open(path, errors="replace") as f:
            return "\n".join(f.read().splitlines()[-n:])
    except OSError:
        return "(no %s)" % path


class OneNodeSlurm:
    """munged, slurmctld and slurmd of a cluster of this machine alone, everything in `work`
    (doc: /work/shared/PLATFORM.md, "Slurm on one machine"): munged as user munge on its own
    socket and key, a slurm.conf with free ports, the state and spool folders, pid and log
    files. Stopped by the pids in their pid files."""

    PARTITION = "sweep"

    def __init__(self, work):
        self.work = os.path.abspath(work)
        self.conf = os.path.join(self.work, "slurm.conf")
        self.munge_dir = os.path.join(self.work, "munge")
        self.socket = os.path.join(self.munge_dir, "munge.socket")
        self.pid_files = {"slurmd": os.path.join(self.work, "slurmd.pid"),
                          "slurmctld": os.path.join(self.work, "slurmctld.pid"),
                          "munged": os.path.join(self.munge_dir, "munged.pid")}
        self.logs = {"slurmd": os.path.join(self.work, "log", "slurmd.log"),
                     "slurmctld": os.path.join(self.work, "log", "slurmctld.log"),
                     "munged": os.path.join(self.munge_dir, "munged.log")}

    def env(self):
        return dict(os.environ, PATH=SYSTEM_PATH, SLURM_CONF=self.conf)

    def start(self):
        """Starts the three daemons; ClusterUnavailable when one cannot start here."""
        os.environ["PATH"] = SYSTEM_PATH + ":" + os.environ.get("PATH", "")
        missing = [b for b in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol",
                               "sinfo", "scancel", "runuser") if not shutil.which(b)]
        if missing:
            raise ClusterUnavailable(
                "slurm-wlm or munge is not installed: no %s on PATH (apt-get install slurm-wlm "
                "munge; scripts/install_deps.sh installs them)" % ", ".join(missing))
        if os.geteuid() != 0:
            raise ClusterUnavailable("slurmd must run as root (its proctrack/linuxproc), and "
                                     "this test runs as uid %d" % os.geteuid())
        try:
            munge = pwd.getpwnam("munge")
        except KeyError:
            raise ClusterUnavailable("munged runs as user munge, and there is no such user "
                                     "(the munge package creates it)")
        # munged refuses a socket in a folder the others cannot enter, and a key others read.
        for d in (self.work, os.path.join(self.work, "log"), os.path.join(self.work, "state"),
                  os.path.join(self.work, "spool"), self.munge_dir):
            os.makedirs(d, exist_ok=True)
            os.chmod(d, 0o755)
        d = self.work
        while d != "/":
            if not os.stat(d).st_mode & 0o001:
                raise ClusterUnavailable("munged cannot reach its socket: %s is closed to other "
                                         "users (mode %o)" % (d, os.stat(d).st_mode & 0o777))
            d = os.path.dirname(d)
        os.chown(self.munge_dir, munge.pw_uid, munge.pw_gid)
        key = os.path.join(self.munge_dir, "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o600)
        os.chown(key, munge.pw_uid, munge.pw_gid)
        self.daemon("munged", ["runuser", "-u", "munge", "--", shutil.which("munged"),
                               "--socket=" + self.socket, "--key-file=" + key,
                               "--pid-file=" + self.pid_files["munged"],
                               "--log-file=" + self.logs["munged"],
                               "--seed-file=" + os.path.join(self.munge_dir, "munged.seed")])
        self.write_conf()
        self.daemon("slurmctld", ["slurmctld", "-f", self.conf])
        self.wait_controller()
        self.daemon("slurmd", ["slurmd", "-f", self.conf])
        self.wait_node_idle()

    def write_conf(self):
        host = socket.gethostname().split(".")[0]
        ctld_port = free_port()
        slurmd_port = free_port()
        while slurmd_port == ctld_port:
            slurmd_port = free_port()
        with open("/proc/meminfo") as f:
            mem_mb = int(re.search(r"MemTotal:\s+(\d+)", f.read()).group(1)) // 1024
        lines = [
            "ClusterName=sweeptest",
            "SlurmctldHost=%s" % host,
            "SlurmUser=root",
            "SlurmdUser=root",
            "SlurmctldPort=%d" % ctld_port,
            "SlurmdPort=%d" % slurmd_port,
            "AuthType=auth/munge",
            "CredType=cred/munge",
            "AuthInfo=socket=%s" % self.socket,
            "StateSaveLocation=%s" % os.path.join(self.work, "state"),
            "SlurmdSpoolDir=%s" % os.path.join(self.work, "spool"),
            "SlurmctldPidFile=%s" % self.pid_files["slurmctld"],
            "SlurmdPidFile=%s" % self.pid_files["slurmd"],
            "SlurmctldLogFile=%s" % self.logs["slurmctld"],
            "SlurmdLogFile=%s" % self.logs["slurmd"],
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_CPU_Memory",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "JobCompType=jobcomp/none",
            "MpiDefault=none",
            "ReturnToService=2",
            "SlurmdTimeout=60",
            "NodeName=%s CPUs=%d RealMemory=%d State=UNKNOWN" % (
                host, os.cpu_count() or 1, max(1024, mem_mb - 1024)),
            "PartitionName=%s Nodes=%s Default=YES MaxTime=INFINITE State=UP"
            % (self.PARTITION, host),
        ]
        with open(self.conf, "w") as f:
            f.write("# A one-node cluster of test/scripts/test_sweep.py\n" + "\n".join(lines) +
                    "\n")

    def daemon(self, name, cmd):
        """Starts a daemonising program; waits for its pid file and checks it lives."""
        p = subprocess.run(cmd, env=self.env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=DAEMON_START_S)
        if p.returncode != 0:
            raise ClusterUnavailable("%s exits at start (exit status %d): %s\n%s" % (
                name, p.returncode, p.stdout.strip(), tail(self.logs[name])))
        deadline = time.time() + DAEMON_START_S
        while time.time() < deadline:
            pid = read_pid(self.pid_files[name])
            if pid and process_alive(pid):
                time.sleep(0.5)  # a daemon that refuses its configuration exits right away
                if process_alive(pid):
                    return pid
                break
            time.sleep(0.1)
        raise ClusterUnavailable("%s exits (or wrote no pid file %s within %d s); its log:\n%s"
                                 % (name, self.pid_files[name], DAEMON_START_S,
                                    tail(self.logs[name])))

    def wait_controller(self):
        deadline = time.time() + DAEMON_START_S
        out = ""
        while time.time() < deadline:
            out = subprocess.run(["scontrol", "ping"], env=self.env(), stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, universal_newlines=True,
                                 timeout=30).stdout
            if "is UP" in out:
                return
            if not process_alive(read_pid(self.pid_files["slurmctld"]) or 0):
                raise ClusterUnavailable("slurmctld exits after its start; its log:\n%s"
                                         % tail(self.logs["slurmctld"]))
            time.sleep(0.3)
        raise AssertionError("slurmctld did not answer `scontrol ping` within %d s: %s\n%s"
                             % (DAEMON_START_S, out.strip(), tail(self.logs["slurmctld"])))

    def wait_node_idle(self):
        deadline = time.time() + NODE_IDLE_S
        state = ""
        while time.time() < deadline:
            state = subprocess.run(["sinfo", "-h", "-N", "-o", "%T"], env=self.env(),
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   universal_newlines=True, timeout=30).stdout.strip()
            if state == "idle":
                return
            if not process_alive(read_pid(self.pid_files["slurmd"]) or 0):
                raise ClusterUnavailable("slurmd exits after its start; its log:\n%s"
                                         % tail(self.logs["slurmd"]))
            time.sleep(0.3)
        raise AssertionError("the node was not idle within %d s (sinfo: %r); slurmd's log:\n%s"
                             % (NODE_IDLE_S, state, tail(self.logs["slurmd"])))

    def stop(self):
        """Cancels the cluster's jobs, then ends slurmd, slurmctld and munged by their pids
        (SIGTERM, SIGKILL after 10 s). Returns what it stopped."""
        stopped = []
        if read_pid(self.pid_files["slurmctld"]) and os.path.exists(self.conf):
            try:
                subprocess.run(["scancel", "--user=%s" % pwd.getpwuid(os.geteuid()).pw_name],
                               env=self.env(), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, timeout=20)
            except (OSError, subprocess.TimeoutExpired):
                pass
        for name in ("slurmd", "slurmctld", "munged"):
            pid = read_pid(self.pid_files[name])
            if not pid or not process_alive(pid):
                continue
            os.kill(pid, signal.SIGTERM)
            deadline = time.time() + 10
            while process_alive(pid) and time.time() < deadline:
                time.sleep(0.1)
            if process_alive(pid):
                os.kill(pid, signal.SIGKILL)
            stopped.append("%s (pid %d)" % (name, pid))
        return stopped


# ------------------------------------------------------------------------------ helpers
class Context:
    def __init__(self, build_dir, work):
        self.build_dir = build_dir
        self.work = work
        self.teleop_sim = os.path.join(build_dir, "devel", "lib", "avatar_telemanip",
                                       "teleop_sim")
        self.urdf_dir = os.path.join(build_dir, "devel", "share", "avatar_telemanip", "urdf")
        self.local_out = os.path.join(work, "local")
        self.local_merged = None  # (merged.csv, merged.md) of the local smoke run


def sweep(ctx, case, args, env=None, timeout_s=RUN_TIMEOUT_S, paths=True):
    """Runs sweep.py; (exit status, output)."""
    cmd = ["/usr/bin/python3", SWEEP] + args
    if paths:
        cmd += ["--teleop-sim", ctx.teleop_sim, "--urdf-dir", ctx.urdf_dir]
    start = time.time()
    try:
        p = subprocess.run(cmd, env=env or dict(os.environ, PATH=SYSTEM_PATH),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as e:
        raise AssertionError("sweep.py %s did not end within %d s; its output:\n%s" % (
            " ".join(args[:1]), timeout_s, (e.output or b"")[-3000:]))
    case.note("sweep.py %s -> %d (%.1f s)" % (" ".join(args[:3]), p.returncode,
                                               time.time() - start))
    return p.returncode, p.stdout


def jobs_of(out):
    with open(os.path.join(out, "jobs.jsonl")) as f:
        return [json.loads(line) for line in f]


def mtimes(out):
    """{run folder: its status.json's mtime} of every run folder under out/runs."""
    runs = os.path.join(out, "runs")
    return {name: os.stat(os.path.join(runs, name, "status.json")).st_mtime_ns
            for name in os.listdir(runs) if os.path.exists(os.path.join(runs, name, "status.json"))}


def changed_since(before, out):
    after = mtimes(out)
    return sorted(name for name in after if after[name] != before.get(name))


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def local_smoke(ctx, case):
    """smoke.yaml run here (2 at a time) and merged, once for the cases that need it."""
    if ctx.local_merged is None:
        code, out = sweep(ctx, case, ["run", SMOKE, "--output-dir", ctx.local_out, "-j", "2"])
        require(code == 0, "the local run of smoke.yaml failed (%d):\n%s" % (code, out[-3000:]))
        code, out = sweep(ctx, case, ["merge", ctx.local_out], paths=False)
        require(code == 0, "merge of the local smoke run failed (%d):\n%s" % (code, out))
        ctx.local_merged = (read_bytes(os.path.join(ctx.local_out, "merged.csv")),
                            read_bytes(os.path.join(ctx.local_out, "merged.md")))
    return ctx.local_merged


# ------------------------------------------------------------------------------ cases
BAD_FILES = [
    # (what is wrong, the file, text the error must hold)
    ("an unknown key", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\naxis: {}\n",
     "axis: unknown key"),
    ("no name", "tasks: [free_motion]\naxes: {delay-ms: [1]}\n", "name: missing"),
    ("a name with a space", "name: a b\ntasks: [free_motion]\naxes: {delay-ms: [1]}\n",
     "name: expected"),
    ("empty axes", "name: x\ntasks: [free_motion]\naxes: {}\n", "axes: expected a mapping"),
    ("an axis without a list", "name: x\ntasks: [free_motion]\naxes: {delay-ms: 5}\n",
     "axes.delay-ms: expected a non-empty list"),
    ("an axis with no values", "name: x\ntasks: [free_motion]\naxes: {delay-ms: []}\n",
     "axes.delay-ms: expected a non-empty list"),
    ("a value twice", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1, 1]}\n",
     "axes.delay-ms: 1 is listed twice"),
    ("a list as a value", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [[1]]}\n",
     "axes.delay-ms: expected a number"),
    ("tasks as a word", "name: x\ntasks: free_motion\naxes: {delay-ms: [1]}\n",
     "tasks: expected a non-empty list"),
    ("an unknown task", "name: x\ntasks: [free_motion, no_such_task]\naxes: {delay-ms: [1]}\n",
     "tasks: 'no_such_task' is not a task"),
    ("a flag teleop_sim lacks", "name: x\ntasks: [free_motion]\naxes: {delay-msx: [1]}\n",
     "axes.delay-msx: teleop_sim has no flag --delay-msx"),
    ("a flag with dashes", "name: x\ntasks: [free_motion]\naxes: {--delay-ms: [1]}\n",
     "axes.--delay-ms: expected a teleop_sim flag without its leading dashes"),
    ("a flag the sweep sets", "name: x\ntasks: [free_motion]\naxes: {output-dir: [a, b]}\n",
     "axes.output-dir: the sweep sets --output-dir itself"),
    ("values for a flag without one",
     "name: x\ntasks: [free_motion]\naxes: {observer-off: [1, 2]}\n",
     "axes.observer-off: --observer-off takes no value"),
    ("args not a list", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\nargs: --x\n",
     "args: expected a list"),
    ("an axis in args too",
     "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\nargs: [--delay-ms, '2']\n",
     "args: --delay-ms is also an axis"),
    ("an unknown resource",
     "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\nresources: {gpus: 1}\n",
     "resources.gpus: unknown key"),
    ("a bad memory", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\n"
     "resources: {mem: lots}\n", "resources.mem: expected Slurm's form"),
    ("an unquoted time", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\n"
     "resources: {time: 1:30:00}\n", "resources.time: got the number 5400"),
    ("cpus as text", "name: x\ntasks: [free_motion]\naxes: {delay-ms: [1]}\n"
     "resources: {cpus_per_task: two}\n", "resources.cpus_per_task: expected a whole number"),
]


def bad_sweep_files_are_refused_naming_the_key(ctx, case):
    problems = []
    for what, text, expected in BAD_FILES:
        path = os.path.join(ctx.work, "bad.yaml")
        with open(path, "w") as f:
            f.write(text)
        out_dir = os.path.join(ctx.work, "bad_out")
        code, out = sweep(ctx, case, ["expand", path, "--output-dir", out_dir])
        if code != 2 or expected not in out:
            problems.append("%s: exit status %d (expected 2), output %r, expected it to hold "
                            "%r" % (what, code, out.strip(), expected))
        elif os.path.exists(os.path.join(out_dir, "jobs.jsonl")):
            problems.append("%s: refused, but %s/jobs.jsonl was written" % (what, out_dir))
        else:
            case.note("%s: %s" % (what, out.strip().splitlines()[-1]))
    code, out = sweep(ctx, case, ["expand", SMOKE, "--output-dir", os.path.join(ctx.work, "ok")])
    if code != 0:
        problems.append("smoke.yaml itself was refused (%d): %s" % (code, out))
    require(not problems, "\n".join(problems))


def expand_is_deterministic_one_line_per_axis_point_and_task(ctx, case):
    a, b = os.path.join(ctx.work, "expand_a"), os.path.join(ctx.work, "expand_b")
    expansions = []
    for out in (a, a, b):
        code, text = sweep(ctx, case, ["expand", PRESETS_DELAYS, "--output-dir", out])
        require(code == 0, "expand presets_delays.yaml failed (%d): %s" % (code, text))
        expansions.append(read_bytes(os.path.join(out, "jobs.jsonl")))
    require(expansions[0] == expansions[1],
            "expanding presets_delays.yaml twice gave two different jobs.jsonl")
    require(expansions[2].replace(b.encode(), a.encode()) == expansions[0],
            "jobs.jsonl in another folder differs beyond the folder's path")
    jobs = jobs_of(a)
    controllers, delays, tasks = ["paper", "tuned"], [1, 30, 100, 200], \
        ["free_motion", "handshake", "puzzle"]
    expected = [(c, d, t) for c in controllers for d in delays for t in tasks]
    got = [(j["axes"]["controller"], j["axes"]["delay-ms"], j["task"]) for j in jobs]
    require(len(jobs) == 2 * 4 * 3, "presets_delays.yaml: %d lines, expected 2 x 4 x 3 = 24"
            % len(jobs))
    require(got == expected, "the lines are not the axes' product in the file's order, tasks "
            "last: %s" % got)
    require([j["line"] for j in jobs] == list(range(1, 25)), "line numbers are not 1..24")
    require(len({j["output_dir"] for j in jobs}) == 24, "two lines share an output folder")
    for j in jobs:
        argv = j["argv"]
        require(argv[0] == ctx.teleop_sim and "--no-csv" in argv and
                argv[argv.index("--scenarios") + 1] == j["task"] and
                argv[argv.index("--delay-ms") + 1] == str(j["axes"]["delay-ms"]) and
                argv[argv.index("--output-dir") + 1] == j["output_dir"],
                "line %d: its command does not say its task, delay and folder: %s"
                % (j["line"], argv))
    case.note("24 lines, e.g. line 1 %s, line 24 %s" % (jobs[0]["name"], jobs[-1]["name"]))
    code, text = sweep(ctx, case, ["expand", SMOKE, "--output-dir", os.path.join(ctx.work, "s")])
    require(code == 0 and len(jobs_of(os.path.join(ctx.work, "s"))) == 4,
            "smoke.yaml did not expand to 4 lines: %s" % text)


def local_runner_runs_once_and_reports_failed_lines(ctx, case):
    merged_csv, _ = local_smoke(ctx, case)
    out = ctx.local_out
    rows = list(csv.DictReader(merged_csv.decode().splitlines()))
    require(len(rows) == 4 and all(r["status"] == "ok" and float(r["mean_error_mm"]) > 0
                                   for r in rows), "merged.csv of smoke.yaml: %s" % rows)
    case.note("smoke: " + "; ".join("%s %s ms: %s mm" % (r["controller"], r["delay-ms"],
                                                          r["mean_error_mm"]) for r in rows))
    before = mtimes(out)
    code, text = sweep(ctx, case, ["run", SMOKE, "--output-dir", out, "-j", "2"])
    require(code == 0 and "nothing to run" in text and mtimes(out) == before,
            "a second run of smoke.yaml ran something again (%d):\n%s" % (code, text))

    # delay-ms -5: teleop_sim refuses it; the 4 runs of smoke.yaml are the same commands.
    bad = os.path.join(ctx.work, "smoke_bad.yaml")
    with open(SMOKE) as f:
        text = f.read()
    require("delay-ms: [1, 30]" in text, "smoke.yaml has no `delay-ms: [1, 30]` line to extend")
    with open(bad, "w") as f:
        f.write(text.replace("delay-ms: [1, 30]", "delay-ms: [1, 30, -5]"))
    code, text = sweep(ctx, case, ["run", bad, "--output-dir", out, "-j", "2"])
    jobs = jobs_of(out)
    failed = [j["line"] for j in jobs if j["axes"]["delay-ms"] == -5]
    require(failed == [3, 6], "the lines of delay-ms -5 are %s, expected 3 and 6" % failed)
    require(code == 1, "a sweep with failed lines ended with exit status %d, expected 1" % code)
    require("2 runs to do, 4 done before" in text, "the 4 runs of smoke.yaml were not reused:\n"
            + text)
    for line in failed:
        require(re.search(r"line %d \(controller=\w+ delay-ms=-5, task=free_motion\): exit "
                          r"status 2" % line, text),
                "line %d is not reported by its number and values:\n%s" % (line, text))
    require("--delay-ms -5" in text and "must be a number in [0, 1000]" in text,
            "the report holds neither the command nor teleop_sim's complaint:\n%s" % text)
    require("--only 3,6" in text, "the report does not say how to rerun lines 3 and 6:\n" + text)
    case.note("reported:\n" + "\n".join(l for l in text.splitlines() if "line " in l))

    before = mtimes(out)
    code, text = sweep(ctx, case, ["run", bad, "--output-dir", out, "--only", "6"])
    changed = changed_since(before, out)
    require(changed == [jobs[5]["name"]], "--only 6 ran %s" % changed)
    require(code == 1 and re.search(r"line 6 \(.*\): exit status 2", text) and
            "line 3 " not in text,
            "--only 6 did not report line 6 alone (%d):\n%s" % (code, text))

    # A run whose summary.json is gone is not done: --only runs it, alone, and it succeeds.
    code, text = sweep(ctx, case, ["merge", out], paths=False)
    require(code == 1 and "line 3" in text and "line 6" in text,
            "merge did not list the failed lines 3 and 6 (%d):\n%s" % (code, text))
    victim = jobs[0]
    os.remove(os.path.join(victim["output_dir"], "summary.json"))
    before = mtimes(out)
    code, text = sweep(ctx, case, ["run", SMOKE, "--output-dir", out, "--only", "1,2"])
    changed = changed_since(before, out)
    require(code == 0 and changed == [victim["name"]] and "1 run to do, 1 done before" in text,
            "--only 1,2 after line 1 lost its summary: exit status %d, ran %s:\n%s"
            % (code, changed, text))
    code, text = sweep(ctx, case, ["merge", out], paths=False)
    require(code == 0 and read_bytes(os.path.join(out, "merged.csv")) == merged_csv,
            "merged.csv after rerunning line 1 differs from the first one (%d):\n%s"
            % (code, text))


def slurm_array_gives_the_local_merged_table(ctx, case):
    local_csv, local_md = local_smoke(ctx, case)
    cluster = OneNodeSlurm(os.path.join(ctx.work, "cluster"))
    try:
        try:
            cluster.start()
        except ClusterUnavailable as e:
            case.skipped = "no one-node Slurm cluster here: %s" % e
            case.note("SKIPPED: " + case.skipped)
            return
        case.note("one-node cluster up: %s" % cluster.conf)
        out = os.path.join(ctx.work, "slurm")
        code, text = sweep(ctx, case, [
            "submit", SMOKE, "--output-dir", out, "--partition", OneNodeSlurm.PARTITION,
            "--wait", "--poll", "1", "--timeout", str(SLURM_WAIT_S)], env=cluster.env(),
            timeout_s=SLURM_WAIT_S + 60)
        require(code == 0, "submit --wait of smoke.yaml failed (%d):\n%s\nslurmctld:\n%s"
                % (code, text, tail(cluster.logs["slurmctld"])))
        script = open(os.path.join(out, "sweep.sbatch")).read()
        for directive in ("--array=1-4", "--cpus-per-task=2", "--mem=1G", "--time=00:05:00",
                          "--output=%s/logs/%%A_%%a.log" % out, "--job-name=sweep_smoke",
                          "--partition=sweep"):
            require("#SBATCH %s\n" % directive in script, "sweep.sbatch lacks #SBATCH %s:\n%s"
                    % (directive, script))
        job_id = re.search(r"submitted job array (\d+)", text)
        require(job_id, "submit printed no job id:\n" + text)
        statuses = [json.load(open(os.path.join(j["output_dir"], "status.json")))
                    for j in jobs_of(out)]
        tasks = sorted(s["slurm_job"] or "" for s in statuses)
        require(tasks == ["%s_%d" % (job_id.group(1), i) for i in range(1, 5)],
                "the runs were not the array's tasks 1-4: %s" % tasks)
        logs = sorted(os.listdir(os.path.join(out, "logs")))
        require(len(logs) == 4, "expected 4 array task logs in %s/logs, found %s" % (out, logs))
        case.note("array %s ran the 4 lines; logs %s" % (job_id.group(1), ", ".join(logs)))
        code, text = sweep(ctx, case, ["merge", out], paths=False)
        require(code == 0, "merge of the Slurm run failed (%d):\n%s" % (code, text))
        slurm_csv = read_bytes(os.path.join(out, "merged.csv"))
        require(slurm_csv == local_csv, "merged.csv of the Slurm array differs from the local "
                "runner's:\n--- local\n%s--- slurm\n%s" % (local_csv.decode(), slurm_csv.decode()))
        require(read_bytes(os.path.join(out, "merged.md")) == local_md,
                "merged.md of the Slurm array differs from the local runner's")
        case.note("merged.csv and merged.md byte-identical to the local runner's")
    finally:
        stopped = cluster.stop()
        if stopped:
            case.note("stopped " + ", ".join(stopped))


def cluster_command(opts):
    cluster = OneNodeSlurm(opts.start_cluster or opts.stop_cluster)
    if opts.stop_cluster:
        print("stopped: %s" % (", ".join(cluster.stop()) or "nothing was running"))
        return 0
    try:
        cluster.start()
    except (ClusterUnavailable, AssertionError) as e:
        cluster.stop()
        print("cannot start the cluster: %s" % e, file=sys.stderr)
        return 1
    print("one-node cluster up (partition %s); stop it with %s --stop-cluster %s\n"
          "export SLURM_CONF=%s" % (OneNodeSlurm.PARTITION, sys.argv[0], cluster.work,
                                    cluster.conf))
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--junit")
    parser.add_argument("--build-dir", help="default: the build folder above the JUnit file, "
                        "else build/ of this checkout")
    parser.add_argument("--keep", metavar="DIR", help="work in DIR and keep it")
    parser.add_argument("--start-cluster", metavar="DIR")
    parser.add_argument("--stop-cluster", metavar="DIR")
    opts = parser.parse_args()
    # A test runner's SIGTERM unwinds through the cases' `finally`: the daemons are stopped.
    signal.signal(signal.SIGTERM, lambda signum, _frame: sys.exit(128 + signum))
    if opts.start_cluster or opts.stop_cluster:
        return cluster_command(opts)
    if not opts.junit:
        parser.error("--junit FILE is required")
    build_dir = opts.build_dir
    if not build_dir:
        try:
            build_dir = find_build_dir(opts.junit)
        except RuntimeError:
            build_dir = os.path.join(ROOT, "build")
    if opts.keep:
        os.makedirs(opts.keep, exist_ok=True)
        work = os.path.abspath(opts.keep)
    else:
        work = tempfile.mkdtemp(prefix="test_sweep.")
        os.chmod(work, 0o755)  # munged (user munge) reaches its socket in work/cluster/munge
    ctx = Context(os.path.abspath(build_dir), work)

    def with_ctx(check):
        def run(case):
            require(os.access(ctx.teleop_sim, os.X_OK),
                    "no teleop_sim at %s: build the package first" % ctx.teleop_sim)
            check(ctx, case)
        return run

    try:
        return run_cases(opts.junit, "sweep", [
            ("bad_sweep_files_are_refused_naming_the_key",
             with_ctx(bad_sweep_files_are_refused_naming_the_key)),
            ("expand_is_deterministic_one_line_per_axis_point_and_task",
             with_ctx(expand_is_deterministic_one_line_per_axis_point_and_task)),
            ("local_runner_runs_once_and_reports_failed_lines",
             with_ctx(local_runner_runs_once_and_reports_failed_lines)),
            ("slurm_array_gives_the_local_merged_table",
             with_ctx(slurm_array_gives_the_local_merged_table)),
        ])
    finally:
        if not opts.keep:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
