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

if [ -x "$BIN/teleop_sim" ]; then
  section "Simulated bimanual teleoperation (synchronized)"
  "$BIN/teleop_sim" --source-dir "$AT_SOURCE_DIR" --urdf-dir "$AT_BUILD_DIR/devel/share/avatar_telemanip/urdf" \
    --output-dir "$OUT/teleop" | tee "$TELEOP_LOG" | tee -a "$SUMMARY"
  /usr/bin/python3 "$AT_SOURCE_DIR/scripts/plot_teleop.py" "$OUT/teleop"
  printf '\nPlots: %s\n' "$(cd "$OUT/teleop" && ls fig*.png | tr '\n' ' ')" >> "$SUMMARY"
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
