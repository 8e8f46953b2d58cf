#!/bin/bash
# End-to-end bench of the automatic rig (issue 15, "Targets"): how much the
# rig that midframe finds itself costs the mid-frames, scored by `midframe
# eval` (the mean Chamfer distance of the mid-frames to the held-out true
# frames over that of repeating the nearest input: "ratio", lower is better).
#
#   1. CesiumMan every 3rd frame (inputs 0, 3, ..., 45; truth 0..45) and every
#      6th (0, 6, ..., 42; truth 0..42), run with the automatic rig, with the
#      reference rig (cesiumman-walk/rig.json) and with the reference rig and
#      its labels (labels.txt); target: auto <= 1.1 x reference.
#   2. pjump-72 every 3rd frame (inputs 0, 3, ..., 69; truth 0..69), automatic
#      rig; target: ratio <= 0.30.
#   With --jitter, CesiumMan's every 3rd and every 6th also run with each rig
#      (the automatic one as its run wrote it, and the reference) moved by a
#      third of a voxel (0.3% of the body's height) along +-x, +-y and +-z:
#      the ratio at large steps swings with such a move of the whole rig
#      (the voxels' phase; every 6th from 0.25 to 0.45 for the reference
#      rig, 0.33 to 0.75 for an automatic one), so the medians over the
#      seven runs are compared too.
#   3. Rotation invariance: CesiumMan every 3rd with every frame rotated by one
#      fixed rotation (bench_rig --rotate-seq: z-up, +90 degrees about x, and
#      moved by (0.5, -1, 2); --oblique adds the oblique rotation too), the
#      automatic rig, scored against the rotated truth; target: within +-5% of
#      the upright ratio.
# The automatic rig is `midframe run` without --rig when the build has it
# (its `run --help` mentions the automatic rig), else `bench_rig --write-rig`
# on input 0 and then `run --rig`. Prints every command it runs, the figures,
# and a summary table. A missing data set is skipped with a line saying so.
# About 2 minutes on 2 cores (pjump-72 is most of it).
#
# Usage: bench/rig_e2e.sh [--build DIR] [--data DIR] [--work DIR] [--samples N] [--oblique] [--jitter] [--previews DIR]
#   --build    build folder with midframe and bench_rig (default build)
#   --data     the shared data folder (default ../shared/data beside the repo, or $MF_SHARED_DATA)
#   --work     scratch folder (default: a fresh one under $TMPDIR, removed afterwards)
#   --samples  eval's samples a surface (default 20000)
#   --oblique  also the oblique rotation in step 3
#   --jitter   also the medians over the rigs moved by a third of a voxel (about 6 more minutes)
#   --previews keep the automatic rigs' previews (PNG, one per run) in DIR, to look at
set -eu
repo="$(cd "$(dirname "$0")/.." && pwd)"
build="$repo/build"
data="${MF_SHARED_DATA:-$repo/../shared/data}"
work=""
samples=20000
oblique=0
jitter=0
previews=""
while [ $# -gt 0 ]; do
    case "$1" in
    --build) build="$2"; shift ;;
    --data) data="$2"; shift ;;
    --work) work="$2"; shift ;;
    --samples) samples="$2"; shift ;;
    --oblique) oblique=1 ;;
    --jitter) jitter=1 ;;
    --previews) previews="$2"; shift ;;
    -h | --help) sed -n '2,/^set -eu/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "rig_e2e.sh: unknown argument $1" >&2; exit 1 ;;
    esac
    shift
done
midframe="$build/midframe"
for tool in "$midframe" "$build/bench_rig"; do
    [ -x "$tool" ] || { echo "rig_e2e.sh: $tool not built (--build DIR)" >&2; exit 1; }
done
command -v jq >/dev/null || { echo "rig_e2e.sh: needs jq" >&2; exit 1; }
if [ -z "$work" ]; then
    work="$(mktemp -d "${TMPDIR:-/tmp}/mf-rig-e2e.XXXXXX")"
    trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work"
if [ -n "$previews" ]; then mkdir -p "$previews"; fi

# The CLI's own automatic rig, or bench_rig's stand-in for it.
if "$midframe" run --help 2>&1 | grep -qi automatic; then
    auto_mode=cli
else
    auto_mode=bench_rig
fi

