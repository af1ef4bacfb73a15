#!/usr/bin/env bash
# The long run (issue "Reliability", Long run): one hour of simulated time of the whole system,
# synchronized, cycling the scenarios; RSS per simulated minute, safety stops by scenario, the
# oscillation observer checked against a direct DFT; ends with PASS or FAIL (exit code 0 / 1).
# Builds long_run in $AT_BUILD_DIR first. Arguments go to long_run (e.g. --sim-hours 0.1).
# Output: $AT_OUTPUT_DIR/long_run.log and long_run.csv (default output/).
# At a real-time factor of about 1 the hour takes about an hour; run it at low priority:
#   nice -n 10 bash scripts/long_run.sh &
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${AT_OUTPUT_DIR:-$AT_SOURCE_DIR/output}"
mkdir -p "$OUT"
if [ ! -f "$AT_BUILD_DIR/Makefile" ]; then
  cmake -S "$AT_SOURCE_DIR" -B "$AT_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
fi
make -C "$AT_BUILD_DIR" -j"$AT_JOBS" long_run avatar_telemanip_urdfs
"$AT_BUILD_DIR/devel/lib/avatar_telemanip/long_run" \
  --source-dir "$AT_SOURCE_DIR" \
  --urdf-dir "$AT_BUILD_DIR/devel/share/avatar_telemanip/urdf" \
  --sim-hours 1 --out "$OUT/long_run.csv" "$@" 2>&1 | tee "$OUT/long_run.log"
exit "${PIPESTATUS[0]}"
