#!/bin/bash
# Fidelity bench (issue 9): how close midframe's mid-frames come to the real
# in-between frames, per sequence, step and setting, scored by `midframe eval`.
#
# Sequences: CesiumMan (../shared/data/cesiumman-walk) every 3rd frame
# (frames 0,3,...,45 in, truth 0..45) and every 6th (0,6,...,42 in, truth
# 0..42); synthetic walk, dance and arms (`midframe synth`, 37 frames) every
# 3rd and every 6th frame. Settings: the defaults, the paper's mode, and each
# feature switched on its own; for CesiumMan also the correspondence oracle
# (bench_oracle: linear interpolation of the true vertex correspondence).
#
# Columns: mean and 95th-percentile Chamfer of the mid-frames (mesh units),
# the repeat baseline's mean, their ratio; the s = 1 Chamfer of each pair's
# moved mesh t1 against mesh t2 (articulated / refined, `run --endpoint-stats`);
# the pop (bench_pop: mean Chamfer from the last mid-frame into the next input,
# between consecutive mid-frames, and their ratio); the mid-frames' colour
# error against the truth (RGB distance, 0..441, to the truth's colour at the
# nearest point of its surface); seconds per input frame (the run's stages,
# without the end-point scoring: wall clock, so only indicative on a busy
# machine -- bench_run --speed measures speed).
#
# Usage: bench/fidelity.sh [--quick] [--build DIR] [--data DIR] [--work DIR]
#   --quick   CesiumMan and synthetic dance every 3rd and 6th, the default,
#             paper, --timing constant and --recover off settings, 5,000
#             samples (a few minutes on 2 cores); the full run takes about
#             half an hour.
#   --build   build folder with midframe, bench_oracle, bench_pop (default
#             build-release, the `make bench-build` tree: asserts off, so the
#             seconds are the shipped build's; the figures are the same in the
#             test tree, --build build)
#   --data    CesiumMan folder (default ../shared/data/cesiumman-walk beside the repo)
#   --work    scratch folder (default: a fresh one under $TMPDIR, removed afterwards)
set -eu
repo="$(cd "$(dirname "$0")/.." && pwd)"
build="$repo/build-release"
data="$repo/../shared/data/cesiumman-walk"
work=""
quick=0
while [ $# -gt 0 ]; do
    case "$1" in
    --quick) quick=1 ;;
    --build) build="$2"; shift ;;
    --data) data="$2"; shift ;;
    --work) work="$2"; shift ;;
    -h | --help) sed -n '2,/^set -eu/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "fidelity.sh: unknown argument $1" >&2; exit 1 ;;
    esac
    shift
done
midframe="$build/midframe"
for tool in "$midframe" "$build/bench_oracle" "$build/bench_pop"; do
    [ -x "$tool" ] || { echo "fidelity.sh: $tool not built (make bench-build, or --build DIR)" >&2; exit 1; }
done
command -v jq >/dev/null || { echo "fidelity.sh: needs jq" >&2; exit 1; }
if [ -z "$work" ]; then
    work="$(mktemp -d "${TMPDIR:-/tmp}/mf-fidelity.XXXXXX")"
    trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work/synth"

samples=20000
if [ "$quick" -eq 1 ]; then
    samples=5000
    sequences="cesiumman:3 cesiumman:6 dance:3 dance:6"
    settings=("default|" "paper|--paper" "--timing constant|--timing constant" "--recover off|--recover off")
else
    sequences="cesiumman:3 cesiumman:6 walk:3 walk:6 dance:3 dance:6 arms:3 arms:6"
    settings=("default|" "paper|--paper" "--timing constant|--timing constant" "--recover off|--recover off"
        "--passes 2|--passes 2" "--refine off|--refine off" "--color keep|--color keep"
        "--interp linear|--interp linear" "--cost one-sided|--cost one-sided" "--blend 0|--blend 0"
        "--refine-iterations 4 --refine-smooth 4|--refine-iterations 4 --refine-smooth 4"
        "--refine-iterations 1|--refine-iterations 1" "--refine-smooth 0|--refine-smooth 0")
fi

