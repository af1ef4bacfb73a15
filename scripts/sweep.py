#!/usr/bin/python3
"""Parameter sweeps of teleop_sim: every combination of some flags' values on each task, run
on this machine or as a Slurm job array, merged into one table and plots.

A sweep file (config/sweeps/*.yaml):

    name: presets_delays              # the Slurm job name; letters, digits, _ . -
    description: Both presets against the link delay.     # optional
    tasks: [free_motion, handshake, puzzle]               # config/scenarios/<task>.yaml
    axes:                             # teleop_sim flags, without their dashes: values to sweep
      controller: [paper, tuned]
      delay-ms: [1, 30, 100, 200]
    args: ["--lead-in-s", "4"]        # optional: fixed flags of every run
    resources:                        # optional: what one run asks of Slurm
      cpus_per_task: 2                # default 2 (teleop_sim runs two threads)
      mem: 2G                         # default 2G
      time: "00:10:00"                # default 00:10:00; quoted (YAML reads 1:30:00 as 5400)
      partition: short                # default: the cluster's (or --partition)

One run per axis point and task: the product of the axes in the file's order, the tasks last.
A flag that takes no value (e.g. observer-off) is swept with [false, true]: absent, present.
Each run is `teleop_sim --scenarios TASK --no-csv <axis flags> <args>` into its own folder.

    sweep.py expand SWEEP --output-dir OUT
        OUT/jobs.jsonl: one line per run (its line number, name, axis values, command, folder
        OUT/runs/<axis values and task>), and OUT/sweep.json.
    sweep.py run SWEEP --output-dir OUT [-j N] [--only LINE[,LINE|A-B...]] [--force]
        Runs the lines not done yet, at most N at a time (default: the cores / cpus_per_task),
        with a progress line. A run is done when its folder holds a summary.json written by
        a run of the same command (OUT/runs/X/args.json, status.json). Failed runs are listed
        at the end with their line, command and the tail of their log.
    sweep.py submit SWEEP --output-dir OUT [--partition P] [--sbatch-arg=ARG ...]
                    [--max-parallel K] [--only ...] [--dry-run] [--wait [--timeout S]]
        Writes OUT/sweep.sbatch, a job array over the lines not done yet (one array task per
        line: `sweep.py run-line OUT/jobs.jsonl LINE`), submits it with sbatch and prints the
        job id; --dry-run writes the script only. Logs: OUT/logs/<job>_<task>.log.
    sweep.py wait OUT [--timeout S] [--poll S]
        Polls squeue until the last submitted array has left the queue, then reports as `run`.
    sweep.py status OUT
        How many runs are done, failed, not run.
    sweep.py merge OUT
        OUT/merged.csv and OUT/merged.md (one row per run, in the lines' order, with no paths,
        hosts or times: the same whether the runs ran here or on Slurm), and
        OUT/merged_<axis>.png for each numeric axis: mean error and avatar stops against it,
        one line per value of the other axes, one column per task. Missing and failed runs are
        listed.
    sweep.py run-line OUT/jobs.jsonl LINE [--jobs-sha256 H] [--force]
        Runs one line as `run` would (what each Slurm array task runs).

SWEEP is a file, or a name of config/sweeps/ (e.g. `smoke`). expand, run and submit take
--teleop-sim BIN, --source-dir SRC and --urdf-dir DIR (defaults: this checkout and its build/).

Exit status: 0 everything done; 1 runs failed or are missing (merge writes its tables anyway);
2 a bad sweep file or command line; 4 `wait` ran out of time; 130 interrupted.
"""
import argparse
import errno
import fcntl
import hashlib
import itertools
import json
import math
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
DEFAULT_TELEOP_SIM = os.path.join(ROOT, "build", "devel", "lib", "avatar_telemanip", "teleop_sim")
DEFAULT_URDF_DIR = os.path.join(ROOT, "build", "devel", "share", "avatar_telemanip", "urdf")
SWEEP_KEYS = ("name", "description", "tasks", "axes", "args", "resources")
RESOURCE_DEFAULTS = {"cpus_per_task": 2, "mem": "2G", "time": "00:10:00", "partition": None}
# The flags the sweep sets on every run itself.
RESERVED_FLAGS = {
    "source-dir": "it is --source-dir of sweep.py",
    "urdf-dir": "it is --urdf-dir of sweep.py",
    "output-dir": "every run writes into its own folder under --output-dir",
    "scenarios": "one run per task: list the tasks under `tasks`",
    "no-csv": "every run is given --no-csv (the CSVs are ~15 MB per task)",
}
STOP_KINDS = ("torque", "velocity", "force", "communication", "other")
OK_EXIT = (0, 3)  # 3: a task's simulation failed; the summary is valid and names it
LOG_TAIL_LINES = 12


class SweepError(Exception):
    """A bad sweep file, command line or output folder: the message says what and where."""


# ------------------------------------------------------------------------------ sweep file
def resolve_sweep_path(text):
    if os.path.exists(text):
        return os.path.abspath(text)
    named = os.path.join(ROOT, "config", "sweeps", text + ("" if text.endswith(".yaml")
                                                          else ".yaml"))
    if os.sep not in text and os.path.exists(named):
        return named
    raise SweepError("no sweep file %s (nor %s)" % (text, named))


def is_scalar(v):
    return isinstance(v, (str, int, float, bool)) and not (
        isinstance(v, float) and not math.isfinite(v))


def flag_text(v):
    """A value as teleop_sim is given it: 30 -> "30", 0.5 -> "0.5"."""
    return repr(v) if isinstance(v, float) else str(v)


