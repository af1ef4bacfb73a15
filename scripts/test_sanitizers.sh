#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer (issue "Reliability"):
# configures a separate build folder with -fsanitize=address,undefined, builds every gtest, runs
# each one and fails when any test fails or any sanitizer reports (UBSan halts on the first
# error, ASan includes LeakSanitizer). Prints one line per binary and a summary.
#
# Usage: bash scripts/test_sanitizers.sh [BUILD_DIR] [--filter REGEX] [--no-build] [--rostests]
#   BUILD_DIR   default $AT_SOURCE_DIR/build-sanitizers (never the Release build folder)
#   --filter    only the gtests whose name matches REGEX (grep -E): built and run
#   --no-build  run the binaries built already (no configure, no make)
#   --rostests  also run the rostests and script tests (make run_tests) with the sanitizer
#               runtime preloaded into every process (leak detection off there: the Python
#               interpreter and roscpp keep memory to the end by design)
# Logs: BUILD_DIR/sanitizer_logs/<test>.log
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

BUILD="$AT_SOURCE_DIR/build-sanitizers"
FILTER=""
ROSTESTS=0
BUILD_FIRST=1
while [ $# -gt 0 ]; do
  case "$1" in
    --filter) FILTER="$2"; shift 2 ;;
    --rostests) ROSTESTS=1; shift ;;
    --no-build) BUILD_FIRST=0; shift ;;
    -*) echo "test_sanitizers.sh: unknown option $1" >&2; exit 2 ;;
    *) BUILD="$1"; shift ;;
  esac
done
case "$(cd "$(dirname "$BUILD")" && pwd)/$(basename "$BUILD")" in
  "$AT_SOURCE_DIR/build") echo "test_sanitizers.sh: not the shared build/ folder" >&2; exit 2 ;;
esac

if [ "$BUILD_FIRST" -eq 1 ]; then
  # EIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan, Eigen switches its heap to its own aligned
  # allocator (a header offset before each block), but the libraries we link and do not build
  # (orocos KDL) export Eigen template instances compiled without ASan that allocate with plain
  # malloc; the dynamic linker binds our calls to those, so a matrix allocated there and freed
  # here is a "heap-buffer-overflow" 8 bytes before the block (JacobiSVD in the F/T calibration).
  # glibc's and ASan's malloc both return 16-byte aligned memory, which is all Eigen needs here.
  SAN_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
  SAN_FLAGS="$SAN_FLAGS -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
  mkdir -p "$BUILD"
  cmake -S "$AT_SOURCE_DIR" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS="$SAN_FLAGS" -DCMAKE_C_FLAGS="$SAN_FLAGS" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
    >"$BUILD/sanitizers.cmake.log" 2>&1 ||
    { cat "$BUILD/sanitizers.cmake.log"; exit 1; }
  if [ -n "$FILTER" ]; then  # only the gtests asked for (and what they link)
    targets=$(cd "$AT_SOURCE_DIR" && ls test/plant/test_*.cpp test/control/test_*.cpp \
      test/system/test_*.cpp 2>/dev/null | xargs -n1 basename | sed 's/\.cpp$//' |
      grep -E "$FILTER" || true)
    [ -n "$targets" ] || { echo "test_sanitizers.sh: no gtest matches '$FILTER'" >&2; exit 2; }
    # shellcheck disable=SC2086
    make -C "$BUILD" -j"$AT_JOBS" $targets
  else
    make -C "$BUILD" -j"$AT_JOBS" tests
  fi
fi

LOGS="$BUILD/sanitizer_logs"
rm -rf "$LOGS"
mkdir -p "$LOGS"
SUPP="$LOGS/lsan.supp"
# Leaks inside libraries the package does not build (found by the first runs here): none yet.
: >"$SUPP"
ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:strict_string_checks=1"
export ASAN_OPTIONS="$ASAN_OPTIONS:check_initialization_order=1:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$SUPP:print_suppressions=0"

cd "$AT_SOURCE_DIR"  # the gtests' working directory (as CMake runs them)
passed=() failed=()
for bin in "$BUILD"/devel/lib/avatar_telemanip/test_*; do
  [ -x "$bin" ] || continue
  name="$(basename "$bin")"
  if [ -n "$FILTER" ] && ! grep -Eq "$FILTER" <<<"$name"; then
    continue
  fi
  log="$LOGS/$name.log"
  start=$(date +%s)
  set +e
  timeout 1800 "$bin" >"$log" 2>&1
  rc=$?
  set -e
  secs=$(($(date +%s) - start))
  reports=$(grep -cE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$log" || true)
  if [ "$rc" -eq 0 ] && [ "$reports" -eq 0 ]; then
    passed+=("$name")
    printf 'PASS  %-50s %4d s\n' "$name" "$secs"
  else
    failed+=("$name")
    printf 'FAIL  %-50s %4d s  rc %d, %d sanitizer report(s): %s\n' "$name" "$secs" "$rc" \
      "$reports" "$log"
    grep -m3 -E "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|\[  FAILED  \]" "$log" |
      sed 's/^/      /' || true
  fi
done

if [ "$ROSTESTS" -eq 1 ]; then
  at_source_ros_build() { AT_BUILD_DIR="$BUILD" at_source_ros; }
  at_source_ros_build
  runtime="$(g++ -print-file-name=libasan.so):$(g++ -print-file-name=libubsan.so)"
  rm -rf "$BUILD/test_results"
  # Every process of the rostests (nodelet managers, tools, test nodes) writes its sanitizer
  # reports to a file of its own here (roslaunch keeps the processes' stderr in its own logs).
  reports_dir="$LOGS/run_tests_reports"
  mkdir -p "$reports_dir"
  # The build folder's make_urdf and launch files are the sanitized build's (at_source_ros).
  make -C "$BUILD" -j"$AT_JOBS" all >"$LOGS/build_all.log" 2>&1 ||
    { tail -30 "$LOGS/build_all.log"; exit 1; }
  set +e
  ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:verify_asan_link_order=0:log_path=$reports_dir/asan" \
    UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$reports_dir/ubsan" \
    LD_PRELOAD="$runtime" make -C "$BUILD" -j1 run_tests >"$LOGS/run_tests.log" 2>&1
  set -e
  reports=$(cat "$reports_dir"/* 2>/dev/null | grep -cE "ERROR: AddressSanitizer|runtime error:" ||
    true)
  if catkin_test_results "$BUILD/test_results" >"$LOGS/run_tests.summary" 2>&1 &&
    [ "$reports" -eq 0 ] &&
    ! grep -qE "ERROR: AddressSanitizer|runtime error:" "$LOGS/run_tests.log"; then
    passed+=("run_tests")
    echo "PASS  run_tests (rostests, script tests): $(tail -1 "$LOGS/run_tests.summary")," \
      "no sanitizer report"
  else
    failed+=("run_tests")
    echo "FAIL  run_tests: $(tail -1 "$LOGS/run_tests.summary"), $reports sanitizer report(s)" \
      "in $reports_dir, logs $LOGS/run_tests.log"
    grep -h -m3 -E "ERROR: AddressSanitizer|runtime error:" "$reports_dir"/* 2>/dev/null |
      sed 's/^/      /' || true
  fi
fi

echo "sanitizers: ${#passed[@]} passed, ${#failed[@]} failed${failed:+: ${failed[*]}}"
[ "${#failed[@]}" -eq 0 ] && [ "${#passed[@]}" -gt 0 ]
