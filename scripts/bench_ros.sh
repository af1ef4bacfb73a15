#!/usr/bin/env bash
# ROS-side figures of the performance table (issue #9): message latency, publish to callback, of
# the 1 kHz messages (ArmState, HandPoseCommand, AvatarFeedback)
#   (a) inside one nodelet manager (intra-process, zero-copy shared pointer),
#   (b) between two managers over TCP with tcp_nodelay,
#   (c) between two managers over UDP,
# and the 1 kHz period error of the publisher's steady-clock loop (run as StationPlant runs its
# own), measured in each case, under two schedules side by side:
#   default  Linux's default scheduler (CFS), no pinning: the reference;
#   rt       each manager SCHED_FIFO priority 80 (no timer slack) and pinned to a core of its own
#            (the publisher's to the last core, the subscriber's own manager to the first), as a
#            station computer runs its 1 kHz processes; over UDP not pinned (pinned, roscpp's
#            UDP subscriber spins at 95 % of its core and the case never finishes).
# Prints a Markdown table with the goals and the machine's load.
#
# Usage: scripts/bench_ros.sh        (AT_BUILD_DIR=<build dir>, default build/; it must hold a
#                                     built avatar_telemanip_nodelets)
# Environment: SAMPLES (10000 per case, at 1 kHz), WARMUP (500), SCHEDULES ("default rt"; rt
# needs CAP_SYS_NICE and is skipped, saying so, without it), OUT_DIR (a fresh /tmp folder; the
# YAML summaries and the ROS logs stay there). Runs its own master on a free port.
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

SAMPLES="${SAMPLES:-10000}"
WARMUP="${WARMUP:-500}"
SCHEDULES="${SCHEDULES:-default rt}"
OUT_DIR="${OUT_DIR:-$(mktemp -d /tmp/avatar_bench_ros.XXXXXX)}"
GOAL_INTRA_US=50
GOAL_INTER_US=300
GOAL_LOOP_US=200

if [[ ! -e "$AT_BUILD_DIR/devel/lib/libavatar_telemanip_nodelets.so" ]]; then
  echo "bench_ros.sh: $AT_BUILD_DIR has no libavatar_telemanip_nodelets.so; build it first:" >&2
  echo "  make -C $AT_BUILD_DIR -j$AT_JOBS avatar_telemanip_nodelets" >&2
  exit 1
fi
at_source_ros
mkdir -p "$OUT_DIR/log"
export ROS_LOG_DIR="$OUT_DIR/log"
export ROS_HOSTNAME=localhost
unset ROS_IP
PORT="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://localhost:$PORT"

ROSCORE_PID=""
LAUNCH_PID=""
cleanup() {
  if [[ -n "$LAUNCH_PID" ]] && kill -0 "$LAUNCH_PID" 2>/dev/null; then
    kill -INT "$LAUNCH_PID" 2>/dev/null || true
    wait "$LAUNCH_PID" 2>/dev/null || true
  fi
  if [[ -n "$ROSCORE_PID" ]] && kill -0 "$ROSCORE_PID" 2>/dev/null; then
    kill -INT "$ROSCORE_PID" 2>/dev/null || true
    wait "$ROSCORE_PID" 2>/dev/null || true
  fi
}
trap cleanup EXIT

UPTIME_BEFORE="$(uptime)"
roscore -p "$PORT" >"$OUT_DIR/roscore.log" 2>&1 &
ROSCORE_PID=$!
for _ in $(seq 100); do
  rosparam get /run_id >/dev/null 2>&1 && break
  sleep 0.1
done
rosparam get /run_id >/dev/null 2>&1 || { echo "bench_ros.sh: no master on $PORT" >&2; exit 1; }

