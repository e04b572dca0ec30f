#!/usr/bin/env bash
# The main job: installs dependencies, builds, runs the seed scene (cases/sudden_expansion, the
# paper's sudden-expansion pipe) with its defaults, then draws its figures into
# out/sudden_expansion/figures/. Another case file may be given as the first argument (then no
# figures are drawn unless it is a seed-scene variant).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
case_file="${1:-cases/sudden_expansion/case.toml}"
./build/release/solver/sluice run "$case_file"
name="$(basename "$(dirname "$case_file")")"
if [[ "$name" == sudden_expansion* ]]; then
  /usr/bin/python3 scripts/plot_seed.py "out/$name"
fi
