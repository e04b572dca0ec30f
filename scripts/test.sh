#!/usr/bin/env bash
# The test command: installs dependencies, builds, runs the default test suite with CTest.
# Tests whose name carries [long] are excluded here; run them with scripts/test.sh --long.
# Then a 60 s fuzz run of the case-file reader with a fixed seed (scripts/fuzz.sh; clang,
# libFuzzer, ASan+UBSan).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DSLUICE_WERROR=ON   # the build stays warning-free
args=(--test-dir build/release --output-on-failure -j "$(nproc)" --timeout 900)
if [ "${1:-}" = "--long" ]; then
  ctest "${args[@]}"
else
  ctest "${args[@]}" -E '\[long\]'
fi
FUZZ_SEED=1 bash scripts/fuzz.sh 60