def load_sweep(path, source_dir):
    """The sweep file at path, validated (a SweepError names the key at fault), with the
    resources' defaults filled in."""
    import yaml  # here, so that run-line on a compute node needs the standard library only
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise SweepError("cannot read the sweep file %s: %s" % (path, e.strerror))
    except yaml.YAMLError as e:
        raise SweepError("%s is not valid YAML: %s" % (path, e))

    def bad(key, text):
        return SweepError("%s: %s: %s" % (path, key, text))

    if not isinstance(data, dict):
        raise SweepError("%s: expected a mapping with the keys %s" % (path, ", ".join(SWEEP_KEYS)))
    for key in data:
        if key not in SWEEP_KEYS:
            raise bad(key, "unknown key (the keys are: %s)" % ", ".join(SWEEP_KEYS))
    for key in ("name", "tasks", "axes"):
        if key not in data:
            raise bad(key, "missing (required: name, tasks, axes)")

    name = data["name"]
    if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_.-]+$", name):
        raise bad("name", "expected a word of letters, digits, _ . - (the Slurm job name), "
                  "got %r" % (name,))
    description = data.get("description", "")
    if not isinstance(description, str):
        raise bad("description", "expected text, got %r" % (description,))

    tasks = data["tasks"]
    if not isinstance(tasks, list) or not tasks:
        raise bad("tasks", "expected a non-empty list of task names, got %r" % (tasks,))
    scenario_dir = os.path.join(source_dir, "config", "scenarios")
    known = sorted(f[:-5] for f in os.listdir(scenario_dir) if f.endswith(".yaml")) \
        if os.path.isdir(scenario_dir) else []
    for t in tasks:
        if not isinstance(t, str):
            raise bad("tasks", "expected task names, got %r" % (t,))
        if tasks.count(t) > 1:
            raise bad("tasks", "'%s' is listed twice" % t)
        if t not in known:
            raise bad("tasks", "'%s' is not a task: there is no %s/%s.yaml (the tasks: %s)"
                      % (t, scenario_dir, t, ", ".join(known) or "none"))

    axes = data["axes"]
    if not isinstance(axes, dict) or not axes:
        raise bad("axes", "expected a mapping from teleop_sim flags to lists of values, e.g. "
                  "{controller: [paper, tuned]}, got %r" % (axes,))
    for flag, values in axes.items():
        key = "axes.%s" % flag
        if not isinstance(flag, str) or not re.match(r"^[a-z0-9][a-z0-9-]*$", flag):
            raise bad(key, "expected a teleop_sim flag without its leading dashes, e.g. "
                      "delay-ms")
        if flag in RESERVED_FLAGS:
            raise bad(key, "the sweep sets --%s itself: %s" % (flag, RESERVED_FLAGS[flag]))
        if not isinstance(values, list) or not values:
            raise bad(key, "expected a non-empty list of values, got %r" % (values,))
        for v in values:
            if not is_scalar(v):
                raise bad(key, "expected a number, a word or true/false, got %r" % (v,))
            if sum(1 for w in values if w == v and type(w) is type(v)) > 1:
                raise bad(key, "%r is listed twice" % (v,))
        if any(isinstance(v, bool) for v in values) and not all(
                isinstance(v, bool) for v in values):
            raise bad(key, "true/false (a flag present or absent) mixed with values: %r"
                      % (values,))

    args = data.get("args", [])
    if not isinstance(args, list) or not all(is_scalar(a) and not isinstance(a, bool)
                                             for a in args):
        raise bad("args", "expected a list of teleop_sim arguments, e.g. [\"--lead-in-s\", "
                  "\"4\"], got %r" % (args,))
    args = [flag_text(a) for a in args]
    for a in args:
        if a.startswith("--"):
            flag = a[2:].split("=", 1)[0]
            if flag in RESERVED_FLAGS:
                raise bad("args", "the sweep sets %s itself: %s" % (a, RESERVED_FLAGS[flag]))
            if flag in axes:
                raise bad("args", "%s is also an axis" % a)

    resources = data.get("resources", {}) or {}
    if not isinstance(resources, dict):
        raise bad("resources", "expected a mapping (cpus_per_task, mem, time, partition), "
                  "got %r" % (resources,))
    for key in resources:
        if key not in RESOURCE_DEFAULTS:
            raise bad("resources.%s" % key, "unknown key (the keys are: %s)"
                      % ", ".join(RESOURCE_DEFAULTS))
    res = dict(RESOURCE_DEFAULTS, **resources)
    if not isinstance(res["cpus_per_task"], int) or isinstance(res["cpus_per_task"], bool) \
            or res["cpus_per_task"] < 1:
        raise bad("resources.cpus_per_task", "expected a whole number >= 1, got %r"
                  % (res["cpus_per_task"],))
    if isinstance(res["mem"], int) and not isinstance(res["mem"], bool) and res["mem"] > 0:
        res["mem"] = "%dM" % res["mem"]
    if not isinstance(res["mem"], str) or not re.match(r"^[1-9][0-9]*[KMGT]?$", res["mem"]):
        raise bad("resources.mem", "expected Slurm's form, e.g. 2G or 2048M, got %r"
                  % (res["mem"],))
    if isinstance(res["time"], int) and not isinstance(res["time"], bool):
        raise bad("resources.time", "got the number %d (YAML reads an unquoted 1:30:00 as "
                  "5400 seconds): quote the time, e.g. \"01:30:00\"" % res["time"])
    if not isinstance(res["time"], str) or not re.match(
            r"^(\d+-\d+(:\d+){0,2}|\d+(:\d+){0,2})$", res["time"]):
        raise bad("resources.time", "expected Slurm's form, e.g. \"00:10:00\" or "
                  "\"1-00:00:00\", got %r" % (res["time"],))
    if res["partition"] is not None and (not isinstance(res["partition"], str) or
                                         not res["partition"]):
        raise bad("resources.partition", "expected a partition name, got %r"
                  % (res["partition"],))
    return {"name": name, "description": description, "file": path, "tasks": tasks,
            "axes": [[flag, values] for flag, values in axes.items()], "args": args,
            "resources": res}


