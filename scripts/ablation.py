#!/usr/bin/python3
"""The controller presets side by side, and each addition of `tuned` removed alone.

Runs tools/teleop_sim (every task of the main job, synchronized) with the `paper` preset and
with `tuned` less one addition of config/controllers/additions.yaml at a time (that addition's
keys at paper.yaml's values, written as a preset file of the run), reads each run's
summary.json, and writes two Markdown tables to OUT:
  presets.md   both presets per task and arm: tracking, latency, stops by reason, operator
               reflexes, operator effort, minimum beta;
  ablation.md  one row per addition: the figures of `tuned` without it, what it changes against
               `tuned`, and why it exists.
The `tuned` run is the main job's own (--tuned DIR, its summary.json) or is run here.

    scripts/ablation.py --teleop-sim BIN --source-dir SRC --urdf-dir URDF --output-dir OUT
                        [--tuned DIR] [--tare DIR] [--scenarios a,b,...] [--sim-arg=ARG ...]

--sim-arg: an argument given to every run (e.g. --sim-arg=--ft-calibration --sim-arg=DIR);
--tare DIR: a tuned run with the start-up tare instead of the calibration, reported beside the
`tuned` run in a third table, tare.md.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import yaml

STOP_KINDS = ("torque", "velocity", "force", "communication", "other")


def run_teleop_sim(args, controller, out_dir, label):
    """One teleop_sim run into out_dir (its log there); its summary.json as a dict."""
    os.makedirs(out_dir, exist_ok=True)
    command = [args.teleop_sim, "--source-dir", args.source_dir, "--urdf-dir", args.urdf_dir,
               "--output-dir", out_dir, "--controller", controller, "--no-csv"]
    if args.scenarios:
        command += ["--scenarios", args.scenarios]
    command += args.sim_arg
    start = time.monotonic()
    with open(os.path.join(out_dir, "teleop.log"), "w") as log:
        code = subprocess.call(command, stdout=log, stderr=subprocess.STDOUT)
    # 3: a task's simulation failed; the others ran and the summary says which (failed_tasks).
    if code not in (0, 3):
        sys.exit("ablation: teleop_sim failed (%d) for %s; see %s/teleop.log" %
                 (code, label, out_dir))
    print("  %-28s %5.1f s" % (label, time.monotonic() - start), flush=True)
    return load_summary(out_dir)


def load_summary(out_dir):
    path = os.path.join(out_dir, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit("ablation: cannot read %s: %s" % (path, e))


def stops_text(stops):
    return "/".join(str(stops[k]) for k in STOP_KINDS)


def stop_count(summary):
    return sum(summary["stops"][k] for k in STOP_KINDS)


def presets_table(tuned, paper):
    lines = [
        "| task | arm | mean error [mm] tuned / paper | min over shift [mm] | latency [ms] | "
        "stops (torque/vel/force/comm/other) | operator reflexes | mean operator force [N] | "
        "min beta |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    paper_rows = {(r["task"], r["arm"]): r for r in paper["rows"]}
    for t in tuned["rows"]:
        p = paper_rows.get((t["task"], t["arm"]))
        if p is None:
            continue
        lines.append(
            "| %s | %s | %.2f / %.2f | %.2f / %.2f | %d / %d | %s / %s | %d / %d | %.2f / %.2f | "
            "%.2f / %.2f |" % (
                t["task"], t["arm"], t["mean_error_mm"], p["mean_error_mm"], t["min_error_mm"],
                p["min_error_mm"], t["latency_ms"], p["latency_ms"], stops_text_row(t),
                stops_text_row(p), t["operator_reflexes"], p["operator_reflexes"],
                t["mean_effort_n"], p["mean_effort_n"], t["min_beta"], p["min_beta"]))
    lines.append(
        "| **all** | %d arms | **%.2f / %.2f** | | %.0f / %.0f | %s / %s | %d / %d | %.2f / %.2f | "
        "%.2f / %.2f |" % (
            tuned["arms_counted"], tuned["mean_error_mm"], paper["mean_error_mm"],
            tuned["mean_latency_ms"], paper["mean_latency_ms"], stops_text(tuned["stops"]),
            stops_text(paper["stops"]), tuned["operator_reflexes"], paper["operator_reflexes"],
            tuned["mean_effort_n"], paper["mean_effort_n"], tuned["min_beta"],
            paper["min_beta"]))
    return lines


def stops_text_row(row):
    return "/".join(str(v) for v in row["stops"])


def ablation_table(tuned, paper, rows):
    lines = [
        "| without | law | mean error [mm] | latency [ms] | avatar stops (t/v/f/c/o) | "
        "operator reflexes | mean operator force [N] | min beta | what it changes | why it "
        "exists |",
        "|---|---|---|---|---|---|---|---|---|---|",
        "| (nothing: tuned) | | %.2f | %.0f | %s | %d | %.2f | %.2f | | |" % (
            tuned["mean_error_mm"], tuned["mean_latency_ms"], stops_text(tuned["stops"]),
            tuned["operator_reflexes"], tuned["mean_effort_n"], tuned["min_beta"]),
    ]
    for addition, s in rows:
        lines.append("| %s | %s | %.2f | %.0f | %s | %d | %.2f | %.2f | %s | %s |" % (
            addition["name"], addition["law"], s["mean_error_mm"], s["mean_latency_ms"],
            stops_text(s["stops"]), s["operator_reflexes"], s["mean_effort_n"], s["min_beta"],
            change(tuned, s), addition["why"]))
    lines.append("| (everything: paper) | | %.2f | %.0f | %s | %d | %.2f | %.2f | %s | |" % (
        paper["mean_error_mm"], paper["mean_latency_ms"], stops_text(paper["stops"]),
        paper["operator_reflexes"], paper["mean_effort_n"], paper["min_beta"],
        change(tuned, paper)))
    return lines


def change(tuned, s):
    """What differs from tuned: error ratio, latency, stops, reflexes, effort (beyond noise)."""
    parts = []
    ratio = s["mean_error_mm"] / tuned["mean_error_mm"] if tuned["mean_error_mm"] > 0 else 1.0
    if abs(ratio - 1.0) >= 0.05:
        parts.append("error x%.2f" % ratio)
    if abs(s["mean_latency_ms"] - tuned["mean_latency_ms"]) >= 2.0:
        parts.append("latency %+.0f ms" % (s["mean_latency_ms"] - tuned["mean_latency_ms"]))
    stops = stop_count(s) - stop_count(tuned)
    if stops:
        parts.append("avatar stops %+d" % stops)
    reflexes = s["operator_reflexes"] - tuned["operator_reflexes"]
    if reflexes:
        parts.append("operator reflexes %+d" % reflexes)
    if tuned["mean_effort_n"] > 0:
        effort = s["mean_effort_n"] / tuned["mean_effort_n"]
        if abs(effort - 1.0) >= 0.1:
            parts.append("force x%.2f" % effort)
    if abs(s["min_beta"] - tuned["min_beta"]) >= 0.05:
        parts.append("min beta %+.2f" % (s["min_beta"] - tuned["min_beta"]))
    for failed in s.get("failed_tasks", []):
        parts.append("the simulation failed in %s at %.2f s" % (failed["task"], failed["at_s"]))
    return ", ".join(parts) if parts else "nothing beyond 5 %"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--teleop-sim", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--urdf-dir", required=True)
    parser.add_argument("--output-dir", required=True)
    parser.add_argument("--tuned", help="a tuned run's output folder (its summary.json)")
    parser.add_argument("--scenarios", help="tasks (default: teleop_sim's, the main job's)")
    parser.add_argument("--sim-arg", action="append", default=[],
                        help="an argument for every teleop_sim run")
    parser.add_argument("--tare", help="a tuned run with the tare (its summary.json)")
    args = parser.parse_args()
    controllers = os.path.join(args.source_dir, "config", "controllers")
    with open(os.path.join(controllers, "paper.yaml")) as f:
        paper_preset = yaml.safe_load(f)
    with open(os.path.join(controllers, "tuned.yaml")) as f:
        tuned_preset = yaml.safe_load(f)
    with open(os.path.join(controllers, "additions.yaml")) as f:
        additions = yaml.safe_load(f)

    print("Controller presets and the ablation (%d runs of every task):" %
          (len(additions) + (1 if args.tuned else 2)), flush=True)
    out = args.output_dir
    tuned = (load_summary(args.tuned) if args.tuned else
             run_teleop_sim(args, "tuned", os.path.join(out, "tuned"), "tuned"))
    paper = run_teleop_sim(args, "paper", os.path.join(out, "paper"), "paper")
    rows = []
    for addition in additions:
        preset = {section: dict(tuned_preset[section]) for section in tuned_preset}
        for section in ("operator_arm", "avatar_arm"):
            for key in addition.get(section, []):
                if key not in paper_preset.get(section, {}):
                    sys.exit("ablation: %s: paper.yaml has no %s/%s" %
                             (addition["name"], section, key))
                preset[section][key] = paper_preset[section][key]
        run_dir = os.path.join(out, "without_" + addition["name"])
        os.makedirs(run_dir, exist_ok=True)
        path = os.path.join(run_dir, "controller.yaml")
        with open(path, "w") as f:
            f.write("# tuned without %s (scripts/ablation.py)\n" % addition["name"])
            yaml.safe_dump(preset, f, sort_keys=False)
        rows.append((addition, run_teleop_sim(args, path, run_dir,
                                              "without " + addition["name"])))

    presets = ["### Controller presets: tuned / paper", "",
               "Every task of the main job with each preset (config/controllers/tuned.yaml, "
               "paper.yaml); the last row is the mean over the arms that perform a task and the "
               "sums of the stops.", ""] + presets_table(tuned, paper)
    ablation = ["### Ablation: tuned with one addition removed", "",
                "Each addition's keys (config/controllers/additions.yaml) at the paper's values, "
                "everything else tuned; means over the arms that perform a task, stops summed "
                "over the tasks.", ""] + ablation_table(tuned, paper, rows)
    if args.tare:
        tare = load_summary(args.tare)
        tare_lines = [
            "### F/T correction in the tasks: calibration / tare", "",
            "`tuned`, the sensors corrected by the least-squares calibration (the runs above) or "
            "by the start-up tare.", "",
            "| correction | mean error [mm] | latency [ms] | avatar stops (t/v/f/c/o) | "
            "operator reflexes | mean operator force [N] | min beta |",
            "|---|---|---|---|---|---|---|"]
        for name, run in (("calibration", tuned), ("tare", tare)):
            tare_lines.append("| %s | %.2f | %.0f | %s | %d | %.2f | %.2f |" % (
                name, run["mean_error_mm"], run["mean_latency_ms"], stops_text(run["stops"]),
                run["operator_reflexes"], run["mean_effort_n"], run["min_beta"]))
        with open(os.path.join(out, "tare.md"), "w") as f:
            f.write("\n".join(tare_lines) + "\n")
    else:
        tare_lines = []
    with open(os.path.join(out, "presets.md"), "w") as f:
        f.write("\n".join(presets) + "\n")
    with open(os.path.join(out, "ablation.md"), "w") as f:
        f.write("\n".join(ablation) + "\n")
    print("\n" + "\n\n".join("\n".join(t) for t in (presets, ablation, tare_lines) if t) + "\n")


if __name__ == "__main__":
    main()
