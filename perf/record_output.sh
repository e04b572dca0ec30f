#!/usr/bin/env bash
# The output cost of a run: bytes the run wrote (wchar of /proc/PID/io, which includes its reaped
# children), the `output` wall time of summary.txt, and the sizes of the record files and the
# checkpoint. Usage: perf/record_output.sh SLUICE CASE.toml OUT_DIR [THREADS]
set -euo pipefail
exe=$1 case_file=$2 out=$3 threads=${4:-2}
rm -rf "$out"
bash -c "'$exe' run '$case_file' --threads $threads --output '$out' --quiet; grep -E '^wchar' /proc/\$\$/io"
grep -E "wall time" "$out/summary.txt" | head -1
ls -l "$out"/checkpoint.h5 "$out"/collisions.h5 "$out"/trajectories.h5 | awk '{print $5, $NF}'
du -sb "$out" | awk '{print $1, "bytes in the folder"}'