def teleop_sim_flags(binary):
    """{flag: takes a value} from teleop_sim's usage text (printed on an unknown argument)."""
    if not os.path.isfile(binary) or not os.access(binary, os.X_OK):
        raise SweepError("teleop_sim is not at %s: build the package (cmake -S . -B build && "
                         "make -C build teleop_sim) or pass --teleop-sim" % binary)
    try:
        usage = subprocess.run([binary, "--sweep-py-asks-for-the-usage"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, universal_newlines=True,
                               timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired) as e:
        raise SweepError("cannot run %s: %s" % (binary, e))
    usage = usage[usage.find("usage:"):] if "usage:" in usage else ""
    flags = {}
    for m in re.finditer(r"--([a-z0-9][a-z0-9-]*)( [A-Z_a-z.|,\[\]0-9]+)?", usage):
        value = m.group(2)
        flags[m.group(1)] = bool(value and not value.strip().startswith("["))
    for flag in ("source-dir", "scenarios", "no-csv", "output-dir"):
        if flag not in flags:
            raise SweepError("%s printed no usage naming --%s: is it teleop_sim?" % (binary, flag))
    return flags


def check_flags(sweep, flags):
    """Refuses flags teleop_sim does not know, and values that do not fit a flag's kind."""
    path = sweep["file"]
    for flag, values in sweep["axes"]:
        key = "%s: axes.%s" % (path, flag)
        if flag not in flags:
            raise SweepError("%s: teleop_sim has no flag --%s (its flags: %s)"
                             % (key, flag, ", ".join(sorted(flags))))
        if flags[flag] and any(isinstance(v, bool) for v in values):
            raise SweepError("%s: --%s takes a value; true/false is not one" % (key, flag))
        if not flags[flag] and not all(isinstance(v, bool) for v in values):
            raise SweepError("%s: --%s takes no value: sweep it with [false, true] (absent, "
                             "present)" % (key, flag))
    for a in sweep["args"]:
        if a.startswith("--") and a[2:].split("=", 1)[0] not in flags:
            raise SweepError("%s: args: teleop_sim has no flag %s (its flags: %s)"
                             % (path, a, ", ".join(sorted(flags))))


# ------------------------------------------------------------------------------ expansion
def name_part(text):
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "_"


def expand(sweep, paths, out):
    """The runs: [{line, name, task, axes, argv, output_dir}], line numbers from 1."""
    flags = [f for f, _ in sweep["axes"]]
    jobs, names = [], set()
    for point in itertools.product(*[values for _, values in sweep["axes"]]):
        for task in sweep["tasks"]:
            parts = ["%s-%s" % (f, name_part(flag_text(v).lower() if isinstance(v, bool)
                                                else flag_text(v)))
                     for f, v in zip(flags, point)]
            name = "__".join(parts + [task])
            if name in names:  # values that differ only in characters a folder name drops
                name += "__line%d" % (len(jobs) + 1)
            names.add(name)
            run_dir = os.path.join(out, "runs", name)
            argv = [paths.teleop_sim, "--source-dir", paths.source_dir, "--urdf-dir",
                    paths.urdf_dir, "--output-dir", run_dir, "--scenarios", task, "--no-csv"]
            for f, v in zip(flags, point):
                if isinstance(v, bool):
                    argv += ["--" + f] if v else []
                else:
                    argv += ["--" + f, flag_text(v)]
            argv += sweep["args"]
            jobs.append({"line": len(jobs) + 1, "name": name, "task": task,
                         "axes": dict(zip(flags, point)), "argv": argv, "output_dir": run_dir})
    return jobs


def jobs_path(out):
    return os.path.join(out, "jobs.jsonl")


def write_expansion(out, sweep, jobs):
    os.makedirs(os.path.join(out, "runs"), exist_ok=True)
    text = "".join(json.dumps(j) + "\n" for j in jobs)
    write_atomic(jobs_path(out), text)
    meta = {k: sweep[k] for k in ("name", "description", "file", "tasks", "axes", "args",
                                  "resources")}
    meta["runs"] = len(jobs)
    write_atomic(os.path.join(out, "sweep.json"), json.dumps(meta, indent=1) + "\n")
    return hashlib.sha256(text.encode()).hexdigest()


def write_atomic(path, text):
    tmp = "%s.tmp%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def load_jobs(path):
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise SweepError("cannot read %s: %s (expand the sweep first: sweep.py expand SWEEP "
                         "--output-dir OUT)" % (path, e.strerror))
    jobs = []
    for n, line in enumerate(raw.decode().splitlines(), 1):
        try:
            job = json.loads(line)
        except ValueError as e:
            raise SweepError("%s:%d: not a JSON line: %s" % (path, n, e))
        if job.get("line") != n:
            raise SweepError("%s:%d: holds line %r: the file was edited" % (path, n,
                                                                          job.get("line")))
        jobs.append(job)
    return jobs, hashlib.sha256(raw).hexdigest()


def load_meta(out):
    path = os.path.join(out, "sweep.json")
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise SweepError("cannot read %s: %s (is %s a sweep's output folder?)"
                         % (path, e.strerror, out))


def parse_lines(text, count):
    """--only: "3,5,7-9" -> [3, 5, 7, 8, 9], each within 1..count."""
    lines = set()
    for part in text.split(","):
        m = re.match(r"^\s*(\d+)\s*(?:-\s*(\d+)\s*)?$", part)
        if not m:
            raise SweepError("--only %s: expected line numbers, e.g. 3,5,7-9" % text)
        a, b = int(m.group(1)), int(m.group(2) or m.group(1))
        if a < 1 or b > count or a > b:
            raise SweepError("--only %s: the sweep has lines 1-%d" % (text, count))
        lines.update(range(a, b + 1))
    return sorted(lines)


def line_ranges(lines):
    """[1, 2, 3, 5] -> "1-3,5" (Slurm's --array form)."""
    parts = []
    for _, group in itertools.groupby(enumerate(lines), lambda p: p[1] - p[0]):
        g = [v for _, v in group]
        parts.append(str(g[0]) if len(g) == 1 else "%d-%d" % (g[0], g[-1]))
    return ",".join(parts)


# ------------------------------------------------------------------------------ one run
def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def run_state(job):
    """("done" | "failed" | "not run", what): whether job's folder holds a summary.json of a
    run of job's command."""
    d = job["output_dir"]
    args = read_json(os.path.join(d, "args.json"))
    if args is None:
        return "not run", "never started"
    if args.get("argv") != job["argv"]:
        return "not run", "its folder holds a run of other arguments"
    status = read_json(os.path.join(d, "status.json"))
    if status is None or status.get("argv") != job["argv"]:
        return "not run", "started, never finished (stopped, timed out or still running)"
    code = status.get("exit_status")
    if code not in OK_EXIT:
        return "failed", describe_exit(code)
    summary = read_json(os.path.join(d, "summary.json"))
    if not isinstance(summary, dict) or "rows" not in summary:
        return "failed", "exit status %s but no valid summary.json" % code
    return "done", "exit status %d" % code


def describe_exit(code):
    if isinstance(code, int) and code < 0:
        try:
            return "killed by %s" % signal.Signals(-code).name
        except ValueError:
            return "killed by signal %d" % -code
    return "exit status %s" % code


class LineBusy(Exception):
    pass


class Running:
    """A started teleop_sim run: its process (own process group), log and lock."""

    def __init__(self, job):
        self.job = job
        d = job["output_dir"]
        os.makedirs(d, exist_ok=True)
        self.lock = open(os.path.join(d, ".lock"), "w")
        try:
            fcntl.flock(self.lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            self.lock.close()
            if e.errno in (errno.EAGAIN, errno.EACCES):
                raise LineBusy("line %d is being run by another process (%s is locked)"
                               % (job["line"], d))
            raise
        for f in ("status.json", "summary.json", "teleop.log"):
            try:
                os.remove(os.path.join(d, f))
            except FileNotFoundError:
                pass
        write_atomic(os.path.join(d, "args.json"),
                     json.dumps({"line": job["line"], "axes": job["axes"], "task": job["task"],
                                 "argv": job["argv"]}, indent=1) + "\n")
        self.log = open(os.path.join(d, "teleop.log"), "w")
        self.start = time.monotonic()
        self.proc = subprocess.Popen(job["argv"], stdout=self.log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)

    def poll(self):
        return self.proc.poll()

    def finish(self):
        """Writes status.json; (ok, what)."""
        code = self.proc.wait()
        self.log.close()
        d = self.job["output_dir"]
        slurm = os.environ.get("SLURM_ARRAY_JOB_ID")
        status = {"argv": self.job["argv"], "exit_status": code,
                  "wall_s": round(time.monotonic() - self.start, 2),
                  "host": socket.gethostname(),
                  "slurm_job": "%s_%s" % (slurm, os.environ.get("SLURM_ARRAY_TASK_ID"))
                  if slurm else None,
                  "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        write_atomic(os.path.join(d, "status.json"), json.dumps(status, indent=1) + "\n")
        self.lock.close()
        state, what = run_state(self.job)
        return state == "done", what

    def stop(self):
        """Ends the run's process group (SIGTERM, SIGKILL after 5 s)."""
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
            except ProcessLookupError:
                pass
        self.log.close()
        self.lock.close()


def log_tail(path, n=LOG_TAIL_LINES):
    """The last n lines of a log, and before them its first line naming an error, if the tail
    does not hold it (teleop_sim prints its complaint above its usage text)."""
    try:
        with open(path, errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return ["(no log: %s)" % path]
    usage = [i for i, l in enumerate(lines) if l.startswith("usage:")]
    if usage:  # teleop_sim refused its arguments: its complaint is above its usage text
        lines = lines[:usage[-1]] + ["(teleop_sim's usage text)"]
    tail = lines[-n:]
    errors = [l for l in lines if re.search(r"^teleop_sim:|error|what\(\)|terminate", l, re.I)]
    if errors and errors[0] not in tail:
        tail = [errors[0], "..."] + tail
    return tail or ["(the log is empty)"]


def failure_report(failed, command_hint):
    """failed: [(job, what, log path)]; the text that ends a run with failures."""
    out = ["", "%d run%s failed:" % (len(failed), "" if len(failed) == 1 else "s")]
    for job, what, log in failed:
        axes = " ".join("%s=%s" % (k, flag_text(v)) for k, v in job["axes"].items())
        out += ["  line %d (%s, task=%s): %s" % (job["line"], axes, job["task"], what),
                "    command: %s" % shlex.join(job["argv"]),
                "    log: %s, last lines:" % log]
        out += ["      | " + l for l in log_tail(log)]
    out.append("rerun them alone: %s --only %s"
               % (command_hint, ",".join(str(j["line"]) for j, _, _ in failed)))
    return "\n".join(out)


# ------------------------------------------------------------------------------ progress
def clock(seconds):
    seconds = int(round(seconds))
    return "%d:%02d:%02d" % (seconds // 3600, seconds // 60 % 60, seconds % 60) \
        if seconds >= 3600 else "%d:%02d" % (seconds // 60, seconds % 60)


class Progress:
    """One line: done/total, failed, running, elapsed, ETA; rewritten in place on a terminal,
    printed whenever it changes otherwise (a log file)."""

    def __init__(self, total, already, stream=sys.stdout):
        self.total, self.already = total, already
        self.done, self.failed, self.running = already, 0, 0
        self.finished_here = 0
        self.start = time.monotonic()
        self.stream = stream
        self.tty = stream.isatty()
        self.last = None  # (done, failed) last printed
        self.last_text = None

    def text(self):
        elapsed = time.monotonic() - self.start
        remaining = self.total - self.done - self.failed
        if self.finished_here and remaining:
            eta = "ETA " + clock(elapsed / self.finished_here * remaining)
        else:
            eta = "ETA --:--" if remaining else "finished"
        width = 24
        filled = int(width * (self.done + self.failed) / max(1, self.total))
        return "[%s%s] %d/%d done%s, %d failed, %d running | %s elapsed, %s" % (
            "#" * filled, "." * (width - filled), self.done, self.total,
            " (%d before)" % self.already if self.already else "", self.failed, self.running,
            clock(elapsed), eta)

    def show(self, force=False):
        text = self.text()
        if self.tty:
            if force or text != self.last_text:
                cols = shutil.get_terminal_size((100, 20)).columns
                self.stream.write("\r" + text[:cols - 1] + "\033[K")
                self.stream.flush()
            self.last_text = text
        elif force or self.counts() != self.last:
            self.stream.write(text + "\n")
            self.stream.flush()
        self.last = self.counts()

    def counts(self):
        return self.done, self.failed

    def message(self, text):
        """A line above the progress line."""
        if self.tty:
            self.stream.write("\r\033[K")
        self.stream.write(text + "\n")
        self.show(force=True)

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


class Interrupted(Exception):
    pass


def raise_interrupted(signum, _frame):
    raise Interrupted(signal.Signals(signum).name)


def run_local(jobs, selected, parallel, force, command_hint):
    """Runs the selected lines not done yet, at most `parallel` at a time; the exit status."""
    todo, already = [], 0
    for job in selected:
        if not force and run_state(job)[0] == "done":
            already += 1
        else:
            todo.append(job)
    if not todo:
        print("nothing to run: all %d run%s done (--force runs them again)"
              % (len(selected), "s are" if len(selected) != 1 else " is"))
        return 0
    print("%d run%s to do, %d done before; at most %d at a time" % (
        len(todo), "" if len(todo) == 1 else "s", already, parallel), flush=True)
    progress = Progress(len(selected), already)
    running, failed = [], []
    pending = list(todo)
    old_term = signal.signal(signal.SIGTERM, raise_interrupted)
    try:
        progress.show(force=True)
        while pending or running:
            while pending and len(running) < parallel:
                job = pending.pop(0)
                try:
                    running.append(Running(job))
                except LineBusy as e:
                    failed.append((job, str(e), os.path.join(job["output_dir"], "teleop.log")))
                    progress.failed += 1
                    progress.message("line %d: %s" % (job["line"], e))
                except OSError as e:
                    raise SweepError("line %d: cannot start %s: %s"
                                     % (job["line"], job["argv"][0], e))
            progress.running = len(running)
            progress.show()
            time.sleep(0.2)
            for r in [r for r in running if r.poll() is not None]:
                running.remove(r)
                ok, what = r.finish()
                progress.running = len(running)
                progress.finished_here += 1
                if ok:
                    progress.done += 1
                else:
                    progress.failed += 1
                    failed.append((r.job, what, os.path.join(r.job["output_dir"],
                                                             "teleop.log")))
                    progress.message("line %d failed (%s): %s" % (r.job["line"], what,
                                                                 r.job["name"]))
                progress.running = len(running)
                progress.show()
    except (KeyboardInterrupt, Interrupted) as e:
        for r in running:
            r.stop()
        progress.close()
        print("interrupted (%s): %d run%s stopped; run the same command again to go on"
              % (e or "SIGINT", len(running), "" if len(running) == 1 else "s"))
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
    progress.close()
    if failed:
        failed.sort(key=lambda f: f[0]["line"])
        print(failure_report(failed, command_hint))
        return 1
    print("all %d runs done" % len(selected))
    return 0


def run_one_line(jobs_file, job, force):
    """run-line: one line in the foreground (a Slurm array task); the exit status."""
    state, what = run_state(job)
    if state == "done" and not force:
        print("line %d (%s): done before (%s); not run again" % (job["line"], job["name"], what))
        return 0
    print("line %d: %s\n  command: %s" % (job["line"], job["name"], shlex.join(job["argv"])),
          flush=True)
    try:
        r = Running(job)
    except LineBusy as e:
        print(str(e))
        return 1
    old_term = signal.signal(signal.SIGTERM, raise_interrupted)
    try:
        while r.poll() is None:
            time.sleep(0.2)
    except (KeyboardInterrupt, Interrupted) as e:
        r.stop()
        print("line %d: interrupted (%s, e.g. the time limit): teleop_sim stopped"
              % (job["line"], e or "SIGINT"))
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
    ok, what = r.finish()
    if ok:
        print("line %d: ok (%s, %.1f s)" % (job["line"], what, time.monotonic() - r.start))
        return 0
    out = os.path.dirname(jobs_file)
    meta = read_json(os.path.join(out, "sweep.json")) or {"file": "SWEEP"}
    print(failure_report([(job, what, os.path.join(job["output_dir"], "teleop.log"))],
                         "sweep.py run %s --output-dir %s" % (meta["file"], out)))
    return 1


# ------------------------------------------------------------------------------ Slurm
def slurm_command(cmd, what):
    try:
        return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              universal_newlines=True, timeout=60)
    except FileNotFoundError:
        raise SweepError("%s: %s is not installed here (is this a Slurm login node?)"
                         % (what, cmd[0]))
    except subprocess.TimeoutExpired:
        raise SweepError("%s: %s gave no answer within 60 s (is slurmctld up?)"
                         % (what, " ".join(cmd)))


def max_array_size():
    """The cluster's MaxArraySize (array indices must be below it); Slurm's default 1001."""
    try:
        out = subprocess.run(["scontrol", "show", "config"], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, universal_newlines=True,
                             timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return 1001
    m = re.search(r"^MaxArraySize\s*=\s*(\d+)", out, re.M)
    return int(m.group(1)) if m else 1001


def array_chunks(lines, limit):
    """[(offset, [index])]: array indices below limit, each line = offset + index."""
    if lines[-1] < limit:
        return [(0, lines)]
    chunks, rest = [], list(lines)
    while rest:
        offset = rest[0]
        chunk = [l for l in rest if l - offset < limit]
        chunks.append((offset, [l - offset for l in chunk]))
        rest = rest[len(chunk):]
    return chunks


def sbatch_script(out, sweep, res, partition, extra, array_spec, jobs_sha):
    lines = [
        "#!/bin/bash",
        "# Sweep %s (%s):" % (sweep["name"], sweep["file"]),
        "# a Slurm job array of teleop_sim runs, one array task per line of %s." % jobs_path(out),
        "# Written by scripts/sweep.py submit over the lines not done yet; submit again to run",
        "# what failed or did not finish.",
        "#SBATCH --job-name=sweep_%s" % sweep["name"],
        "#SBATCH --array=%s" % array_spec,
        "#SBATCH --cpus-per-task=%d" % res["cpus_per_task"],
        "#SBATCH --mem=%s" % res["mem"],
        "#SBATCH --time=%s" % res["time"],
        "#SBATCH --output=%s" % os.path.join(out, "logs", "%A_%a.log"),
        "#SBATCH --open-mode=append",
    ]
    if partition:
        lines.append("#SBATCH --partition=%s" % partition)
    lines += ["#SBATCH %s" % a for a in extra]
    lines += [
        "set -eu",
        "line=$(( SLURM_ARRAY_TASK_ID + ${SWEEP_LINE_OFFSET:-0} ))",
        "exec %s %s run-line %s \"$line\" --jobs-sha256 %s" % (
            shlex.quote(sys.executable), shlex.quote(os.path.abspath(__file__)),
            shlex.quote(jobs_path(out)), jobs_sha),
        "",
    ]
    return "\n".join(lines)


def submit(out, sweep, jobs, jobs_sha, opts):
    selected = [jobs[l - 1] for l in parse_lines(opts.only, len(jobs))] if opts.only else jobs
    pending = [j["line"] for j in selected if run_state(j)[0] != "done"]
    if re.search(r"\s", out):
        raise SweepError("--output-dir %s: Slurm's #SBATCH --output cannot hold a space" % out)
    if not pending:
        print("nothing to submit: all %d runs are done" % len(selected))
        return []
    res = sweep["resources"]
    partition = opts.partition or res["partition"]
    limit = 1001 if opts.dry_run else max_array_size()
    chunks = array_chunks(pending, limit)
    throttle = "%%%d" % opts.max_parallel if opts.max_parallel else ""
    specs = [line_ranges(idx) + throttle for _, idx in chunks]
    os.makedirs(os.path.join(out, "logs"), exist_ok=True)
    script = os.path.join(out, "sweep.sbatch")
    write_atomic(script, sbatch_script(out, sweep, res, partition, opts.sbatch_arg, specs[0],
                                       jobs_sha))
    os.chmod(script, 0o755)
    where = "lines %s" % line_ranges(pending)
    if opts.dry_run:
        print("wrote %s: a job array over %d run%s (%s); not submitted (--dry-run)"
              % (script, len(pending), "" if len(pending) == 1 else "s", where))
        if len(chunks) > 1:
            print("  (above MaxArraySize: %d arrays, the others with --array and "
                  "--export=ALL,SWEEP_LINE_OFFSET=N on sbatch's command line)" % len(chunks))
        return []
    arrays = []
    for i, (offset, indices) in enumerate(chunks):
        cmd = ["sbatch", "--parsable"]
        if len(chunks) > 1 or offset:
            cmd += ["--array=%s" % specs[i], "--export=ALL,SWEEP_LINE_OFFSET=%d" % offset]
        p = slurm_command(cmd + [script], "submit")
        if p.returncode != 0:
            raise SweepError("sbatch refused %s (exit status %d): %s%s" % (
                script, p.returncode, p.stderr.strip() or p.stdout.strip(),
                "; the arrays %s were submitted" % ",".join(a["job_id"] for a in arrays)
                if arrays else ""))
        arrays.append({"job_id": p.stdout.strip().split(";")[0], "offset": offset,
                       "lines": [offset + i for i in indices]})
    record = read_json(os.path.join(out, "slurm.json")) or {"submissions": []}
    record["submissions"].append({"arrays": arrays, "jobs_sha256": jobs_sha})
    write_atomic(os.path.join(out, "slurm.json"), json.dumps(record, indent=1) + "\n")
    ids = [a["job_id"] for a in arrays]
    print("submitted job array %s: %d run%s (%s); logs in %s" % (
        ",".join(ids), len(pending), "" if len(pending) == 1 else "s", where,
        os.path.join(out, "logs")), flush=True)
    return arrays


def count_array_tasks(job_text):
    """squeue's %i: "12_3" -> 1, "12_[4-7,9%2]" -> 5, "12" -> 1."""
    m = re.search(r"_\[([^\]]*)\]", job_text)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split("%")[0].split(","):
        a, _, b = part.partition("-")
        step = 1
        if ":" in b:
            b, s = b.split(":")
            step = int(s)
        n += (int(b) - int(a)) // step + 1 if b else 1
    return n


ACTIVE_STATES = ("PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED",
                 "REQUEUE_HOLD", "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT",
                 "RESV_DEL_HOLD", "STOPPED")


def queued_tasks(job_ids):
    """({active state: count}, {array task "J_i": final state}) from squeue, which keeps a
    finished job for MinJobAge (300 s by default); (None, None, error) when it does not answer."""
    active, final = {}, {}
    for job_id in job_ids:
        p = slurm_command(["squeue", "-h", "--states=all", "-j", job_id, "-o", "%i|%T"], "wait")
        if p.returncode != 0:
            if "Invalid job id" in p.stderr:  # finished and purged from slurmctld's memory
                continue
            return None, None, p.stderr.strip() or "exit status %d" % p.returncode
        for row in p.stdout.splitlines():
            if "|" not in row:
                continue
            text, state = row.split("|", 1)
            state = state.strip()
            if state in ACTIVE_STATES:
                active[state] = active.get(state, 0) + count_array_tasks(text)
            else:
                final[text.strip()] = state
    return active, final, ""


def sacct_states(job_ids):
    """{array task "J_i": (state, exit code)} from sacct when accounting is on; else {}."""
    try:
        p = subprocess.run(["sacct", "-n", "-P", "-X", "-j", ",".join(job_ids), "-o",
                            "JobID,State,ExitCode"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, universal_newlines=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return {}
    if p.returncode != 0:
        return {}
    return {r.split("|")[0]: tuple(r.split("|")[1:3]) for r in p.stdout.splitlines()
            if r.count("|") >= 2}


def wait(out, timeout_s, poll_s):
    record = read_json(os.path.join(out, "slurm.json"))
    if not record or not record.get("submissions"):
        raise SweepError("%s/slurm.json names no submitted array: submit first (sweep.py "
                         "submit SWEEP --output-dir %s)" % (out, out))
    sub = record["submissions"][-1]
    job_ids = [a["job_id"] for a in sub["arrays"]]
    jobs, sha = load_jobs(jobs_path(out))
    if sha != sub["jobs_sha256"]:
        raise SweepError("%s changed since the last submission (expanded again?): its array "
                         "tasks refuse to run; submit again" % jobs_path(out))
    mine = [jobs[l - 1] for a in sub["arrays"] for l in a["lines"]]
    progress = Progress(len(mine), 0)
    start = time.monotonic()
    squeue_silent_since = None
    print("waiting for job array %s (%d runs)" % (",".join(job_ids), len(mine)), flush=True)
    final = {}
    while True:
        states, ended, error = queued_tasks(job_ids)
        final.update(ended or {})
        now = time.monotonic()
        if states is None:
            squeue_silent_since = squeue_silent_since or now
            if now - squeue_silent_since > 120:
                progress.close()
                raise SweepError("wait: squeue has failed for 120 s: %s" % error)
        else:
            squeue_silent_since = None
        outcome = [run_state(j)[0] for j in mine]
        progress.done = outcome.count("done")
        progress.failed = outcome.count("failed")
        progress.finished_here = progress.done + progress.failed
        progress.running = (states or {}).get("RUNNING", 0)
        progress.show()
        if states == {}:
            break
        if timeout_s and now - start > timeout_s:
            progress.close()
            print("wait: gave up after %.0f s (--timeout): job array %s still has %s in the "
                  "queue" % (timeout_s, ",".join(job_ids), ", ".join(
                      "%d %s" % (n, s.lower()) for s, n in sorted((states or {}).items()))
                      or "tasks"))
            return 4
        time.sleep(poll_s)
    # The array has left the queue; a shared file system may show the last files late.
    deadline = time.monotonic() + 10
    while any(run_state(j)[0] == "not run" for j in mine) and time.monotonic() < deadline:
        time.sleep(1)
    progress.done = sum(1 for j in mine if run_state(j)[0] == "done")
    progress.failed = len(mine) - progress.done
    if progress.tty or progress.counts() != progress.last:
        progress.show(force=True)
    progress.close()
    return report_array(out, sub, mine, final)


def report_array(out, sub, mine, final):
    """final: {array task: its last state in squeue}; sacct's, where accounting is on, first."""
    failed = []
    job_ids = [a["job_id"] for a in sub["arrays"]]
    accounting = sacct_states(job_ids)
    for job in mine:
        state, what = run_state(job)
        if state == "done":
            continue
        task = task_of_line(sub, job["line"])
        log = os.path.join(job["output_dir"], "teleop.log")
        if task:
            acct = accounting.get(task)
            if acct:
                what += "; Slurm: %s, exit code %s" % acct
            elif task in final:
                what += "; Slurm: %s" % final[task]
            slurm_log = os.path.join(out, "logs", "%s.log" % task)
            what += "; Slurm's log: %s" % slurm_log
            if state == "not run":  # killed before teleop_sim ended: Slurm's log says why
                log = slurm_log
        failed.append((job, what, log))
    if failed:
        sweep_file = load_meta(out)["file"]
        print(failure_report(failed, "sweep.py run %s --output-dir %s" % (sweep_file, out)))
        print("or submit them again: sweep.py submit %s --output-dir %s (the lines not done)"
              % (sweep_file, out))
        return 1
    print("all %d runs of job array %s done" % (len(mine), ",".join(job_ids)))
    return 0


def task_of_line(sub, line):
    """The array task ("J_i") that ran a line of a submission."""
    for a in sub["arrays"]:
        if line in a["lines"]:
            return "%s_%d" % (a["job_id"], line - a["offset"])
    return None


# ------------------------------------------------------------------------------ merge
def merged_rows(meta, jobs):
    """(columns, rows, problems): one row per line, figures from its summary.json."""
    axis_names = [a for a, _ in meta["axes"]]
    summaries = {}
    for job in jobs:
        state, what = run_state(job)
        summaries[job["line"]] = (state, what, read_json(
            os.path.join(job["output_dir"], "summary.json")) if state == "done" else None)
    arms = sorted({r["arm"] for _, _, s in summaries.values() if s for r in s["rows"]})
    columns = axis_names + ["task", "status", "arms_counted", "mean_error_mm"] + \
        ["min_error_mm_%s" % a for a in arms] + ["latency_ms"] + \
        ["stops_%s" % k for k in STOP_KINDS] + \
        ["operator_reflexes", "mean_effort_n", "min_beta", "failed_tasks"]
    rows, problems = [], []
    for job in jobs:
        state, what, s = summaries[job["line"]]
        row = dict(job["axes"])
        row["task"] = job["task"]
        if s is None:
            row["status"] = state
            problems.append((job, state, what))
        else:
            row["status"] = "task failed" if s.get("failed_tasks") else "ok"
            by_arm = {r["arm"]: r for r in s["rows"]}
            row.update({"arms_counted": s["arms_counted"], "mean_error_mm": s["mean_error_mm"],
                        "latency_ms": s["mean_latency_ms"],
                        "operator_reflexes": s["operator_reflexes"],
                        "mean_effort_n": s["mean_effort_n"], "min_beta": s["min_beta"],
                        "failed_tasks": ";".join("%s@%s" % (f["task"], f["at_s"])
                                                 for f in s.get("failed_tasks", []))})
            for a in arms:
                row["min_error_mm_%s" % a] = by_arm[a]["min_error_mm"] if a in by_arm else ""
            for k in STOP_KINDS:
                row["stops_%s" % k] = s["stops"][k]
        rows.append(row)
    return columns, rows, problems


def cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return flag_text(v)


def write_csv(path, columns, rows):
    import csv
    import io
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([cell(r.get(c, "")) for c in columns])
    write_atomic(path, buf.getvalue())


def md_number(v, fmt):
    return fmt % v if isinstance(v, (int, float)) and not isinstance(v, bool) else cell(v)


def write_md(path, meta, columns, rows, problems, plots):
    axis_names = [a for a, _ in meta["axes"]]
    arm_cols = [c for c in columns if c.startswith("min_error_mm_")]
    head = axis_names + ["task", "status", "mean error [mm]"] + \
        ["min over shift %s [mm]" % c[len("min_error_mm_"):] for c in arm_cols] + \
        ["latency [ms]", "stops (t/v/f/c/o)", "operator reflexes", "mean operator force [N]",
         "min beta", "failed tasks"]
    out = ["# Sweep `%s`" % meta["name"], ""]
    if meta.get("description"):
        out += [meta["description"], ""]
    out += ["%d runs: %s x %d task%s (%s)%s. One run per row, `teleop_sim --scenarios TASK "
            "--no-csv` with the axes' flags; figures from each run's summary.json (means over "
            "the arms that perform the task, stops summed over the arms)." % (
                meta["runs"], " x ".join("%s %d" % (a, len(v)) for a, v in meta["axes"]),
                len(meta["tasks"]), "" if len(meta["tasks"]) == 1 else "s",
                ", ".join(meta["tasks"]),
                "; fixed arguments `%s`" % " ".join(meta["args"]) if meta["args"] else ""), "",
            "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        figures = r["status"] in ("ok", "task failed")
        cells = [cell(r[a]) for a in axis_names] + [r["task"], r["status"]]
        if figures:
            cells += [md_number(r["mean_error_mm"], "%.2f")] + \
                [md_number(r[c], "%.2f") for c in arm_cols] + \
                [md_number(r["latency_ms"], "%.0f"),
                 "/".join(cell(r["stops_%s" % k]) for k in STOP_KINDS),
                 cell(r["operator_reflexes"]), md_number(r["mean_effort_n"], "%.2f"),
                 md_number(r["min_beta"], "%.2f"), r["failed_tasks"].replace(";", ", ")]
        else:
            cells += [""] * (len(head) - len(cells))
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    if problems:
        out += ["## Missing or failed runs", "",
                "%d of %d runs have no figures:" % (len(problems), len(rows)), ""]
        for job, state, what in problems:
            out.append("- line %d, `%s`: %s (%s)" % (job["line"], job["name"], state, what))
        out.append("")
    else:
        out += ["All %d runs finished." % len(rows), ""]
    for axis, name in plots:
        out += ["![mean error and stops against %s](%s)" % (axis, name), ""]
    write_atomic(path, "\n".join(out))


def numeric_axes(meta):
    return [a for a, values in meta["axes"] if len(values) > 1 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)]


def plot_axis(out, meta, rows, axis):
    """OUT/merged_<axis>.png: mean error and avatar stops against axis, a column per task, a
    line per combination of the other axes' values."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.ticker import MaxNLocator
    others = [(a, v) for a, v in meta["axes"] if a != axis]
    xs = sorted(dict(meta["axes"])[axis])
    tasks = meta["tasks"]
    fig, grid = plt.subplots(2, len(tasks), figsize=(4.2 * len(tasks), 6.4), squeeze=False,
                             sharex=True)
    for col, task in enumerate(tasks):
        for combo in itertools.product(*[v for _, v in others]):
            key = dict(zip([a for a, _ in others], combo))
            label = ", ".join("%s=%s" % (a, cell(v)) for a, v in key.items()) or "runs"
            pts = {}
            for r in rows:
                if r["task"] == task and r["status"] in ("ok", "task failed") and all(
                        r[a] == v for a, v in key.items()):
                    pts[r[axis]] = r
            err = [pts[x]["mean_error_mm"] if x in pts else float("nan") for x in xs]
            stops = [sum(pts[x]["stops_%s" % k] for k in STOP_KINDS) if x in pts
                     else float("nan") for x in xs]
            grid[0][col].plot(xs, err, "o-", label=label)
            grid[1][col].plot(xs, stops, "o-", label=label)
        grid[0][col].set_title(task)
        grid[0][col].set_ylabel("mean error [mm]")
        grid[0][col].set_ylim(bottom=0)
        grid[1][col].set_ylabel("avatar stops (all reasons)")
        grid[1][col].set_xlabel(axis)
        top = 1.1 * max([1] + [np.nanmax(l.get_ydata()) for l in grid[1][col].lines
                               if np.isfinite(l.get_ydata()).any()])
        grid[1][col].set_ylim(-0.05 * top, top)  # a count: 0 at the bottom, visible
        grid[1][col].yaxis.set_major_locator(MaxNLocator(integer=True))
        for ax in grid[:, col]:
            ax.grid(True, alpha=0.3)
    grid[0][0].legend(fontsize=8)
    fig.suptitle("Sweep %s: mean error and stops against %s" % (meta["name"], axis))
    fig.tight_layout()
    name = "merged_%s.png" % name_part(axis)
    fig.savefig(os.path.join(out, name), dpi=90)
    plt.close(fig)
    return name


def merge(out):
    meta = load_meta(out)
    jobs, _ = load_jobs(jobs_path(out))
    columns, rows, problems = merged_rows(meta, jobs)
    write_csv(os.path.join(out, "merged.csv"), columns, rows)
    plots = [(a, plot_axis(out, meta, rows, a)) for a in numeric_axes(meta)]
    write_md(os.path.join(out, "merged.md"), meta, columns, rows, problems, plots)
    print("merged %d of %d runs into %s and %s%s" % (
        len(rows) - len(problems), len(rows), os.path.join(out, "merged.csv"),
        os.path.join(out, "merged.md"),
        "; plots: " + ", ".join(os.path.join(out, p) for _, p in plots) if plots else ""))
    if problems:
        print("%d run%s missing or failed (listed in merged.md):" % (
            len(problems), "" if len(problems) == 1 else "s"))
        for job, state, what in problems:
            print("  line %d, %s: %s (%s)" % (job["line"], job["name"], state, what))
        print("run them: sweep.py run %s --output-dir %s --only %s" % (
            meta["file"], out, ",".join(str(j["line"]) for j, _, _ in problems)))
        return 1
    return 0


def status(out):
    meta = load_meta(out)
    jobs, _ = load_jobs(jobs_path(out))
    by_state = {}
    for job in jobs:
        state, what = run_state(job)
        by_state.setdefault(state, []).append((job, what))
    print("sweep %s in %s: %d runs: %s" % (meta["name"], out, len(jobs), ", ".join(
        "%d %s" % (len(v), k) for k, v in sorted(by_state.items()))))
    for state in ("failed", "not run"):
        for job, what in by_state.get(state, []):
            print("  line %d, %s: %s (%s)" % (job["line"], job["name"], state, what))
    record = read_json(os.path.join(out, "slurm.json"))
    if record and record.get("submissions"):
        print("last Slurm submission: job array %s" % ",".join(
            a["job_id"] for a in record["submissions"][-1]["arrays"]))
    return 0 if len(by_state.get("done", [])) == len(jobs) else 1


# ------------------------------------------------------------------------------ main
class Paths:
    def __init__(self, opts):
        self.teleop_sim = os.path.abspath(opts.teleop_sim)
        self.source_dir = os.path.abspath(opts.source_dir)
        self.urdf_dir = os.path.abspath(opts.urdf_dir)


def prepare(opts):
    """expand, run and submit: the sweep validated, expanded and written to OUT."""
    paths = Paths(opts)
    out = os.path.abspath(opts.output_dir)
    sweep = load_sweep(resolve_sweep_path(opts.sweep), paths.source_dir)
    check_flags(sweep, teleop_sim_flags(paths.teleop_sim))
    if not os.path.isdir(paths.urdf_dir):
        raise SweepError("--urdf-dir %s is not a folder (build the package first)"
                         % paths.urdf_dir)
    jobs = expand(sweep, paths, out)
    jobs_sha = write_expansion(out, sweep, jobs)
    counts = " x ".join("%s %d" % (a, len(v)) for a, v in sweep["axes"])
    print("sweep %s: %d runs (%s x %d task%s) in %s" % (
        sweep["name"], len(jobs), counts, len(sweep["tasks"]),
        "" if len(sweep["tasks"]) == 1 else "s", jobs_path(out)), flush=True)
    return out, sweep, jobs, jobs_sha


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="sweep.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="`sweep.py COMMAND -h` lists a command's options.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def sweep_command(name, text):
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("sweep", metavar="SWEEP", help="a sweep file, or a name of config/sweeps/")
        p.add_argument("--output-dir", required=True, metavar="OUT")
        p.add_argument("--teleop-sim", default=DEFAULT_TELEOP_SIM, metavar="BIN")
        p.add_argument("--source-dir", default=ROOT, metavar="SRC")
        p.add_argument("--urdf-dir", default=DEFAULT_URDF_DIR, metavar="DIR")
        return p

    sweep_command("expand", "write OUT/jobs.jsonl, one line per run")
    p = sweep_command("run", "run the lines not done yet on this machine")
    p.add_argument("-j", "--jobs", type=int, default=0, metavar="N",
                   help="runs at a time (default: the cores / resources.cpus_per_task)")
    p.add_argument("--only", metavar="LINES", help="only these lines, e.g. 3,5,7-9")
    p.add_argument("--force", action="store_true", help="run lines that are done, again")
    p = sweep_command("submit", "submit the lines not done yet as a Slurm job array")
    p.add_argument("--partition", metavar="P", help="default: resources.partition, or the "
                   "cluster's default partition")
    p.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                   help="an #SBATCH line of the script, e.g. --sbatch-arg=--account=lab")
    p.add_argument("--max-parallel", type=int, default=0, metavar="K",
                   help="at most K array tasks at a time (--array=...%%K)")
    p.add_argument("--only", metavar="LINES", help="only these lines, e.g. 3,5,7-9")
    p.add_argument("--dry-run", action="store_true", help="write OUT/sweep.sbatch only")
    p.add_argument("--wait", action="store_true", help="then wait for the array (as `wait`)")
    p.add_argument("--timeout", type=float, default=0, metavar="S",
                   help="--wait: give up after S seconds (default: no bound)")
    p.add_argument("--poll", type=float, default=5.0, metavar="S")
    p = sub.add_parser("wait", help="wait for the last submitted array, then report it")
    p.add_argument("output_dir", metavar="OUT")
    p.add_argument("--timeout", type=float, default=0, metavar="S",
                   help="give up after S seconds (exit status 4; default: no bound)")
    p.add_argument("--poll", type=float, default=5.0, metavar="S", help="default 5 s")
    p = sub.add_parser("status", help="how many runs are done, failed, not run")
    p.add_argument("output_dir", metavar="OUT")
    p = sub.add_parser("merge", help="OUT/merged.csv, merged.md and the plots")
    p.add_argument("output_dir", metavar="OUT")
    p = sub.add_parser("run-line", help="run one line of OUT/jobs.jsonl (a Slurm array task)")
    p.add_argument("jobs", metavar="JOBS", help="OUT/jobs.jsonl")
    p.add_argument("line", type=int, metavar="LINE")
    p.add_argument("--jobs-sha256", metavar="H",
                   help="refuse to run when JOBS changed since the script was written")
    p.add_argument("--force", action="store_true")
    opts = parser.parse_args(argv)

    try:
        if opts.command == "expand":
            prepare(opts)
            return 0
        if opts.command == "run":
            out, sweep, jobs, _ = prepare(opts)
            parallel = opts.jobs or max(1, (os.cpu_count() or 1) //
                                        sweep["resources"]["cpus_per_task"])
            if parallel < 1:
                raise SweepError("-j %d: expected at least 1" % opts.jobs)
            selected = [jobs[l - 1] for l in parse_lines(opts.only, len(jobs))] \
                if opts.only else jobs
            hint = "sweep.py run %s --output-dir %s" % (opts.sweep, opts.output_dir)
            return run_local(jobs, selected, parallel, opts.force, hint)
        if opts.command == "submit":
            if opts.max_parallel < 0:
                raise SweepError("--max-parallel %d: expected at least 1" % opts.max_parallel)
            out, sweep, jobs, jobs_sha = prepare(opts)
            arrays = submit(out, sweep, jobs, jobs_sha, opts)
            if arrays and opts.wait:
                return wait(out, opts.timeout, opts.poll)
            return 0
        if opts.command == "wait":
            return wait(os.path.abspath(opts.output_dir), opts.timeout, opts.poll)
        if opts.command == "status":
            return status(os.path.abspath(opts.output_dir))
        if opts.command == "merge":
            return merge(os.path.abspath(opts.output_dir))
        if opts.command == "run-line":
            jobs, sha = load_jobs(os.path.abspath(opts.jobs))
            if opts.jobs_sha256 and sha != opts.jobs_sha256:
                raise SweepError("%s changed since its job array was written (expanded again?): "
                                 "line %d may be another run now; submit again"
                                 % (opts.jobs, opts.line))
            if not 1 <= opts.line <= len(jobs):
                raise SweepError("line %d: %s has lines 1-%d" % (opts.line, opts.jobs, len(jobs)))
            return run_one_line(os.path.abspath(opts.jobs), jobs[opts.line - 1], opts.force)
    except SweepError as e:
        print("sweep.py: %s" % e, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sweep.py: interrupted", file=sys.stderr)
        return 130
    return 2


if __name__ == "__main__":
    sys.exit(main())
