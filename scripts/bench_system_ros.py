#!/usr/bin/python3
"""The running system's figures of the performance table (issue #9), measured on a live
`sim.launch` in real time; started by scripts/bench_system_ros.sh, which owns the master and the
launch.

Measures, over a window of teleoperation (both avatar arms FOLLOWING):
  - command-to-torque latency, per arm, from <avatar>/<side>/feedback: header.stamp (the avatar
    tick whose state the torque answered; the torque is published in that tick) minus
    last_command_stamp (the operator tick that computed the pose command from its newest F/T
    sample). Both plants stamp with the same wall clock (real time, one machine). Per torque (the
    age of the command in each torque) and per command (the delay until its first torque);
  - the age of the operator's F/T sample at that operator tick (the "F/T sample age ..." keys of
    the operator arms' diagnostics), the controllers' update cost (the "update cost ..." keys) and
    each plant loop's 1 kHz period error and wake-up lateness (the plants' "loop period error ..."
    and "loop wake-up lateness ..." keys), from /diagnostics, each status a window of about 1 s;
  - VmRSS / VmHWM of each nodelet manager (pids through the master's getPid), beside a bare
    nodelet manager started by the shell script as the reference;
  - the load average before (from the shell) and after.
Prints a Markdown table; writes the raw figures as YAML to --out.
"""
import argparse
import json
import os
import sys
import threading
import time
import xmlrpc.client

import rospy
import yaml
from diagnostic_msgs.msg import DiagnosticArray

from avatar_telemanip.msg import AvatarFeedback

SIDES = ("right", "left")
CALLER = "/bench_system_probe"
REFLEX_NAMES = {0: "none", 1: "joint torque", 2: "joint velocity", 3: "Cartesian force",
                4: "communication", 5: "joint limit", 6: "Cartesian torque"}  # ArmState.REFLEX_*
STATE_NAMES = {AvatarFeedback.STATE_HOLDING: "HOLDING", AvatarFeedback.STATE_FADING_IN: "FADING_IN",
               AvatarFeedback.STATE_FOLLOWING: "FOLLOWING", AvatarFeedback.STATE_STOPPED: "STOPPED"}


