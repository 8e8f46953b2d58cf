#!/bin/sh
# The README's first command (`make demo`, run as `sh scripts/demo.sh build/midframe`):
# a synthetic clip of a body raising both arms overhead and lowering them
# (`midframe synth --motion arms`), every 3rd frame fed to `midframe run` (3x:
# two mid-frames per pair), and the mid-frames scored against the held-out
# true frames by `midframe eval`: the program versus repeating the nearest
# input frame. Then the same with the paper's settings, for comparison.
set -eu
cli="$1"
frames=31
work=$(mktemp -d "${TMPDIR:-/tmp}/midframe-demo.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM

echo "== midframe synth --motion arms --frames $frames"
"$cli" synth --motion arms --frames "$frames" -o "$work/clip" -q

# Every 3rd frame in: frame_0000, frame_0003, ... (the others are held out).
inputs=""
i=0
for frame in "$work"/clip/frame_*.ply; do
    if [ $((i % 3)) -eq 0 ]; then
        inputs="$inputs $frame"
    fi
    i=$((i + 1))
done

echo "== midframe run (defaults: two-sided cost, 3 passes, lost-limb recovery, rigid smooth mid-frames, --blend 1.5 --refine on --color blend), every 3rd frame in"
# shellcheck disable=SC2086 # the frame paths come from mktemp and synth: no spaces
"$cli" run --rig "$work/clip/rig.json" --labels "$work/clip/labels.txt" $inputs -o "$work/run"
echo "== midframe eval: mid-frames against the held-out frames (program) and the nearest input (repeat)"
"$cli" eval --step 3 --result "$work/run" "$work/clip"

echo
echo "== the paper's settings: --paper (--cost one-sided --voxels all --passes 1 --recover off --interp linear --blend 0 --refine off --color keep)"
# shellcheck disable=SC2086
"$cli" run -q --paper --rig "$work/clip/rig.json" \
    --labels "$work/clip/labels.txt" $inputs -o "$work/paper"
"$cli" eval -q --step 3 --result "$work/paper" "$work/clip" -o "$work/paper/eval.json"
printf 'paper settings: mean chamfer of the mid-frames / repeat = '
sed -n 's/.*"ratio_chamfer": *\([0-9.e+-]*\).*/\1/p' "$work/paper/eval.json" | head -1
