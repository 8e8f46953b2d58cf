#!/usr/bin/env bash
# Builds the libFuzzer targets fuzz/fuzz_*.c with clang (-fsanitize=fuzzer,
# address,undefined; the library sources compiled by clang with coverage
# feedback, asserts on) and runs each one for SECONDS with its seed corpus
# tests/corpus/<name>/ (and the dictionary fuzz/<name>.dict where there is
# one), which is only read: what the fuzzer adds goes to a
# scratch folder under BUILD_DIR. Prints executions, coverage (cov: edges,
# ft: features) and the outcome per target; fails when any target finds a
# crash, a leak, a timeout (-timeout=10 s per input) or an out-of-memory
# (-rss_limit_mb=2048), leaving the input under BUILD_DIR/fuzz-work/<name>/artifacts/.
#
# usage: scripts/fuzz.sh [BUILD_DIR [SECONDS [TARGET...]]]
#   BUILD_DIR  default build-fuzzers;  SECONDS  default 60 (FUZZ_SECONDS)
#   TARGET     ply obj off rig labels motion (default: all)
#   FUZZ_JOBS  targets run at the same time (default 1)
# A crash found is fixed and its input committed as a regression file:
#   cp BUILD_DIR/fuzz-work/ply/artifacts/crash-... tests/corpus/ply/broken-fuzz-<what>.ply
# (ok-fuzz-<what> when the input is a valid file); tests/test_corpus.c replays it.
set -euo pipefail
cd "$(dirname "$0")/.."

build="${1:-build-fuzzers}"
seconds="${2:-${FUZZ_SECONDS:-60}}"
shift $(($# > 2 ? 2 : $#))
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(ply obj off rig labels motion)
jobs="${FUZZ_JOBS:-1}"

if ! command -v clang >/dev/null; then
    echo "fuzz: clang is needed (apt-get install clang libclang-rt-14-dev libomp-dev)" >&2
    exit 1
fi

# RelWithDebInfo without its -DNDEBUG: the library's asserts stay on.
cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DMF_FUZZ=ON -DMF_WERROR=OFF -DMF_TESTS=OFF -DMF_BENCH=OFF \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g" >/dev/null
if ! cmake --build "$build" -j "${JOBS:-2}" --target "${targets[@]/#/fuzz_}" >"$build/build.log" 2>&1; then
    cat "$build/build.log" >&2
    exit 1
fi
for t in "${targets[@]}"; do
    [ -x "$build/fuzz_$t" ] || { echo "fuzz: $build/fuzz_$t was not built" >&2; exit 1; }
done

export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"

run_target() {
    local t="$1" work="$build/fuzz-work/$1"
    rm -rf "$work"
    mkdir -p "$work/corpus" "$work/artifacts"
    local rc=0 dict=()
    [ -f "fuzz/$t.dict" ] && dict=(-dict="fuzz/$t.dict")
    "$build/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
        -print_final_stats=1 -artifact_prefix="$work/artifacts/" "${dict[@]}" "$work/corpus" "tests/corpus/$t" \
        >"$work/log" 2>&1 || rc=$?
    echo "$rc" >"$work/rc"
}

start=$(date +%s)
running=0
for t in "${targets[@]}"; do
    run_target "$t" &
    running=$((running + 1))
    if [ "$running" -ge "$jobs" ]; then
        wait -n || true
        running=$((running - 1))
    fi
done
wait

failed=0
printf '%-8s %12s %9s %7s %7s %8s  %s\n' target executions exec/s cov ft corpus result
for t in "${targets[@]}"; do
    work="$build/fuzz-work/$t"
    rc=$(cat "$work/rc")
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log" | tail -1)
    speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/log" | tail -1)
    last=$(grep -E '^#[0-9]+.*cov: ' "$work/log" | tail -1 || true)
    cov=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' <<<"$last")
    ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
    corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
    result=clean
    if [ "$rc" -ne 0 ]; then
        result="FAILED (exit $rc)"
        failed=1
    fi
    printf '%-8s %12s %9s %7s %7s %8s  %s\n' "$t" "${runs:-?}" "${speed:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$result"
done
echo "fuzz: ${#targets[@]} target(s), ${seconds} s each, ${jobs} at a time, $(($(date +%s) - start)) s in all"
if [ "$failed" -ne 0 ]; then
    for t in "${targets[@]}"; do
        work="$build/fuzz-work/$t"
        [ "$(cat "$work/rc")" -eq 0 ] && continue
        echo "---- fuzz_$t (log: $work/log)" >&2
        grep -E "ERROR|SUMMARY|broken promise|runtime error|Test unit written" "$work/log" | head -20 >&2 || true
        ls "$work/artifacts" >&2
    done
    exit 1
fi
