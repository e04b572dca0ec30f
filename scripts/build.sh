#!/usr/bin/env bash
# Configures and builds sluice in build/release (Release, -O3 -march=native). Arguments are passed
# to the configure step (e.g. -DSLUICE_WERROR=ON, which scripts/test.sh sets).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake --preset release "$@" > /dev/null
cmake --build --preset release -j "$(nproc)"