# run_case <schedule> <name> <two_managers> <transport>
run_case() {
  local dir="$OUT_DIR/$1/$2"
  local pub_prefix="" sub_prefix=""
  if [[ $1 == rt && $4 == udp ]]; then
    # Pinned, the UDP subscriber's manager spins at 95 % of its core and never finishes.
    pub_prefix="chrt -f 80"
    sub_prefix="chrt -f 80"
  elif [[ $1 == rt ]]; then
    pub_prefix="taskset -c $(($(nproc) - 1)) chrt -f 80"
    sub_prefix="taskset -c 0 chrt -f 80"
  fi
  shift
  mkdir -p "$dir"
  roslaunch --disable-title "$AT_SOURCE_DIR/launch/bench/latency_probe.launch" \
    two_managers:="$2" transport:="$3" samples:="$SAMPLES" warmup:="$WARMUP" out_dir:="$dir" \
    publisher_prefix:="$pub_prefix" subscriber_prefix:="$sub_prefix" \
    >"$dir/roslaunch.log" 2>&1 &
  LAUNCH_PID=$!
  local deadline=$((SECONDS + (SAMPLES + WARMUP) / 1000 + 25))
  while [[ ! -s "$dir/publisher.yaml" || ! -s "$dir/subscriber.yaml" ]]; do
    if ((SECONDS > deadline)) || ! kill -0 "$LAUNCH_PID" 2>/dev/null; then
      echo "bench_ros.sh: case $1 did not finish (see $dir/roslaunch.log)" >&2
      break
    fi
    sleep 0.2
  done
  # The transport each probe topic really uses (the subscriber's bus info, as rosnode info shows).
  python3 - "$dir/transport.txt" "/bench/$([[ $2 == true ]] && echo subscriber || echo publisher)_manager" \
    <<'PY' || true
import os, sys, xmlrpc.client
master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
code, _, uri = master.lookupNode("/bench_ros", sys.argv[2])
found = set()
if code == 1:
    _, _, bus = xmlrpc.client.ServerProxy(uri).getBusInfo("/bench_ros")
    found = {c[3] for c in bus if "latency_probe" in c[4] and c[2] in ("i", "in")}
with open(sys.argv[1], "w") as f:
    f.write(" ".join(sorted(found)) or "intra-process")
PY
  kill -INT "$LAUNCH_PID" 2>/dev/null || true
  wait "$LAUNCH_PID" 2>/dev/null || true
  LAUNCH_PID=""
}

echo "bench_ros.sh: $SAMPLES samples per case at 1 kHz, results in $OUT_DIR" >&2
RUN_SCHEDULES=""
for schedule in $SCHEDULES; do
  case "$schedule" in
    default) ;;
    rt)
      if ! chrt -f 80 true 2>/dev/null; then
        echo "bench_ros.sh: schedule rt skipped: chrt -f 80 is not permitted here (CAP_SYS_NICE)" >&2
        continue
      fi
      ;;
    *) echo "bench_ros.sh: unknown schedule '$schedule' (default, rt)" >&2; exit 2 ;;
  esac
  RUN_SCHEDULES+="$schedule "
  run_case "$schedule" intra false tcp_nodelay
  run_case "$schedule" tcp true tcp_nodelay
  run_case "$schedule" udp true udp
done
UPTIME_AFTER="$(uptime)"

OUT_DIR="$OUT_DIR" GOAL_INTRA_US="$GOAL_INTRA_US" GOAL_INTER_US="$GOAL_INTER_US" \
GOAL_LOOP_US="$GOAL_LOOP_US" SCHEDULES="$RUN_SCHEDULES" UPTIME_BEFORE="$UPTIME_BEFORE" UPTIME_AFTER="$UPTIME_AFTER" \
python3 - <<'PY'
import os, platform, subprocess
import yaml

out = os.environ["OUT_DIR"]
goal_intra = float(os.environ["GOAL_INTRA_US"])
goal_inter = float(os.environ["GOAL_INTER_US"])
goal_loop = float(os.environ["GOAL_LOOP_US"])
cases = [("intra", "one manager (intra-process, zero-copy)", goal_intra),
         ("tcp", "two managers, TCP tcp_nodelay", goal_inter),
         ("udp", "two managers, UDP", goal_inter)]
messages = [("arm_state", "ArmState"), ("hand_pose_command", "HandPoseCommand"),
            ("avatar_feedback", "AvatarFeedback")]


