#!/usr/bin/env bash
# The default thread count against --threads 1, on an idle machine and with
# busy-loop processes (issue 14, item 12): `midframe run` on a fixed small
# input (a synthetic walk, every frame an input), REPEATS runs each, median
# wall time, for the new binary and the old one, all in the same run. Prints
# the table and the load average before the runs (the machine may be shared).
# usage: bench/threads_load.sh [--build DIR] [--old DIR] [--repeats N] [--frames N]
set -u
build=build
old="" # an older build to compare with, e.g. the previous release's
repeats=5
frames=8
while [ $# -gt 0 ]; do
    case "$1" in
    --build) build="$2"; shift 2 ;;
    --old) old="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    *) echo "usage: $0 [--build DIR] [--old DIR] [--repeats N] [--frames N]" >&2; exit 1 ;;
    esac
done
new_cli="$build/midframe"
old_cli="$old/midframe"
[ -x "$new_cli" ] || { echo "no $new_cli" >&2; exit 1; }
binaries=new
if [ -n "$old" ]; then
    [ -x "$old_cli" ] || { echo "no $old_cli (--old DIR)" >&2; exit 1; }
    binaries="new old"
fi
tmp="$(mktemp -d)"
busy=()
stop_busy() {
    for pid in "${busy[@]}"; do kill "$pid" 2>/dev/null; done
    wait 2>/dev/null
    busy=()
}
trap 'stop_busy; rm -rf "$tmp"' EXIT
unset OMP_NUM_THREADS OMP_WAIT_POLICY GOMP_SPINCOUNT

"$new_cli" synth -q -m walk -n "$frames" --resolution 96 -o "$tmp/in" || exit 1

# median_run CLI ARGS...: the median wall seconds of REPEATS runs.
median_run() {
    local cli="$1"
    shift
    for _ in $(seq "$repeats"); do
        rm -rf "$tmp/out"
        local start end
        start=$(date +%s.%N)
        "$cli" run -q --rig "$tmp/in/rig.json" "$@" "$tmp/in" -o "$tmp/out" || { echo nan; return; }
        end=$(date +%s.%N)
        echo "$end - $start" | bc -l
    done | sort -g | awk '{ v[NR] = $1 } END { printf "%.2f", NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}

cores=$(nproc)
echo "midframe run on $frames synthetic walk frames, median of $repeats runs; $cores cores;" \
    "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-12s %-8s %10s %10s %8s\n' "load" "binary" "default_s" "threads1_s" "ratio"
for load in 0 1 "$cores"; do
    for _ in $(seq "$load"); do
        (while :; do :; done) &
        busy+=($!)
    done
    sleep 1
    for which in $binaries; do
        cli=$new_cli
        [ "$which" = old ] && cli=$old_cli
        default=$(median_run "$cli")
        one=$(median_run "$cli" --threads 1)
        ratio=$(echo "$default / $one" | bc -l 2>/dev/null)
        printf '%-12s %-8s %10s %10s %8.2f\n' "$load busy" "$which" "$default" "$one" "${ratio:-0}"
    done
    stop_busy
done
# Same results whatever the team: the default's frames equal --threads 1's.
"$new_cli" run -q --rig "$tmp/in/rig.json" "$tmp/in" -o "$tmp/a" && "$new_cli" run -q --rig "$tmp/in/rig.json" \
    --threads 1 "$tmp/in" -o "$tmp/b" && diff -rq -x .midframe-run.json "$tmp/a" "$tmp/b" >/dev/null &&
    echo "output frames and motion.json of the default and of --threads 1: identical" || echo "outputs DIFFER between thread counts"