# show ARGS...: prints a command with its input lists shortened (first, ..., last).
show() {
    local words=() ply=() word
    for word in "$@"; do
        if [[ "$word" == *.ply ]]; then ply+=("$word"); continue; fi
        if [ ${#ply[@]} -gt 0 ]; then words+=("$(short_list "${ply[@]}")"); ply=(); fi
        words+=("$word")
    done
    if [ ${#ply[@]} -gt 0 ]; then words+=("$(short_list "${ply[@]}")"); fi
    echo "  \$ ${words[*]}"
}
short_list() {
    if [ $# -le 2 ]; then echo "$*"; else echo "$1 ... ${!#} (${#} files)"; fi
}

# frames DIR LAST STEP: sets truth=(frames 0..LAST) and inputs=(every STEP-th of them).
frames() {
    local dir="$1" last="$2" step="$3" i
    truth=()
    inputs=()
    for ((i = 0; i <= last; i++)); do truth+=("$(printf '%s/frame_%03d.ply' "$dir" "$i")"); done
    for ((i = 0; i <= last; i += step)); do inputs+=("${truth[$i]}"); done
}

# run_eval NAME STEP RIG: runs the inputs with RIG (auto, ref, ref+labels),
# scores them against the truth, sets ratio and prints both commands.
run_eval() {
    local name="$1" step="$2" rig="$3" out="$work/$1" rig_args=()
    rm -rf "$out"
    case "$rig" in
    ref) rig_args=(--rig "$data/cesiumman-walk/rig.json") ;;
    ref+labels) rig_args=(--rig "$data/cesiumman-walk/rig.json" --labels "$data/cesiumman-walk/labels.txt") ;;
    moved:*) rig_args=(--rig "${rig#moved:}") ;;
    moved+labels:*) rig_args=(--rig "${rig#moved+labels:}" --labels "$data/cesiumman-walk/labels.txt") ;;
    auto)
        if [ "$auto_mode" = bench_rig ]; then
            show "$build/bench_rig" --write-rig "${inputs[0]}" "$work/$name.rig.json" --preview "$work/$name.rig.png"
            local said
            if ! said=$("$build/bench_rig" --write-rig "${inputs[0]}" "$work/$name.rig.json" \
                --preview "$work/$name.rig.png" 2>&1); then
                keep_preview "$work/$name.rig.png" "$name"
                echo "  $name: no rig: $said"
                ratio=-
                return
            fi
            echo "    $said"
            keep_preview "$work/$name.rig.png" "$name"
            rig_args=(--rig "$work/$name.rig.json")
        fi ;;
    esac
    local command=("$midframe" run --factor "$step" "${rig_args[@]}" "${inputs[@]}" -o "$out")
    show "${command[@]}"
    local start=$SECONDS
    if ! "${command[@]}" >"$out.log" 2>&1; then
        echo "  $name: run failed: $(grep -m1 'error:' "$out.log" || tail -1 "$out.log")"
        if [ "$rig" = auto ]; then keep_preview "$out/rig.png" "$name"; fi
        ratio=-
        return
    fi
    if [ "$rig" = auto ] && [ "$auto_mode" = cli ]; then
        sed "s|$work|WORK|g" "$out.log" | grep -i 'rig' | head -2 | sed 's/^/    /'
        keep_preview "$out/rig.png" "$name"
    fi
    show "$midframe" eval -q --samples "$samples" --step "$step" --result "$out" "${truth[@]}"
    "$midframe" eval -q --samples "$samples" --step "$step" --result "$out" "${truth[@]}"
    ratio=$(jq -r '.summary.ratio_chamfer * 10000 | round / 10000' "$out/eval.json")
    echo "  $name: ratio to repeat $ratio ($((SECONDS - start)) s)"
}

# move_rig IN OUT AXIS SIGN: IN moved by 0.3% of its height (head top over
# the lower foot, y up) along axis 0..2, in direction SIGN.
move_rig() {
    jq -c --argjson axis "$3" --argjson sign "$4" '
        (0.003 * (.ends.head_top[1] - ([.ends.left_foot[1], .ends.right_foot[1]] | min))) as $d |
        def moved: [range(0; 3)] as $i | [., $i] | transpose |
            map(if .[1] == $axis then .[0] + $sign * $d else .[0] end);
        .joints |= map_values(moved) | .ends |= map_values(moved)' "$1" >"$2"
}

# median VALUES...: the middle value (of an odd count), - when one is missing.
median() {
    local v
    for v in "$@"; do [ "$v" = - ] && { echo -; return; }; done
    printf '%s\n' "$@" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }'
}

# jitter_runs STEP RIG FILE: the seven ratios (FILE as it is and moved six
# ways) into moved_ratios, for RIG (auto, ref, ref+labels: the labels kept).
jitter_runs() {
    local step="$1" rig="$2" file="$3" axis sign name moved=moved
    [ "$rig" = ref+labels ] && moved=moved+labels
    moved_ratios=("${result[cesiumman-$step-$rig]}")
    for axis in 0 1 2; do
        for sign in 1 -1; do
            name="cesiumman-$step-$rig-moved-$axis$sign"
            move_rig "$file" "$work/$name.rig.json" "$axis" "$sign"
            run_eval "$name" "$step" "$moved:$work/$name.rig.json"
            moved_ratios+=("$ratio")
        done
    done
}

