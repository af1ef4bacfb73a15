#!/usr/bin/env bash
# The main job: set-up and build, then the most complete simulated run the package has, with
# its report in output/ (see doc/evaluation.md, "The main job").
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
bash "$AT_SOURCE_DIR/scripts/setup.sh"
OUT="${AT_OUTPUT_DIR:-$AT_SOURCE_DIR/output}"
mkdir -p "$OUT"
at_source_ros
exec bash "$AT_SOURCE_DIR/scripts/report.sh" "$OUT"