# frames_of SEQUENCE STEP: sets truth=(...) at output rate and inputs=(...) every STEP-th.
frames_of() {
    local sequence="$1" step="$2" last i
    truth=()
    inputs=()
    if [ "$sequence" = cesiumman ]; then
        last=$((45 / step * step))
        for ((i = 0; i <= last; i++)); do truth+=("$(printf '%s/frames/frame_%03d.ply' "$data" "$i")"); done
        rig=(--rig "$data/rig.json" --labels "$data/labels.txt")
    else
        last=36
        for ((i = 0; i <= last; i++)); do truth+=("$(printf '%s/synth/%s/frame_%04d.ply' "$work" "$sequence" "$i")"); done
        rig=(--rig "$work/synth/$sequence/rig.json" --labels "$work/synth/$sequence/labels.txt")
    fi
    for ((i = 0; i <= last; i += step)); do inputs+=("${truth[$i]}"); done
}

# row SEQUENCE STEP NAME RESULT_DIR [ENDPOINTS SECONDS]: scores a result folder and prints one line.
row() {
    local sequence="$1" step="$2" name="$3" out="$4" endpoints="${5:-- -}" seconds="${6:--}"
    "$midframe" eval -q --samples "$samples" --step "$step" --result "$out" "${truth[@]}"
    local summary
    summary=$(jq -r '.summary | "\(.program.chamfer_mean) \(.program.chamfer_p95) \(.repeat.chamfer_mean) \(.ratio_chamfer)"' \
        "$out/eval.json")
    local pop
    pop=$("$build/bench_pop" --step "$step" --samples "$samples" "$out" "${truth[@]}" |
        awk '{v[$1] = $2} END {printf "%s %s %s %s", v["into_input"], v["mid_step"], v["jump_ratio"], v["color_error"]}')
    # shellcheck disable=SC2086 # word splitting of the figures is intended
    printf '%-9s %4s  %-24s %9.6f %9.6f %9.6f %6.3f  %9s %9s  %9.6f %9.6f %6.3f %6.1f %7s\n' \
        "$sequence" "$step" "$name" $summary $endpoints $pop "$seconds"
}

echo "midframe fidelity bench ($([ "$quick" -eq 1 ] && echo quick || echo full), $samples samples a surface, seed 0)"
printf '%-9s %4s  %-24s %9s %9s %9s %6s  %9s %9s  %9s %9s %6s %6s %7s\n' sequence step setting mean p95 repeat ratio \
    "s1_artic" "s1_refin" into_in mid_step jump colour s/frame

have_cesium=1
[ -f "$data/rig.json" ] || have_cesium=0
for item in $sequences; do
    sequence="${item%%:*}"
    step="${item##*:}"
    if [ "$sequence" = cesiumman ] && [ "$have_cesium" -eq 0 ]; then
        echo "(no CesiumMan data at $data: skipped)"
        continue
    fi
    if [ "$sequence" != cesiumman ] && [ ! -d "$work/synth/$sequence" ]; then
        "$midframe" synth -q --motion "$sequence" --frames 37 -o "$work/synth/$sequence"
    fi
    frames_of "$sequence" "$step"
    for entry in "${settings[@]}"; do
        name="${entry%%|*}"
        options="${entry#*|}"
        out="$work/run"
        rm -rf "$out"
        # shellcheck disable=SC2086 # options are words
        "$midframe" run -v --endpoint-stats $options --factor "$step" "${rig[@]}" "${inputs[@]}" -o "$out" \
            2>"$work/run.log" >/dev/null || { echo "run failed: $sequence $step $name" >&2; cat "$work/run.log" >&2; continue; }
        endpoints=$(sed -n 's/.*mean chamfer \([0-9.e+-]*\) articulated, \([0-9.e+-]*\) refined.*/\1 \2/p' "$work/run.log")
        [ -n "$endpoints" ] || endpoints="- -"
        seconds=$(awk -v n="${#inputs[@]}" '/^  [a-z]+ +[0-9.]+ ms$/ {
            total += $(NF - 1) } END { printf "%.3f", total / 1000 / n }' "$work/run.log")
        row "$sequence" "$step" "$name" "$out" "$endpoints" "$seconds"
    done
    if [ "$sequence" = cesiumman ]; then
        rm -rf "$work/oracle"
        "$build/bench_oracle" --step "$step" -o "$work/oracle" "${truth[@]}"
        row "$sequence" "$step" "oracle (correspondence)" "$work/oracle"
    fi
done
