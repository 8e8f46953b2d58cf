#!/bin/bash
# Outlier-frame bench (issue 14, item 2): CesiumMan every 3rd frame (inputs
# 0, 3, ..., 45, truth 0..45), as it is and with input 8 (frame 24) moved
# 10 m along x, run by two builds of midframe (before and after the voxel
# size followed the body and each frame got its own window). Prints per build
# and input: the grid voxel size `run` reports, the eval Chamfer ratio of the
# mid-frames against repeating the nearest input (`midframe eval`: program /
# repeat, lower is better) over all mid-frames and over those away from the
# outlier (outside output frames 18 .. 30: the pairs that reach input 8 and
# the pairs beside them), and whether the outlier was warned about.
#
# Usage: bench/outlier_frame.sh [--build DIR] [--old DIR] [--data DIR] [--work DIR]
#   --build   build folder of the new midframe (default build)
#   --old     build folder of an older midframe to compare with (e.g. a
#             build of the previous release; none by default, a missing one
#             is skipped)
#   --data    CesiumMan folder (default ../shared/data/cesiumman-walk beside the repo)
#   --work    scratch folder (default: a fresh one under $TMPDIR, removed afterwards)
set -eu
repo="$(cd "$(dirname "$0")/.." && pwd)"
build="$repo/build"
old=""
data="$repo/../shared/data/cesiumman-walk"
work=""
while [ $# -gt 0 ]; do
    case "$1" in
    --build) build="$2"; shift ;;
    --old) old="$2"; shift ;;
    --data) data="$2"; shift ;;
    --work) work="$2"; shift ;;
    -h | --help) sed -n '2,/^set -eu/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "outlier_frame.sh: unknown argument $1" >&2; exit 1 ;;
    esac
    shift
done
[ -x "$build/midframe" ] || { echo "outlier_frame.sh: $build/midframe not built (--build DIR)" >&2; exit 1; }
[ -d "$data/frames" ] || { echo "outlier_frame.sh: no CesiumMan frames in $data (--data DIR)" >&2; exit 1; }
command -v jq >/dev/null || { echo "outlier_frame.sh: needs jq" >&2; exit 1; }
if [ -z "$work" ]; then
    work="$(mktemp -d "${TMPDIR:-/tmp}/mf-outlier.XXXXXX")"
    trap 'rm -rf "$work"' EXIT
fi

# The inputs: clean/ and far/ (input 8 moved 10 m, as ASCII PLY); truth/.
mkdir -p "$work/clean" "$work/far" "$work/truth"
for ((f = 0; f <= 45; f++)); do
    printf -v source '%s/frames/frame_%03d.ply' "$data" "$f"
    ln -sf "$source" "$(printf '%s/truth/t%03d.ply' "$work" "$f")"
    ((f % 3 == 0)) || continue
    printf -v name 'f%02d.ply' $((f / 3))
    ln -sf "$source" "$work/clean/$name"
    if ((f == 24)); then
        "$build/midframe" convert -q --format ply-ascii "$source" "$work/ascii.ply"
        awk '!body && /^element vertex / { n = $3 }
             !body { print; if ($0 == "end_header") body = 1; next }
             k < n { $1 = sprintf("%.9g", $1 + 10); k++ }
             { print }' "$work/ascii.ply" >"$work/far/$name"
    else
        ln -sf "$source" "$work/far/$name"
    fi
done

# ratio EVAL_JSON [LO HI]: sum of program over sum of repeat Chamfer of the
# mid-frames (outside output frames LO .. HI).
ratio() {
    jq --argjson lo "${2:-1}" --argjson hi "${3:-0}" '[.frames[] | select(.kind == "mid" and (.index < $lo or .index > $hi))]
        | (map(.program.chamfer) | add) / (map(.repeat.chamfer) | add) * 1000 | round / 1000' "$1"
}

printf '%-6s %-16s %10s %12s %14s %8s\n' build input voxel ratio_all ratio_away warned
for label in old new; do
    if [ "$label" = old ]; then bin="$old/midframe"; else bin="$build/midframe"; fi
    [ -x "$bin" ] || { echo "($label: $bin missing, skipped)"; continue; }
    for input in clean far; do
        out="$work/out-$label-$input"
        "$bin" run --rig "$data/rig.json" --labels "$data/labels.txt" "$work/$input" -o "$out" 2>"$out.log" ||
            { echo "$label $input: run failed: $(tail -1 "$out.log")"; continue; }
        voxel="$(sed -n 's/.*[ (]voxel \([0-9.e-]*\)[,;].*/\1/p' "$out.log" | tail -1)"
        "$bin" eval -q --samples 5000 --step 3 --result "$out" "$work/truth"
        warned=no
        grep -q "f08.ply (frame 8)" "$out.log" && warned=yes
        printf '%-6s %-16s %10s %12s %14s %8s\n' "$label" "$([ $input = far ] && echo 'frame 8 at +10m' || echo clean)" \
            "$voxel" "$(ratio "$out/eval.json")" "$(ratio "$out/eval.json" 18 30)" "$warned"
    done
done
