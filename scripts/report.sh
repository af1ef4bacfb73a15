#!/usr/bin/env bash
# Runs the package's simulated evaluations that exist and writes their report to $1
# (default output/): figures on the terminal, a Markdown summary in $1/summary.md, and the
# figures' page doc/results.md (AT_RESULTS_FILE; empty: not written), which the README and the
# docs link to instead of copying its numbers.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
OUT="${1:-$AT_SOURCE_DIR/output}"
mkdir -p "$OUT"
BIN="$AT_BUILD_DIR/devel/lib/avatar_telemanip"
SUMMARY="$OUT/summary.md"
RESULTS="${AT_RESULTS_FILE-$AT_SOURCE_DIR/doc/results.md}"
TELEOP_LOG="$OUT/teleop.log"
BENCH_DIR="$OUT/benchmarks"
rm -f "$TELEOP_LOG"
rm -rf "$BENCH_DIR"
mkdir -p "$BENCH_DIR"
{
  echo "# avatar_telemanip: simulated evaluation report"
  echo
  echo "Machine: $(nproc) cores, $(uname -r); build: Release; $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo
} > "$SUMMARY"

section() { echo; echo "== $1"; printf '\n## %s\n\n' "$1" >> "$SUMMARY"; }

URDF_DIR="$AT_BUILD_DIR/devel/share/avatar_telemanip/urdf"
# Each simulated hand carries 0.15 kg that its URDF does not (a cable loom 3 cm beside it), as a
# real one carries cables and screws: the F/T calibration finds it, the start-up tare cannot.
UNMODELLED_LOAD=0.15
FT_LOG="$OUT/ft_calibration.log"
rm -f "$FT_LOG" "$OUT/ablation.log"
if [ -x "$BIN/ft_calibrate" ]; then
  section "F/T calibration of the four sensors (least squares, 20 poses) against the tare"
  printf 'Each simulated hand carries %s kg that its URDF does not.\n\n' "$UNMODELLED_LOAD" >> "$SUMMARY"
  for station in avatar operator; do
    "$BIN/ft_calibrate" --station "$station" --source-dir "$AT_SOURCE_DIR" --urdf-dir "$URDF_DIR" \
      --output-dir "$OUT/ft_calibration" --unmodelled-load "$UNMODELLED_LOAD"
  done | tee "$FT_LOG" | tee -a "$SUMMARY"
fi

if [ -x "$BIN/teleop_sim" ]; then
  section "Simulated bimanual teleoperation (synchronized)"
  SIM_ARGS=(--unmodelled-load "$UNMODELLED_LOAD" --ft-calibration "$OUT/ft_calibration")
  "$BIN/teleop_sim" --source-dir "$AT_SOURCE_DIR" --urdf-dir "$URDF_DIR" \
    --output-dir "$OUT/teleop" "${SIM_ARGS[@]}" | tee "$TELEOP_LOG" | tee -a "$SUMMARY"
  /usr/bin/python3 "$AT_SOURCE_DIR/scripts/plot_teleop.py" "$OUT/teleop"
  printf '\nPlots: %s\n' "$(cd "$OUT/teleop" && ls fig*.png | tr '\n' ' ')" >> "$SUMMARY"

  section "Controller presets (paper, tuned) and the ablation of tuned's additions"
  echo "  the tuned run with the tare instead of the calibration"
  "$BIN/teleop_sim" --source-dir "$AT_SOURCE_DIR" --urdf-dir "$URDF_DIR" --no-csv \
    --output-dir "$OUT/teleop_tare" --unmodelled-load "$UNMODELLED_LOAD" > "$OUT/teleop_tare.log"
  /usr/bin/python3 "$AT_SOURCE_DIR/scripts/ablation.py" --teleop-sim "$BIN/teleop_sim" \
    --source-dir "$AT_SOURCE_DIR" --urdf-dir "$URDF_DIR" --output-dir "$OUT/ablation" \
    --tuned "$OUT/teleop" --tare "$OUT/teleop_tare" \
    "${SIM_ARGS[@]/#/--sim-arg=}" | tee "$OUT/ablation.log" | tee -a "$SUMMARY"
fi

if [ -x "$BIN/workspace_analysis" ]; then
  section "Workspace analysis and operator-arm mount (Table 1)"
  AT_OUTPUT_DIR="$OUT" bash "$AT_SOURCE_DIR/scripts/workspace.sh" | tee -a "$SUMMARY"
fi

for b in bench_arm_model bench_avatar_arm_controller bench_operator_arm_controller bench_station_simulator bench_teleop_system; do
  if [ -x "$BIN/$b" ]; then
    section "Benchmark: $b"
    echo '```' >> "$SUMMARY"
    "$BIN/$b" --benchmark_min_time=0.2 --benchmark_color=false 2>&1 | tee "$BENCH_DIR/$b.txt" |
      tee -a "$SUMMARY"
    echo '```' >> "$SUMMARY"
  fi
done

# doc/results.md: what this run measured, in one page.
if [ -n "$RESULTS" ]; then
  commit="$(git -C "$AT_SOURCE_DIR" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  if ! git -C "$AT_SOURCE_DIR" diff --quiet HEAD -- . ':!doc/results.md' 2>/dev/null; then
    commit="$commit with local changes"
  fi
  {
    echo "# Results of the main job"
    echo
    echo "Written by \`scripts/report.sh\` (\`bash scripts/run_main.sh\`) on" \
      "$(date -u +%Y-%m-%d), commit $commit, $(nproc) cores; a run replaces this page."
    echo "What each figure means and how the paper's compare: [evaluation](evaluation.md)."
    if [ -s "$TELEOP_LOG" ]; then
      echo
      echo "## Simulated bimanual teleoperation (synchronized, \`tools/teleop_sim\`)"
      echo
      sed -n '/^### Tracking/,/^Data:/p' "$TELEOP_LOG" | grep -v '^Data:'
    fi
    if [ -s "$FT_LOG" ]; then
      echo
      echo "## F/T calibration against the tare (\`tools/ft_calibrate\`)"
      echo
      echo "Each simulated hand carries $UNMODELLED_LOAD kg that its URDF does not; the tasks below"
      echo "run with these calibrations."
      echo
      grep -v '^written:' "$FT_LOG" | sed 's/^# /### /'
    fi
    for table in presets ablation; do
      if [ -s "$OUT/ablation/$table.md" ]; then
        echo
        sed 's/^### /## /' "$OUT/ablation/$table.md"
      fi
    done
    if [ -s "$OUT/ablation/tare.md" ]; then
      echo
      sed 's/^### /## /' "$OUT/ablation/tare.md"
    fi
    if [ -s "$OUT/workspace/table.md" ]; then
      echo
      echo "## Workspace analysis and the operator-arm mount (Table 1)"
      echo
      grep -v '^# ' "$OUT/workspace/table.md"
    fi
    for f in "$BENCH_DIR"/*.txt; do
      [ -s "$f" ] || continue
      echo
      echo "## Benchmark \`$(basename "$f" .txt)\`"
      echo
      echo '```'
      grep -v '^\*\*\*WARNING' "$f"
      echo '```'
    done
  } | sed -e "s|$AT_BUILD_DIR/|build/|g" -e "s|$AT_SOURCE_DIR/||g" > "$RESULTS"
  echo "Figures: $RESULTS"
fi
echo
echo "Report: $SUMMARY"
