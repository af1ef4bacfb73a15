#!/usr/bin/python3
"""scripts/ablation.py runs, for each addition of config/controllers/additions.yaml, `tuned` with
exactly that addition's keys at paper.yaml's values, and tabulates what each run reports.

A stand-in for teleop_sim (written here, run in place of the real one) reads the preset file it
is given and reports, as its "mean error", 1 + how many keys of it hold the paper's value, and the preset
itself; the checks:
  - one run per addition, each with tuned's keys except the addition's, which are paper's;
  - every addition's row in ablation.md, with its law and its reason, and the runs' figures;
  - presets.md with both presets per task and arm;
  - a run whose task's simulation failed (teleop_sim's exit status 3) is reported in its row, and
    a run that fails otherwise stops the ablation naming it.

    /usr/bin/python3 test/scripts/test_ablation.py --junit FILE
"""
import json
import os
import subprocess
import sys
import tempfile

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_test_support import run_cases, script_arguments  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
CONTROLLERS = os.path.join(ROOT, "config", "controllers")

STAND_IN = r'''#!/usr/bin/python3
import json, os, sys
import yaml
args = sys.argv[1:]
value = lambda flag: args[args.index(flag) + 1]
source, out, controller = value("--source-dir"), value("--output-dir"), value("--controller")
path = controller if controller.endswith(".yaml") else os.path.join(
    source, "config", "controllers", controller + ".yaml")
preset = yaml.safe_load(open(path))
paper = yaml.safe_load(open(os.path.join(source, "config", "controllers", "paper.yaml")))
at_paper = sum(1 for s in preset for k, v in preset[s].items() if paper[s][k] == v)
fail = os.environ.get("STAND_IN_FAIL", "")
failed = [{"task": "vase_place_harsh", "at_s": 4.5}] if fail and fail in path else []
if fail == "all" and "without_" in path:
    sys.exit(1)
row = lambda task, arm: {"task": task, "arm": arm, "mean_error_mm": 1.0 + at_paper,
                         "min_error_mm": 1.0, "latency_ms": 5, "max_prediction_error_rad": 0.0,
                         "mean_effort_n": 2.0, "min_beta": 1.0, "stops": [0, at_paper, 0, 0, 0],
                         "operator_reflexes": 0}
json.dump({"controller": controller, "arms_counted": 2, "mean_error_mm": 1.0 + at_paper,
           "mean_latency_ms": 6.0, "mean_effort_n": 2.0, "min_beta": 1.0,
           "stops": {"torque": 0, "velocity": at_paper, "force": 0, "communication": 0,
                     "other": 0},
           "operator_reflexes": 0, "failed_tasks": failed, "preset": preset,
           "rows": [row("puzzle", "left"), row("puzzle", "right")]},
          open(os.path.join(out, "summary.json"), "w"))
sys.exit(3 if failed else 0)
'''


def load(name):
    with open(os.path.join(CONTROLLERS, name)) as f:
        return yaml.safe_load(f)


def run_ablation(tmp, env_extra=None):
    stand_in = os.path.join(tmp, "teleop_sim")
    with open(stand_in, "w") as f:
        f.write(STAND_IN)
    os.chmod(stand_in, 0o755)
    out = os.path.join(tmp, "out")
    env = dict(os.environ, **(env_extra or {}))
    proc = subprocess.run(
        ["/usr/bin/python3", os.path.join(ROOT, "scripts", "ablation.py"), "--teleop-sim",
         stand_in, "--source-dir", ROOT, "--urdf-dir", tmp, "--output-dir", out],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
    return proc, out


def each_addition_is_taken_back_alone(case):
    paper, tuned, additions = load("paper.yaml"), load("tuned.yaml"), load("additions.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        proc, out = run_ablation(tmp)
        if proc.returncode != 0:
            case.failure = "ablation.py failed:\n" + proc.stdout
            return
        ablation = open(os.path.join(out, "ablation.md")).read()
        presets = open(os.path.join(out, "presets.md")).read()
        problems = []
        # tuned keeps some of the paper's values (feedback_gain 1, ...): they count in every run
        same = sum(1 for s in tuned for k, v in tuned[s].items() if paper[s][k] == v)
        for addition in additions:
            with open(os.path.join(out, "without_" + addition["name"], "summary.json")) as f:
                preset = json.load(f)["preset"]
            expected = {s: dict(tuned[s]) for s in tuned}
            for section in ("operator_arm", "avatar_arm"):
                for key in addition.get(section, []):
                    expected[section][key] = paper[section][key]
            if preset != expected:
                problems.append("%s: ran %s" % (addition["name"], preset))
            row = [l for l in ablation.splitlines() if l.startswith("| %s |" % addition["name"])]
            keys = sum(len(addition.get(s, [])) for s in ("operator_arm", "avatar_arm"))
            if len(row) != 1 or addition["why"] not in row[0] or addition["law"] not in row[0] \
                    or "| %.2f |" % (1.0 + same + keys) not in row[0]:
                problems.append("%s: row %s" % (addition["name"], row))
        n_keys = sum(len(paper[s]) for s in paper)
        if "| (everything: paper) | | %.2f |" % (1.0 + n_keys) not in ablation:
            problems.append("no paper row with its %d keys at the paper's values" % n_keys)
        for arm in ("left", "right"):
            if "| puzzle | %s |" % arm not in presets:
                problems.append("presets.md has no puzzle %s row" % arm)
        case.output = ablation
        case.failure = "\n".join(problems) if problems else None


def a_failed_task_is_reported_and_a_failed_run_stops_the_ablation(case):
    with tempfile.TemporaryDirectory() as tmp:
        proc, out = run_ablation(tmp, {"STAND_IN_FAIL": "without_goal_extrapolation"})
        if proc.returncode != 0:
            case.failure = "ablation.py failed on a run with a failed task:\n" + proc.stdout
            return
        row = [l for l in open(os.path.join(out, "ablation.md")).read().splitlines()
               if l.startswith("| goal_extrapolation |")]
        if not row or "the simulation failed in vase_place_harsh at 4.50 s" not in row[0]:
            case.failure = "the failed task is not in its row: %s" % row
            return
    with tempfile.TemporaryDirectory() as tmp:
        proc, _ = run_ablation(tmp, {"STAND_IN_FAIL": "all"})
        if proc.returncode == 0 or "teleop_sim failed (1) for without command_gain" not in proc.stdout:
            case.failure = "a failing run did not stop the ablation naming it (%d):\n%s" % (
                proc.returncode, proc.stdout)


def main():
    junit, _ = script_arguments(__doc__, needs_build_dir=False)
    return run_cases(junit, "ablation",
                     [("each_addition_is_taken_back_alone", each_addition_is_taken_back_alone),
                      ("a_failed_task_is_reported_and_a_failed_run_stops_the_ablation",
                       a_failed_task_is_reported_and_a_failed_run_stops_the_ablation)])


if __name__ == "__main__":
    sys.exit(main())
