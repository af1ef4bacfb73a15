#!/usr/bin/env bash
# Every test: set-up and build, then gtests, script tests and rostests; fails when any fails.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
bash "$AT_SOURCE_DIR/scripts/setup.sh"
make -C "$AT_BUILD_DIR" -j"$AT_JOBS" tests
at_source_ros
rm -rf "$AT_BUILD_DIR/test_results"
# The real-time rostests run as launched, without a launch prefix: the nodelets raise their own
# 1 kHz threads where the process may (config/nodelets/*.yaml, real_time).
echo "test.sh: rostest station manager prefix: '${AVATAR_TELEMANIP_TEST_MANAGER_PREFIX:-}'"
# run_tests runs one test at a time (-j1): rostests start their own masters.
make -C "$AT_BUILD_DIR" -j1 run_tests
catkin_test_results --verbose "$AT_BUILD_DIR/test_results"
