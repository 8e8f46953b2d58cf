#!/bin/sh
# Runs every benchmark program (bench/bench_*.c, built into BUILD_DIR) and
# prints their tables. Figures only: nothing here passes or fails on time.
# BUILD_DIR defaults to build-release, the tree of `make bench` (asserts off,
# the shipped build's flags); the test tree `build` has asserts on.
set -eu
build="${1:-build-release}"
ls "$build"/bench_* >/dev/null 2>&1 || { echo "bench/run.sh: no bench_* in $build (make bench-build)" >&2; exit 1; }
for program in "$build"/bench_*; do
    [ -x "$program" ] || continue
    echo "== $(basename "$program")"
    "$program"
    echo
done