def load(path):
    try:
        with open(path) as f:
            return yaml.safe_load(f) or {}
    except OSError:
        return {}


def row(schedule, case, what, s, goal):
    if not s or not s.get("samples"):
        return f"| {schedule} | {case} | {what} | 0 | - | - | - | {goal:.0f} | missing |"
    return (f"| {schedule} | {case} | {what} | {s['samples']} | {s['median_us']:.1f} | {s['p99_us']:.1f} | "
            f"{s['max_us']:.1f} | {goal:.0f} | {s['p99_us'] / goal:.2f} |")


cpu = ""
try:
    for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
        if line.startswith("Model name:"):
            cpu = line.split(":", 1)[1].strip()
except OSError:
    pass
print(f"Machine: {cpu}, nproc {os.cpu_count()}, kernel {platform.release()}")
print(f"uptime before: {os.environ['UPTIME_BEFORE'].strip()}")
print(f"uptime after:  {os.environ['UPTIME_AFTER'].strip()}")
load_1min = float(os.environ["UPTIME_BEFORE"].rsplit("load average:", 1)[1].split(",")[0])
if load_1min > (os.cpu_count() or 1) - 0.5:
    print(f"Note: load average {load_1min:.2f} on {os.cpu_count()} cores before the run: "
          "the tails measure waiting for a core more than ROS itself.")
schedules = os.environ["SCHEDULES"].split()
schedule_label = {"default": "default (CFS)", "rt": "SCHED_FIFO 80, pinned (UDP: not pinned)"}
print()
print("| schedule | case | figure | samples | median [us] | p99 [us] | max [us] | goal p99 [us] "
      "| p99 / goal |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|")
for schedule in schedules:
    loops = []
    for key, label, goal in cases:
        sub = load(os.path.join(out, schedule, key, "subscriber.yaml"))
        pub = load(os.path.join(out, schedule, key, "publisher.yaml"))
        for topic, name in messages:
            print(row(schedule_label[schedule], label, f"{name} publish -> callback",
                      (sub.get("latency") or {}).get(topic), goal))
        loops.append((label, pub))
    for label, pub in loops:
        loop = pub.get("loop") or {}
        print(row(schedule_label[schedule], label, "1 kHz loop period error (publisher thread)",
                  loop.get("period_error"), goal_loop))
if "default" in schedules and "rt" in schedules:
    print()
    print("p99 under SCHED_FIFO, pinned / p99 under the default scheduler (same run):")
    for key, label, _ in cases:
        ratios = []
        for topic, name in messages:
            a = ((load(os.path.join(out, "rt", key, "subscriber.yaml")).get("latency") or {})
                 .get(topic) or {}).get("p99_us")
            b = ((load(os.path.join(out, "default", key, "subscriber.yaml")).get("latency") or {})
                 .get(topic) or {}).get("p99_us")
            ratios.append(f"{name} {a / b:.2f}" if a and b else f"{name} n/a")
        print(f"- {label}: " + ", ".join(ratios))
print()
for schedule in schedules:
    for key, label, _ in cases:
        sub = load(os.path.join(out, schedule, key, "subscriber.yaml"))
        pub = load(os.path.join(out, schedule, key, "publisher.yaml"))
        late = (pub.get("loop") or {}).get("wake_lateness") or {}
        cost = (pub.get("loop") or {}).get("publish_duration") or {}
        try:
            with open(os.path.join(out, schedule, key, "transport.txt")) as f:
                transport = f.read().strip()
        except OSError:
            transport = "n/a"
        print(f"- {schedule_label[schedule]}, {label}: transport {transport}; received "
              f"{sub.get('received', 'n/a')}; publisher loop: wake-up lateness median "
              f"{late.get('median_us', float('nan')):.1f} / p99 "
              f"{late.get('p99_us', float('nan')):.1f} us, three publish() calls median "
              f"{cost.get('median_us', float('nan')):.1f} / p99 "
              f"{cost.get('p99_us', float('nan')):.1f} us, resyncs {pub.get('resyncs', 'n/a')}")
PY
