#!/usr/bin/env bash
# Fuzzes the case-file reader (fuzz/case_file_fuzzer.cpp) for SECONDS (default 60) with libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer: a crash, a sanitizer report, an exception other
# than the reader's CaseFileError, or an input taking over 10 s fails the run (exit status non-zero,
# the input saved under build/fuzz/artifacts/). Installs Debian's clang and libFuzzer if missing,
# builds in build/fuzz (a separate clang project, fuzz/CMakeLists.txt).
# Seeds: the kept corpus fuzz/corpus/, every cases/*/case.toml and the bad cases
# tests/io/bad_cases/. New inputs go to build/fuzz/found/; `scripts/fuzz.sh SECONDS --keep`
# then merges them into fuzz/corpus/ (minimised with -merge=1: only inputs that add coverage).
set -euo pipefail
cd "$(dirname "$0")/.."
# FUZZ_SEED: libFuzzer's random seed (0, the default, draws one). The test run fixes it: every
# machine then follows the same sequence of inputs, a faster one further within the time limit.
seconds="${1:-60}"
keep="${2:-}"
bash scripts/deps.sh clang libclang-rt-14-dev
cmake -S fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug > /dev/null
cmake --build build/fuzz -j "$(nproc)" > /dev/null

mkdir -p build/fuzz/found build/fuzz/artifacts build/fuzz/seeds
for f in cases/*/case.toml; do cp "$f" "build/fuzz/seeds/$(basename "$(dirname "$f")").toml"; done
cp tests/io/bad_cases/*.toml build/fuzz/seeds/
echo "fuzzing the case-file reader for ${seconds} s (log: build/fuzz/fuzz.log)"
if ! build/fuzz/case_file_fuzzer -max_total_time="$seconds" -seed="${FUZZ_SEED:-0}" -timeout=10 -rss_limit_mb=2048 \
     -artifact_prefix=build/fuzz/artifacts/ -print_final_stats=1 \
     build/fuzz/found fuzz/corpus build/fuzz/seeds > build/fuzz/fuzz.log 2>&1; then
  tail -n 60 build/fuzz/fuzz.log
  echo "fuzz: FAILED (the input is in build/fuzz/artifacts/)"
  exit 1
fi
grep -E "^stat::number_of_executed_units|Done [0-9]+ runs" build/fuzz/fuzz.log || true
if [ "$keep" = "--keep" ]; then
  rm -rf build/fuzz/merged && mkdir -p build/fuzz/merged
  build/fuzz/case_file_fuzzer -merge=1 build/fuzz/merged fuzz/corpus build/fuzz/found > build/fuzz/merge.log 2>&1
  rm -rf fuzz/corpus && mv build/fuzz/merged fuzz/corpus
  echo "fuzz/corpus: $(ls fuzz/corpus | wc -l) inputs"
fi
echo "fuzz: OK"
