#!/usr/bin/env bash
# Runs the default test suite (tests without [long] in their name) under a sanitizer, in its own
# build folder; any sanitizer report fails the test it comes from.
#   scripts/sanitize.sh address   AddressSanitizer + UndefinedBehaviorSanitizer (GCC, Debug -O1,
#                                 assertions on; leaks reported at exit), build/asan
#   scripts/sanitize.sh thread    ThreadSanitizer (clang and LLVM's OpenMP runtime), build/tsan
# Further arguments go to ctest (e.g. -R 'collision:' for one tree). Every test runs with
# OMP_NUM_THREADS=2 (the presets' SLUICE_TEST_THREADS), so each parallel region has a team of two;
# the tests comparing thread counts set theirs themselves. JOBS: parallel compile jobs and
# (halved) tests side by side, default the number of cores.
#
# Why clang for TSan: GCC's OpenMP runtime (libgomp) is not instrumented, so TSan cannot see the
# ordering its fork/join and barriers give, and reports every access pair across two regions. LLVM's
# runtime loads its Archer tool (libarcher.so) when the program is built with TSan; Archer tells
# TSan about every OpenMP synchronisation. ignore_noninstrumented_modules=1 (Archer's advice) drops
# the reports inside the runtime itself; tsan_suppressions.txt next to this script lists the rest.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-}"
shift || true
jobs="${JOBS:-$(nproc)}"
test_jobs=$(( jobs / 2 > 0 ? jobs / 2 : 1 ))
case "$kind" in
  address)
    preset=asan
    bash scripts/deps.sh
    # halt_on_error: UBSan stops at its first report (the build also sets -fno-sanitize-recover).
    export ASAN_OPTIONS="detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    ;;
  thread)
    preset=tsan
    bash scripts/deps.sh clang libclang-rt-14-dev libomp-14-dev
    # exitcode 66 at exit after any report (TSan's default), every report of a test printed.
    export TSAN_OPTIONS="ignore_noninstrumented_modules=1 second_deadlock_stack=1 suppressions=$PWD/scripts/tsan_suppressions.txt"
    ;;
  *)
    echo "usage: scripts/sanitize.sh address|thread [ctest arguments]" >&2
    exit 2
    ;;
esac
cmake --preset "$preset" > /dev/null
cmake --build --preset "$preset" -j "$jobs"
start=$(date +%s)
ctest --test-dir "build/$preset" --output-on-failure -j "$test_jobs" --timeout 1800 -E '\[long\]' "$@"
echo "sanitize $kind: tests took $(( $(date +%s) - start )) s"
