#!/bin/sh
# Runs every benchmark program (bench/bench_*.c, built into BUILD_DIR) and
# prints their tables. Figures only: nothing here passes or fails on time.
set -eu
build="${1:-build}"
for program in "$build"/bench_*; do
    [ -x "$program" ] || continue
    echo "== $(basename "$program")"
    "$program"
    echo
done
