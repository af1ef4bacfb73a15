#!/usr/bin/env bash
# The running system's figures of the performance table (issue #9), on a live simulation in real
# time (`sim.launch scenario:=free_motion`): command-to-torque latency, operator tick (and its F/T
# sample) to avatar torque, per arm; each arm controller's update cost while the whole system runs
# (the nodelets' "update cost ..." diagnostics); VmRSS / VmHWM of each nodelet manager beside a
# bare nodelet manager; the load average before and after. The reference of the update costs is
# each controller's tick alone (bench_avatar_arm_controller, bench_operator_arm_controller, when
# built in AT_BUILD_DIR), run just before the launch. Prints a Markdown table
# (scripts/bench_system_ros.py does the measuring).
#
# Usage: scripts/bench_system_ros.sh     (AT_BUILD_DIR=<build dir>, default build/; it must hold a
#                                          built avatar_telemanip_nodelets and the Python messages)
# Environment: DURATION (20 s of teleoperation measured), SCENARIO (free_motion), FOLLOW_TIMEOUT
# (180 s wall for both avatar arms to reach FOLLOWING), ISOLATED (1; 0 skips the isolated
# reference benchmarks), BUSY (0; N starts N busy processes at normal priority for the whole run,
# as a station computer's camera pipelines load it), UNPRIVILEGED (0; 1 runs the launch without
# CAP_SYS_NICE and CAP_IPC_LOCK and with RLIMIT_RTPRIO 0, as an ordinary user: the nodelets then
# keep SCHED_OTHER and say so), LAUNCH_ARGS (more sim.launch arguments), AVATAR_PREFIX / OPERATOR_PREFIX (launch-prefix of each station's manager,
# e.g. 'taskset -c 1 chrt -f 80' / 'taskset -c 0 chrt -f 80'; default none), OUT_DIR (a fresh /tmp folder; the YAML figures, the table and the ROS logs stay
# there), RESULTS_FILE (doc/results_system_ros.md: the table with how it was run; empty: not
# written). Runs its own master on a free port.
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

DURATION="${DURATION:-20}"
SCENARIO="${SCENARIO:-free_motion}"
FOLLOW_TIMEOUT="${FOLLOW_TIMEOUT:-180}"
OUT_DIR="${OUT_DIR:-$(mktemp -d /tmp/avatar_bench_system_ros.XXXXXX)}"
AVATAR_PREFIX="${AVATAR_PREFIX:-}"
OPERATOR_PREFIX="${OPERATOR_PREFIX:-}"
RESULTS_FILE="${RESULTS_FILE-$AT_SOURCE_DIR/doc/results_system_ros.md}"

if [[ ! -e "$AT_BUILD_DIR/devel/lib/libavatar_telemanip_nodelets.so" ]]; then
  echo "bench_system_ros.sh: $AT_BUILD_DIR has no libavatar_telemanip_nodelets.so; build it first:" >&2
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
REFERENCE_PID=""
BUSY_PIDS=()
stop() {  # stop <pid>: SIGINT, then wait for it
  if [[ -n "$1" ]] && kill -0 "$1" 2>/dev/null; then
    kill -INT "$1" 2>/dev/null || true
    wait "$1" 2>/dev/null || true
  fi
}
cleanup() {
  for pid in "${BUSY_PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  stop "$REFERENCE_PID"
  stop "$LAUNCH_PID"
  stop "$ROSCORE_PID"
}
trap cleanup EXIT

