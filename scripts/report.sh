#!/usr/bin/env bash
# Runs the package's simulated evaluations that exist and writes their report to $1
# (default output/): figures on the terminal and a Markdown summary in $1/summary.md.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${1:-$AT_SOURCE_DIR/output}"
mkdir -p "$OUT"
BIN="$AT_BUILD_DIR/devel/lib/avatar_telemanip"
SUMMARY="$OUT/summary.md"
{
  echo "# avatar_telemanip: simulated evaluation report"
  echo
  echo "Machine: $(nproc) cores, $(uname -r); build: Release; $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo
} > "$SUMMARY"

section() { echo; echo "== $1"; printf '\n## %s\n\n' "$1" >> "$SUMMARY"; }

if [ -x "$BIN/teleop_sim" ]; then
  section "Simulated bimanual teleoperation (synchronized)"
  "$BIN/teleop_sim" --source-dir "$AT_SOURCE_DIR" --urdf-dir "$AT_BUILD_DIR/devel/share/avatar_telemanip/urdf" \
    --output-dir "$OUT/teleop" | tee -a "$SUMMARY"
  /usr/bin/python3 "$AT_SOURCE_DIR/scripts/plot_teleop.py" "$OUT/teleop"
  printf '\nPlots: %s\n' "$(cd "$OUT/teleop" && ls fig*.png | tr '\n' ' ')" >> "$SUMMARY"
fi

if [ -x "$BIN/workspace_analysis" ]; then
  section "Workspace analysis and operator-arm mount (Table 1)"
  bash "$AT_SOURCE_DIR/scripts/workspace.sh" --output-dir "$OUT/workspace" | tee -a "$SUMMARY"
fi

for b in bench_arm_model bench_avatar_arm_controller bench_operator_arm_controller bench_station_simulator bench_teleop_system; do
  if [ -x "$BIN/$b" ]; then
    section "Benchmark: $b"
    echo '```' >> "$SUMMARY"
    "$BIN/$b" --benchmark_min_time=0.2 2>&1 | tee -a "$SUMMARY"
    echo '```' >> "$SUMMARY"
  fi
done
echo
echo "Report: $SUMMARY"
