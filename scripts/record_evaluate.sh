#!/usr/bin/env bash
# A run recorded as a person records one, and evaluated: `sim.launch scenario:=SCENARIO
# record:=true` (real time by default, both stations, their own master on a free port) for
# DURATION seconds of wall time, then Ctrl-C; `evaluate_bag` on the bag (the whole run: the
# lead-in, the task and the rest after it). Prints the table and writes it, with how it was run,
# to doc/results_recorded.md (RESULTS_FILE; empty: not written).
#
# Usage: scripts/record_evaluate.sh
# Environment: DURATION (60 s), SCENARIO (free_motion), LAUNCH_ARGS (more sim.launch arguments,
# e.g. "sync:=true"), OUT_DIR (a fresh /tmp folder: the bag, the evaluation, the ROS logs),
# RESULTS_FILE, BAG (a bag this script recorded before: evaluate it instead of recording).
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

DURATION="${DURATION:-60}"
SCENARIO="${SCENARIO:-free_motion}"
LAUNCH_ARGS="${LAUNCH_ARGS:-}"
OUT_DIR="${OUT_DIR:-$(mktemp -d /tmp/avatar_record_evaluate.XXXXXX)}"
RESULTS_FILE="${RESULTS_FILE-$AT_SOURCE_DIR/doc/results_recorded.md}"
EVALUATE="$AT_BUILD_DIR/devel/lib/avatar_telemanip/evaluate_bag"
if [[ ! -x "$EVALUATE" ]]; then
  echo "record_evaluate.sh: $EVALUATE is missing; build it first: make -C $AT_BUILD_DIR evaluate_bag" >&2
  exit 1
fi
at_source_ros
# shellcheck disable=SC1091
source "$AT_BUILD_DIR/devel/setup.bash"
mkdir -p "$OUT_DIR/ros"
export ROS_HOME="$OUT_DIR/ros" ROS_LOG_DIR="$OUT_DIR/ros/log"
PORT="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:$PORT" ROS_IP=127.0.0.1

if [[ -z "${BAG:-}" ]]; then
# shellcheck disable=SC2086
  setsid roslaunch --disable-title -p "$PORT" avatar_telemanip sim.launch scenario:="$SCENARIO" \
  record:=true bag_prefix:="$OUT_DIR/run" output:=log $LAUNCH_ARGS > "$OUT_DIR/launch.log" 2>&1 &
LAUNCH=$!
echo "record_evaluate.sh: recording $SCENARIO for $DURATION s into $OUT_DIR"
sleep "$DURATION"
kill -INT "$LAUNCH"
for _ in $(seq 1 60); do
  kill -0 "$LAUNCH" 2>/dev/null || break
  sleep 1
done
kill -KILL -- -"$LAUNCH" 2>/dev/null || true
BAG="$(ls "$OUT_DIR"/run_*.bag 2>/dev/null | head -1)"
if [[ -z "$BAG" ]]; then
  echo "record_evaluate.sh: no closed bag in $OUT_DIR (see $OUT_DIR/launch.log)" >&2
  exit 1
fi
fi
"$EVALUATE" "$BAG" --output-dir "$OUT_DIR/eval" --name "$SCENARIO" 2>"$OUT_DIR/evaluate.log" |
  tee "$OUT_DIR/table.md"

if [[ -n "$RESULTS_FILE" ]]; then
  commit="$(git -C "$AT_SOURCE_DIR" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  {
    echo "# A recorded run, evaluated"
    echo
    echo "Written by \`scripts/record_evaluate.sh\` on $(date -u +%Y-%m-%d), commit $commit," \
      "$(nproc) cores: \`sim.launch scenario:=$SCENARIO record:=true $LAUNCH_ARGS\` for" \
      "$DURATION s of wall time, then Ctrl-C, and \`evaluate_bag\` on its bag (the whole run:" \
      "the lead-in, the task and the rest after it; how to read it: [running](running.md))." \
      "A run replaces this page."
    echo
    echo "## Tracking, latency and safety stops"
    echo
    grep '^|' "$OUT_DIR/table.md"
    echo
    echo "Times are seconds since the run's first feedback."
    echo
    grep '^   ' "$OUT_DIR/table.md" | sed 's/^   /- /' || true
    echo
    echo "Bag: $(du -h "$BAG" | cut -f1) for $DURATION s."
  } > "$RESULTS_FILE"
  echo "Figures: $RESULTS_FILE"
fi