# The reference of the update costs: each controller's tick alone (Google Benchmark), in this run
# just before the launch, when the benchmarks are built (ISOLATED=0 skips them).
ISOLATED_ARGS=()
if [[ "${ISOLATED:-1}" != 0 ]]; then
  for kind in avatar operator; do
    bin="$AT_BUILD_DIR/devel/lib/avatar_telemanip/bench_${kind}_arm_controller"
    filter="$([[ $kind == avatar ]] && echo BM_AvatarArmControllerTick || echo BM_OperatorTickAllTerms)"
    if [[ -x "$bin" ]] && "$bin" --benchmark_filter="$filter" --benchmark_out_format=json \
        --benchmark_out="$OUT_DIR/isolated_$kind.json" >"$OUT_DIR/isolated_$kind.log" 2>&1; then
      ISOLATED_ARGS+=(--isolated "$kind=$OUT_DIR/isolated_$kind.json")
    else
      echo "bench_system_ros.sh: no isolated reference for the $kind controller ($bin)" >&2
    fi
  done
fi

LOAD_BEFORE="$(cut -d' ' -f1-3 /proc/loadavg)"
roscore -p "$PORT" >"$OUT_DIR/roscore.log" 2>&1 &
ROSCORE_PID=$!
for _ in $(seq 100); do
  rosparam get /run_id >/dev/null 2>&1 && break
  sleep 0.1
done
rosparam get /run_id >/dev/null 2>&1 || { echo "bench_system_ros.sh: no master on $PORT" >&2; exit 1; }

# The reference: a nodelet manager with nothing loaded.
rosrun nodelet nodelet manager __name:=bench_reference_manager >"$OUT_DIR/reference_manager.log" 2>&1 &
REFERENCE_PID=$!

echo "bench_system_ros.sh: sim.launch scenario:=$SCENARIO (real time), $DURATION s measured," \
  "results in $OUT_DIR" >&2
for _ in $(seq "${BUSY:-0}"); do
  sh -c 'while :; do :; done' &
  BUSY_PIDS+=($!)
done
LAUNCHER=()
if [[ "${UNPRIVILEGED:-0}" != 0 ]]; then
  ulimit -r 0
  ulimit -l 64
  LAUNCHER=(setpriv --inh-caps=-sys_nice,-ipc_lock --bounding-set=-sys_nice,-ipc_lock --)
fi
echo "bench_system_ros.sh: ${BUSY:-0} busy background processes; unprivileged: ${UNPRIVILEGED:-0}" >&2
"${LAUNCHER[@]}" roslaunch --disable-title avatar_telemanip sim.launch scenario:="$SCENARIO" output:=log \
  avatar_prefix:="$AVATAR_PREFIX" operator_prefix:="$OPERATOR_PREFIX" ${LAUNCH_ARGS:-} \
  >"$OUT_DIR/roslaunch.log" 2>&1 &
LAUNCH_PID=$!

status=0
python3 "$AT_SOURCE_DIR/scripts/bench_system_ros.py" --duration "$DURATION" \
  --follow-timeout "$FOLLOW_TIMEOUT" --load-before "$LOAD_BEFORE" \
  --out "$OUT_DIR/figures.yaml" "${ISOLATED_ARGS[@]}" | tee "$OUT_DIR/table.md" || status=$?
if ((status != 0)); then
  echo "bench_system_ros.sh: the probe failed (see $OUT_DIR/roslaunch.log and $OUT_DIR/log)" >&2
elif [[ -n "$RESULTS_FILE" ]]; then
  # The page the docs link to (doc/performance.md); a run replaces it.
  commit="$(git -C "$AT_SOURCE_DIR" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  {
    echo "# The running ROS system in real time"
    echo
    echo "Written by \`scripts/bench_system_ros.sh\` on $(date -u +%Y-%m-%d), commit $commit," \
      "$(nproc) cores: \`sim.launch scenario:=$SCENARIO\` with its defaults, ${DURATION} s while" \
      "the avatar follows; busy processes ${BUSY:-0}, unprivileged ${UNPRIVILEGED:-0}," \
      "launch arguments '${LAUNCH_ARGS:-}'; a run replaces this page."
    echo
    cat "$OUT_DIR/table.md"
  } > "$RESULTS_FILE"
  echo "bench_system_ros.sh: the table is in $RESULTS_FILE" >&2
fi
exit "$status"