# keep_preview PNG NAME: copies an automatic rig's preview to --previews DIR as NAME.png.
keep_preview() {
    if [ -n "$previews" ] && [ -f "$1" ]; then
        cp "$1" "$previews/$2.png"
        echo "    preview: $previews/$2.png"
    fi
}

# quotient A B: A / B to 3 decimals, or - when either is missing.
quotient() {
    if [ "$1" = - ] || [ "$2" = - ]; then echo -; else awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a / b }'; fi
}

echo "## rig_e2e: the automatic rig end to end (automatic rig by: $auto_mode; $samples samples a surface)"
echo
declare -A result
cesium="$data/cesiumman-walk"
if [ -f "$cesium/rig.json" ] && [ -d "$cesium/frames" ]; then
    for step in 3 6; do
        frames "$cesium/frames" $((45 / step * step)) "$step"
        for rig in auto ref ref+labels; do
            run_eval "cesiumman-$step-$rig" "$step" "$rig"
            result[cesiumman-$step-$rig]=$ratio
        done
        if [ "$jitter" -eq 1 ]; then
            auto_rig="$work/cesiumman-$step-auto/rig.json"
            [ "$auto_mode" = bench_rig ] && auto_rig="$work/cesiumman-$step-auto.rig.json"
            for rig in auto ref ref+labels; do
                file="$cesium/rig.json"
                [ "$rig" = auto ] && file="$auto_rig"
                if [ -f "$file" ]; then jitter_runs "$step" "$rig" "$file"; else moved_ratios=(-); fi
                result[cesiumman-$step-$rig-median]=$(median "${moved_ratios[@]}")
                echo "  cesiumman-$step-$rig: median of ${#moved_ratios[@]}: ${result[cesiumman-$step-$rig-median]} (${moved_ratios[*]})"
            done
        fi
    done
    rotations=(z-up)
    [ "$oblique" -eq 1 ] && rotations+=(oblique)
    for rotation in "${rotations[@]}"; do
        show "$build/bench_rig" --rotate-seq "$cesium/frames" "$work/cesiumman-$rotation" --rotation "$rotation"
        "$build/bench_rig" --rotate-seq "$cesium/frames" "$work/cesiumman-$rotation" --rotation "$rotation"
        frames "$work/cesiumman-$rotation" 45 3
        run_eval "cesiumman-$rotation-3-auto" 3 auto
        result[cesiumman-$rotation-3-auto]=$ratio
    done
else
    echo "(no CesiumMan data at $cesium: skipped)"
fi
if [ -d "$data/pjump-72/frames" ]; then
    frames "$data/pjump-72/frames" 69 3
    run_eval "pjump-3-auto" 3 auto
    result[pjump-3-auto]=$ratio
else
    echo "(no pjump-72 data at $data/pjump-72: skipped)"
fi

echo
echo "### Mean Chamfer ratio to repeat (midframe eval; lower is better)"
echo
echo "| input set | auto | reference | reference+labels | auto / reference | auto / ref+labels |"
echo "|---|---:|---:|---:|---:|---:|"
for step in 3 6; do
    [ -n "${result[cesiumman-$step-auto]+set}" ] || continue
    a=${result[cesiumman-$step-auto]} r=${result[cesiumman-$step-ref]} l=${result[cesiumman-$step-ref+labels]}
    echo "| CesiumMan every ${step}th | $a | $r | $l | $(quotient "$a" "$r") | $(quotient "$a" "$l") |" |
        sed 's/every 3th/every 3rd/'
done
if [ "$jitter" -eq 1 ]; then
    for step in 3 6; do
        [ -n "${result[cesiumman-$step-auto-median]+set}" ] || continue
        a=${result[cesiumman-$step-auto-median]} r=${result[cesiumman-$step-ref-median]}
        l=${result[cesiumman-$step-ref+labels-median]}
        echo "| CesiumMan every ${step}th, median of the rig moved 7 ways | $a | $r | $l | $(quotient "$a" "$r") | $(quotient "$a" "$l") |" |
            sed 's/every 3th/every 3rd/'
    done
fi
if [ -n "${result[pjump-3-auto]+set}" ]; then echo "| pjump-72 every 3rd | ${result[pjump-3-auto]} | | | | |"; fi
echo
echo "Targets: auto / reference <= 1.1 on CesiumMan; pjump-72 <= 0.30."
if [ -n "${result[cesiumman-3-auto]+set}" ]; then
    echo
    echo "### Rotation invariance (CesiumMan every 3rd, automatic rig; target: rotated / upright within 0.95..1.05)"
    echo
    echo "| rotation | ratio | upright | rotated / upright |"
    echo "|---|---:|---:|---:|"
    for rotation in "${rotations[@]}"; do
        a=${result[cesiumman-$rotation-3-auto]} u=${result[cesiumman-3-auto]}
        echo "| $rotation | $a | $u | $(quotient "$a" "$u") |"
    done
fi