def percentile(values, q):
    """The q-quantile (nearest rank) of a list, or nan."""
    if not values:
        return float("nan")
    s = sorted(values)
    rank = max(1, int(-(-q * len(s) // 1)))  # ceil(q * n)
    return s[min(rank, len(s)) - 1]


def summary_us(values_ns):
    us = [v * 1e-3 for v in values_ns]
    return {"samples": len(us), "median_us": percentile(us, 0.5), "p99_us": percentile(us, 0.99),
            "max_us": max(us) if us else float("nan"), "min_us": min(us) if us else float("nan")}


class Probe:
    def __init__(self, avatar_ns, operator_ns):
        self.lock = threading.Lock()
        self.recording = False
        self.state = {s: None for s in SIDES}
        self.feedback = {s: [] for s in SIDES}  # (stamp_ns, last_command_stamp_ns, seq, state)
        self.diagnostics = {}  # status name -> list of dicts of the keys
        self.scheduling = {}  # status name -> {"<role> thread scheduling[ problem]": text}
        self.subs = [rospy.Subscriber(f"{avatar_ns}/{s}/feedback", AvatarFeedback,
                                      self.on_feedback, callback_args=s, queue_size=2000,
                                      tcp_nodelay=True) for s in SIDES]
        self.subs.append(rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics,
                                          queue_size=100))

    def on_feedback(self, msg, side):
        self.state[side] = msg.state
        if self.recording:
            self.feedback[side].append((msg.header.stamp.to_nsec(), msg.last_command_stamp.to_nsec(),
                                        msg.last_command_seq, msg.state, msg.stop_reason))

    def on_diagnostics(self, msg):
        if not self.recording:
            return
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if ("update cost median [us]" not in values
                    and "loop period error median [us]" not in values):
                continue
            row = {"_t": time.monotonic()}
            with self.lock:
                self.scheduling[status.name] = {k: v for k, v in values.items()
                                                if k.endswith(("scheduling", "scheduling problem"))}
            for key, value in values.items():
                if key.startswith(("update cost", "F/T sample age", "loop period error",
                                   "loop wake-up lateness", "loop tick cost",
                                   "commands superseded", "pose commands sent",
                                   "commands lost", "commands accepted")) \
                        or key.endswith("reflex stops") \
                        or key == "loop rate [Hz]":
                    try:
                        row[key] = float(value)
                    except ValueError:
                        row[key] = float("nan")
            with self.lock:
                self.diagnostics.setdefault(status.name, []).append(row)


def manager_memory(names):
    """{name: {pid, VmRSS_kB, VmHWM_kB}} of each node through the master's getPid."""
    master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
    out = {}
    for name in names:
        entry = {"pid": None}
        try:
            code, _, uri = master.lookupNode(CALLER, name)
            if code == 1:
                code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(CALLER)
                if code == 1:
                    entry["pid"] = pid
                    with open(f"/proc/{pid}/status") as f:
                        for line in f:
                            key, _, value = line.partition(":")
                            if key in ("VmRSS", "VmHWM"):
                                entry[key + "_kB"] = int(value.split()[0])
        except (OSError, xmlrpc.client.Error) as e:
            entry["error"] = str(e)
        out[name] = entry
    return out


def machine_counters():
    """(context switches, busy jiffies, all jiffies) of the whole machine since boot (/proc/stat)."""
    ctxt, busy, total = 0, 0, 0
    with open("/proc/stat") as f:
        for line in f:
            fields = line.split()
            if fields[0] == "ctxt":
                ctxt = int(fields[1])
            elif fields[0] == "cpu":
                values = [int(x) for x in fields[1:11]]
                total = sum(values)
                busy = total - values[3] - values[4]  # idle, iowait
    return ctxt, busy, total


def process_counters(pid):
    """(context switches, voluntary ones, CPU seconds) summed over the threads of pid."""
    switches, voluntary, cpu_s = 0, 0, 0.0
    tick = os.sysconf("SC_CLK_TCK")
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                with open(f"/proc/{pid}/task/{tid}/status") as f:
                    for line in f:
                        if line.startswith("voluntary_ctxt_switches"):
                            n = int(line.split()[1])
                            switches += n
                            voluntary += n
                        elif line.startswith("nonvoluntary_ctxt_switches"):
                            switches += int(line.split()[1])
                with open(f"/proc/{pid}/task/{tid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                    cpu_s += (int(fields[11]) + int(fields[12])) / tick
            except OSError:
                continue  # a thread that ended
    except OSError:
        pass
    return switches, voluntary, cpu_s


def loadavg():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


def fmt(x, digits=1):
    return "-" if x is None or x != x else f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0, help="[s] of teleoperation measured")
    ap.add_argument("--follow-timeout", type=float, default=180.0,
                    help="[s] wall to wait for both avatar arms FOLLOWING")
    ap.add_argument("--avatar-ns", default="/avatar")
    ap.add_argument("--operator-ns", default="/operator")
    ap.add_argument("--managers", default="/avatar/manager,/operator/manager")
    ap.add_argument("--reference-manager", default="/bench_reference_manager")
    ap.add_argument("--load-before", default="", help="the load average before the launch")
    ap.add_argument("--out", default="", help="YAML of the raw figures")
    ap.add_argument("--isolated", action="append", default=[],
                    help="avatar=<json> or operator=<json>: Google Benchmark output of the "
                         "controller's tick alone (bench_*_arm_controller), the reference")
    args = ap.parse_args(rospy.myargv()[1:])

    rospy.init_node("bench_system_probe", disable_signals=True)
    probe = Probe(args.avatar_ns, args.operator_ns)

    t0 = time.monotonic()
    while not all(probe.state[s] == AvatarFeedback.STATE_FOLLOWING for s in SIDES):
        if time.monotonic() - t0 > args.follow_timeout:
            print(f"bench_system_ros.py: no teleoperation within {args.follow_timeout:.0f} s "
                  f"(avatar feedback states {probe.state})", file=sys.stderr)
            return 1
        time.sleep(0.2)
    waited_s = time.monotonic() - t0
    print(f"bench_system_ros.py: both avatar arms FOLLOWING after {waited_s:.1f} s; measuring "
          f"{args.duration:.0f} s", file=sys.stderr)
    managers = [m for m in args.managers.split(",") if m]
    memory_start = manager_memory(managers + [args.reference_manager])
    pids = dict((m, memory_start.get(m, {}).get("pid")) for m in managers)
    counters_start = dict((m, process_counters(p)) for m, p in pids.items() if p)
    machine_start = machine_counters()
    probe.recording = True
    time.sleep(args.duration)
    probe.recording = False
    machine_end = machine_counters()
    counters_end = dict((m, process_counters(p)) for m, p in pids.items() if p)
    time.sleep(0.2)  # callbacks in flight
    memory_end = manager_memory(managers + [args.reference_manager])
    load_after = loadavg()
    for sub in probe.subs:
        sub.unregister()

    # --- command-to-torque ------------------------------------------------------------------
    latency = {}
    first = {}
    not_following = {}
    skipped = {}
    transitions = {}
    state_ticks = {s: {name: 0 for name in STATE_NAMES.values()} for s in SIDES}
    for side in SIDES:
        transitions[side] = []
        previous = None
        for stamp, _, _, state, stop_reason in probe.feedback[side]:
            if state != previous:
                transitions[side].append([stamp * 1e-9, int(state), int(stop_reason)])
                previous = state
        for r in probe.feedback[side]:
            state_ticks[side][STATE_NAMES.get(r[3], str(r[3]))] += 1
        # Torques that follow the commands: FOLLOWING and FADING_IN (HOLDING and STOPPED keep the
        # last command's stamp while they apply none).
        rows = [r for r in probe.feedback[side]
                if r[1] > 0 and r[3] in (AvatarFeedback.STATE_FOLLOWING,
                                         AvatarFeedback.STATE_FADING_IN)]
        not_following[side] = len(probe.feedback[side]) - len(rows)
        latency[side] = [r[0] - r[1] for r in rows]
        by_seq = {}
        for stamp, command, seq, _, _ in rows:
            by_seq[seq] = min(by_seq.get(seq, stamp - command), stamp - command)
        first[side] = list(by_seq.values())
        seqs = sorted(by_seq)
        skipped[side] = (seqs[-1] - seqs[0] + 1 - len(seqs)) if seqs else 0
    lat = {s: summary_us(latency[s]) for s in SIDES}
    lat_first = {s: summary_us(first[s]) for s in SIDES}

    # --- update cost ----------------------------------------------------------------------
    def windows(rows, what):
        rows = [r for r in rows if r.get(what + " samples", 0) > 0]
        if not rows:
            return None
        return {
            "windows": len(rows),
            "samples": int(sum(r[what + " samples"] for r in rows)),
            "median_of_window_medians_us": percentile([r[what + " median [us]"] for r in rows],
                                                      0.5),
            "median_of_window_p99_us": percentile([r[what + " p99 [us]"] for r in rows], 0.5),
            "max_of_window_p99_us": max(r[what + " p99 [us]"] for r in rows),
            "max_us": max(r[what + " max [us]"] for r in rows),
            "max_since_start_us": max(r[what + " max since start [us]"] for r in rows),
            "loop_rate_hz_median": percentile([r.get("loop rate [Hz]", float("nan"))
                                               for r in rows], 0.5),
        }

    cost = {}
    ft_age = {}
    loop_error = {}
    for name, rows in sorted(probe.diagnostics.items()):
        e = windows(rows, "loop period error")
        if e:
            loop_error[name] = (e, windows(rows, "loop wake-up lateness"),
                                windows(rows, "loop tick cost"))
        c = windows(rows, "update cost")
        if c:
            cost[name] = c
        a = windows(rows, "F/T sample age")
        if a:
            side = "left" if "left" in name else "right"
            ft_age[side] = dict(a, status=name)

    # --- table ----------------------------------------------------------------------------
    goal_link_us = 300.0  # loopback p99 goal between managers (issue #9)
    tick_us = 1000.0      # the avatar's 1 kHz tick: a command waits for the next avatar state
    goal_e2e_us = tick_us + goal_link_us
    goals_cost = {"avatar": 10.0, "operator": 40.0}  # medians, doc/performance.md (isolated benchmarks)
    isolated = {}
    for item in args.isolated:
        kind, _, path = item.partition("=")
        try:
            with open(path) as f:
                for b in json.load(f).get("benchmarks", []):
                    if b.get("name", "").startswith(("BM_AvatarArmControllerTick",
                                                     "BM_OperatorTickAllTerms")):
                        isolated[kind] = b
        except (OSError, ValueError):
            pass

    print()
    print(f"Measured {args.duration:.0f} s of `sim.launch scenario:=free_motion` (real time) "
          f"after both avatar arms were FOLLOWING ({waited_s:.0f} s after the launch).")
    print(f"Load average before the launch: {args.load_before or 'n/a'}; after the window: "
          f"{' '.join(f'{x:.2f}' for x in load_after)} (nproc {os.cpu_count()}).")
    print()
    print("| figure | measured | reference / goal | ratio |")
    print("|---|---|---|---:|")
    for side in SIDES:
        s = lat[side]
        print(f"| command-to-torque, {side}: operator tick -> avatar torque, per torque "
              f"({s['samples']} ticks) | median {fmt(s['median_us'])} / p99 {fmt(s['p99_us'])} / "
              f"max {fmt(s['max_us'])} us | p99 goal {goal_e2e_us:.0f} us (one avatar tick + "
              f"loopback p99 goal {goal_link_us:.0f} us) | {fmt(s['p99_us'] / goal_e2e_us, 2)} |")
    for side in SIDES:
        s = lat_first[side]
        print(f"| command-to-torque, {side}: per command, until its first torque "
              f"({s['samples']} commands, {skipped[side]} never applied) | median "
              f"{fmt(s['median_us'])} / p99 {fmt(s['p99_us'])} / max {fmt(s['max_us'])} us | "
              f"p99 goal {goal_e2e_us:.0f} us | {fmt(s['p99_us'] / goal_e2e_us, 2)} |")
    for side in SIDES:
        a = ft_age.get(side)
        if not a:
            print(f"| operator {side} F/T sample age at its tick | missing | at most 2000 us | - |")
            continue
        print(f"| operator {side} F/T sample age at its tick (the state's stamp minus the sample's; "
              f"{a['samples']} ticks) | median {fmt(a['median_of_window_medians_us'])} / p99 "
              f"{fmt(a['median_of_window_p99_us'])} (worst window {fmt(a['max_of_window_p99_us'])})"
              f" / max {fmt(a['max_us'])} us | 500 Hz sensor: 2000 us | "
              f"{fmt(a['median_of_window_p99_us'] / 2000.0, 2)} |")
    for side in SIDES:
        s, a = lat[side], ft_age.get(side)
        if not a:
            continue
        med = s["median_us"] + a["median_of_window_medians_us"]
        p99 = s["p99_us"] + a["median_of_window_p99_us"]
        worst = s["max_us"] + a["max_us"]
        goal = goal_e2e_us + 2000.0
        print(f"| F/T sample -> avatar torque, {side} (sums of the two rows above: not a measured "
              f"distribution) | median {fmt(med)} / p99 {fmt(p99)} / max {fmt(worst)} us | p99 "
              f"goal {goal:.0f} us (F/T period + one avatar tick + loopback p99 goal) | "
              f"{fmt(p99 / goal, 2)} |")
    for name, c in cost.items():
        kind = "avatar" if "avatar" in name else "operator"
        goal = goals_cost[kind]
        iso = isolated.get(kind)
        if iso:
            reference = (f"alone, same run ({iso['name'].split('/')[0]}): median "
                         f"{fmt(iso['median_us'])} / p99 {fmt(iso['p99_us'])} us; goal median "
                         f"{goal:.0f} us")
            ratio = f"{fmt(c['median_of_window_medians_us'] / iso['median_us'], 2)} x alone"
        else:
            reference = f"goal median {goal:.0f} us (doc/performance.md, the controller alone)"
            ratio = f"{fmt(c['median_of_window_medians_us'] / goal, 2)} x goal"
        print(f"| update cost, {name} ({c['windows']} windows of ~1 s, {c['samples']} ticks, loop "
              f"{fmt(c['loop_rate_hz_median'], 0)} Hz) | median "
              f"{fmt(c['median_of_window_medians_us'])} / p99 {fmt(c['median_of_window_p99_us'])} "
              f"(worst window {fmt(c['max_of_window_p99_us'])}) / max {fmt(c['max_us'])} us | "
              f"{reference} | {ratio} |")
    goal_loop_us = 200.0  # 1 kHz period error p99 goal (issue #9)
    for name, (e, late, cost_of_tick) in loop_error.items():
        late_text = ""
        if late:
            late_text = (f"; wake-up lateness median {fmt(late['median_of_window_medians_us'])} / "
                         f"p99 {fmt(late['median_of_window_p99_us'])} / max "
                         f"{fmt(late['max_us'])} us")
        if cost_of_tick:
            late_text += (f"; tick (step and publishes) median "
                          f"{fmt(cost_of_tick['median_of_window_medians_us'])} / p99 "
                          f"{fmt(cost_of_tick['median_of_window_p99_us'])} / max "
                          f"{fmt(cost_of_tick['max_us'])} us")
        print(f"| 1 kHz loop period error, {name} ({e['windows']} windows of ~1 s, {e['samples']} "
              f"ticks, loop {fmt(e['loop_rate_hz_median'], 0)} Hz) | median "
              f"{fmt(e['median_of_window_medians_us'])} / p99 {fmt(e['median_of_window_p99_us'])} "
              f"(worst window {fmt(e['max_of_window_p99_us'])}) / max {fmt(e['max_us'])} us"
              f"{late_text} | p99 goal {goal_loop_us:.0f} us | "
              f"{fmt(e['median_of_window_p99_us'] / goal_loop_us, 2)} |")
    # Reflex stops per arm over the window: the plants' counters, last report minus first.
    reflex_stops = {}
    for name, rows in sorted(probe.diagnostics.items()):
        if "plant" not in name:
            continue
        station = "avatar" if "avatar" in name else "operator"
        for side in SIDES:
            key = f"{side} reflex stops"
            counts = [r[key] for r in rows if key in r and r[key] == r[key]]
            if counts:
                reflex_stops[f"{station} {side}"] = int(counts[-1] - counts[0])
    if reflex_stops:
        print(f"| reflex stops in the window, per arm (the plants' counters) | "
              + ", ".join(f"{k} {v}" for k, v in sorted(reflex_stops.items()))
              + " | 0 | - |")
    def delta(rows, prefix):
        values = [v for r in rows for k, v in r.items()
                  if k.startswith(prefix) and k != "_t" and v == v]
        return int(values[-1] - values[0]) if len(values) > 1 else 0

    # Commands: the stations' own counters over the window (the operator's published pose
    # commands, the avatar's accepted and superseded ones), not this probe's view of the
    # feedback, which a starved probe thins out.
    commands = {}
    for side in SIDES:
        avatar_rows = next((r for name, r in probe.diagnostics.items()
                            if "avatar" in name and side in name and "arm" in name), [])
        operator_rows = next((r for name, r in probe.diagnostics.items()
                              if "operator" in name and side in name and "arm" in name), [])
        sent = delta(operator_rows, "pose commands sent")
        accepted = delta(avatar_rows, "commands accepted")
        superseded = delta(avatar_rows, "commands superseded")
        lost = delta(avatar_rows, "commands lost")
        not_taken = max(0, sent - accepted)
        commands[side] = {"sent": sent, "accepted": accepted, "superseded": superseded,
                          "lost": lost}
        print(f"| pose commands not taken by an avatar tick, {side} (sent by the operator minus "
              f"accepted by the avatar: lost in transport, refused, or by the full queue "
              f"({lost})) | {not_taken} of {sent} ({fmt(100.0 * not_taken / max(1, sent), 2)} %)"
              f" | under 1 % | - |")
        print(f"| pose commands superseded, {side} (taken and validated in the same tick as a "
              f"newer one, which the torque follows) | {superseded} of {sent} "
              f"({fmt(100.0 * superseded / max(1, sent), 2)} %) | - | - |")
        print(f"| feedback samples this probe received, {side} (the latency rows' sample) | "
              f"{len(probe.feedback[side])} in {args.duration:.0f} s | 1 kHz | - |")
    window_s = args.duration
    for name in managers:
        if name not in counters_start or name not in counters_end:
            continue
        (c0, v0, t0_s), (c1, v1, t1_s) = counters_start[name], counters_end[name]
        print(f"| context switches, {name} (all its threads, /proc/<pid>/task/*/status) | "
              f"{fmt((c1 - c0) / window_s, 0)} /s ({fmt((v1 - v0) / window_s, 0)} voluntary), "
              f"{fmt((c1 - c0) / window_s / 1000.0, 1)} per 1 ms tick; CPU "
              f"{fmt(100.0 * (t1_s - t0_s) / window_s, 0)} % of one core | - | - |")
    ctxt = (machine_end[0] - machine_start[0]) / window_s
    busy = 100.0 * (machine_end[1] - machine_start[1]) / max(1, machine_end[2] - machine_start[2])
    print(f"| the whole machine ({os.cpu_count()} CPUs, /proc/stat) | {fmt(ctxt, 0)} context "
          f"switches/s; busy {fmt(busy, 0)} % of all CPUs | - | - |")
    ref = memory_end.get(args.reference_manager, {})
    for name in managers:
        m = memory_end.get(name, {})
        rss = m.get("VmRSS_kB")
        ratio = (rss / ref["VmRSS_kB"]) if rss and ref.get("VmRSS_kB") else float("nan")
        start_rss = memory_start.get(name, {}).get("VmRSS_kB")
        print(f"| resident size, {name} (pid {m.get('pid')}) | VmRSS {fmt((rss or float('nan')) / 1024)}"
              f" MiB (window start {fmt((start_rss or float('nan')) / 1024)}), VmHWM "
              f"{fmt((m.get('VmHWM_kB') or float('nan')) / 1024)} MiB | bare nodelet manager "
              f"{fmt((ref.get('VmRSS_kB') or float('nan')) / 1024)} MiB | {fmt(ratio, 1)} |")
    print()
    print("Notes: latencies are stamp differences on the one wall clock both plants use; a command "
          "waits for the avatar's next state (the two 1 kHz loops are not in phase), so one tick "
          "plus transport is the expected ceiling. The operator computes the command from the "
          "newest F/T sample it holds: the sensor runs at 500 Hz, so that sample is at most 2 ms "
          "(one sensor period, plus the tick when the tick's own sample comes after its state) "
          "older than the tick; the operator arm nodelet measures that age each tick (the state's "
          "stamp minus the sample's). Update cost: steady clock around each controller's update() "
          "in the 1 kHz callback. Both from the nodelets' diagnostics, one window per report "
          "(about 1 s); per window the median and p99 are the upper edges of 1 us buckets; the "
          "rows give the median over the windows of the window medians and p99s, the worst "
          "window's p99 and the maximum over all windows. Rows 'F/T sample -> avatar torque' add "
          "the two figures (an estimate, the two are not measured on the same samples).")
    with probe.lock:
        scheduling = dict(probe.scheduling)
    shown = set()
    for name, entries in sorted(scheduling.items()):
        for key, text in sorted(entries.items()):
            if (key, text) in shown:
                continue
            shown.add((key, text))
            print(f"Threads, {name}: {key}: {text}")
    print(f"Avatar arm states over the window (ticks): {state_ticks}; the latency rows use the "
          "FOLLOWING and FADING_IN ticks.")
    for side in SIDES:
        stops = [t for t in transitions[side] if t[1] == AvatarFeedback.STATE_STOPPED]
        if stops:
            print(f"Safety stops of the avatar {side} arm in the window: {len(stops)} "
                  f"(reasons {sorted({REFLEX_NAMES.get(t[2], str(t[2])) for t in stops})})")

    if args.out:
        with open(args.out, "w") as f:
            yaml.safe_dump({"duration_s": args.duration, "load_before": args.load_before,
                            "load_after": load_after, "latency_per_torque": lat,
                            "latency_per_command": lat_first, "commands_never_applied": skipped,
                            "ft_age": ft_age, "update_cost": cost, "isolated": isolated,
                            "memory_start": memory_start, "memory_end": memory_end,
                            "not_following": not_following, "state_ticks": state_ticks,
                            "reflex_stops": reflex_stops, "scheduling": scheduling,
                            "commands": commands,
                            "state_transitions": {k: v[:200] for k, v in transitions.items()}}, f, sort_keys=False)
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
