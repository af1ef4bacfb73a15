#!/usr/bin/env python3
"""Plots of the simulated teleoperation run (tools/teleop_sim output), after the paper's figures.

  fig08_prediction.png      predicted vs measured avatar joints (Fig. 8)
  fig09_effort.png          force the operator exerts on the arm, per task (Fig. 9)
  fig10_observer_<task>.png beta and the observer's bin amplitudes (Fig. 10)
  fig14_workspace.png       operator command vs avatar hand positions (Fig. 14)
  fig15_error_vs_shift.png  mean translation error vs time shift of the command (Fig. 15)

Usage: plot_teleop.py DIR   (the folder with <task>.csv and error_vs_shift.csv)
"""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path, stride=10):
    """Rows per side, every `stride`-th tick, numeric columns as floats."""
    sides = {"left": [], "right": []}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        counters = {"left": 0, "right": 0}
        for row in reader:
            side = row.pop("side")
            counters[side] += 1
            if counters[side] % stride:
                continue
            sides[side].append({k: float(v) for k, v in row.items()})
    return sides


def column(rows, key):
    return [r[key] for r in rows]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    tasks = sorted(p for p in glob.glob(os.path.join(folder, "*.csv"))
                   if not p.endswith("error_vs_shift.csv"))
    if not tasks:
        sys.exit("plot_teleop.py: no task CSV files in " + folder)
    data = {os.path.splitext(os.path.basename(p))[0]: load(p) for p in tasks}

    # Fig. 15: error vs shift.
    shift_path = os.path.join(folder, "error_vs_shift.csv")
    if os.path.exists(shift_path):
        curves = {}
        with open(shift_path, newline="") as f:
            for row in csv.DictReader(f):
                if row["error_mm"] in ("nan", ""):
                    continue
                curves.setdefault((row["task"], row["side"]), ([], []))
                curves[(row["task"], row["side"])][0].append(float(row["shift_ms"]))
                curves[(row["task"], row["side"])][1].append(float(row["error_mm"]))
        fig, ax = plt.subplots(figsize=(7, 4))
        for (task, side), (x, y) in sorted(curves.items()):
            ax.plot(x, y, label=f"{task} {side}")
        ax.set_xlabel("time shift of the command [ms]")
        ax.set_ylabel("mean translation error [mm]")
        ax.legend(fontsize=6, ncol=2)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(folder, "fig15_error_vs_shift.png"), dpi=120)
        plt.close(fig)

    # Fig. 10: observer, per task (right arm, which does the manipulation).
    for task, sides in data.items():
        rows = sides["right"]
        t = column(rows, "t")
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        for axis in "xyz":
            a1.plot(t, column(rows, "amp_" + axis), label="bin amplitude " + axis)
        a1.set_ylabel("DFT amplitude")
        a1.legend(fontsize=7)
        a1.grid(True, alpha=0.3)
        a2.plot(t, column(rows, "beta"), label="beta")
        a2.plot(t, [f / 20.0 for f in column(rows, "feedback_force_n")],
                label="|avatar F/T force| / 20 N", alpha=0.6)
        a2.set_ylabel("[1]")
        a2.set_xlabel("t [s]")
        a2.legend(fontsize=7)
        a2.grid(True, alpha=0.3)
        fig.suptitle(f"{task}: oscillation observer (right arm)")
        fig.tight_layout()
        fig.savefig(os.path.join(folder, f"fig10_observer_{task}.png"), dpi=120)
        plt.close(fig)

    # Fig. 9: operator effort per task and arm.
    fig, ax = plt.subplots(figsize=(7, 4))
    for task, sides in data.items():
        for side, style in (("left", "--"), ("right", "-")):
            rows = sides[side]
            ax.plot(column(rows, "t"), column(rows, "effort_n"), style, label=f"{task} {side}",
                    linewidth=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force on the operator arm [N]")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "fig09_effort.png"), dpi=120)
    plt.close(fig)

    # Fig. 8: predicted vs measured avatar joints, the task with the most joint motion.
    def motion(rows):
        return max(max(column(rows, f"q{j}_measured")) - min(column(rows, f"q{j}_measured"))
                   for j in range(1, 8))
    task = max(data, key=lambda k: motion(data[k]["right"]))
    rows = [r for r in data[task]["right"] if r["avatar_state"] > 0]
    fig, axes = plt.subplots(7, 1, sharex=True, figsize=(7, 9))
    for j in range(1, 8):
        axes[j - 1].plot(column(rows, "t"), column(rows, f"q{j}_measured"), label="measured")
        axes[j - 1].plot(column(rows, "t"), column(rows, f"q{j}_predicted"), "--",
                         label="predicted")
        axes[j - 1].set_ylabel(f"q{j} [rad]", fontsize=7)
        axes[j - 1].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{task}: predicted vs measured avatar joints (right arm)")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "fig08_prediction.png"), dpi=120)
    plt.close(fig)

    # Fig. 14: hand workspace, commanded (operator) vs reached (avatar), all tasks.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4))
    for side, colour in (("left", "tab:blue"), ("right", "tab:red")):
        cx, cy, cz, ax_, ay, az = [], [], [], [], [], []
        for sides in data.values():
            for r in sides[side]:
                if r["avatar_state"] == 0:
                    continue
                cx.append(r["cmd_x"]); cy.append(r["cmd_y"]); cz.append(r["cmd_z"])
                ax_.append(r["act_x"]); ay.append(r["act_y"]); az.append(r["act_z"])
        a1.plot(cy, cx, ".", color=colour, markersize=1, alpha=0.3, label=f"{side} command")
        a1.plot(ay, ax_, "-", color=colour, linewidth=0.5, label=f"{side} avatar")
        a2.plot(cx, cz, ".", color=colour, markersize=1, alpha=0.3)
        a2.plot(ax_, az, "-", color=colour, linewidth=0.5)
    a1.set_xlabel("y [m]"); a1.set_ylabel("x [m]"); a1.invert_xaxis(); a1.set_aspect("equal")
    a2.set_xlabel("x [m]"); a2.set_ylabel("z [m]"); a2.set_aspect("equal")
    a1.legend(fontsize=6)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle("hand positions in the torso frame: operator command vs avatar")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "fig14_workspace.png"), dpi=120)
    plt.close(fig)
    print("plots in " + folder)


if __name__ == "__main__":
    main()
