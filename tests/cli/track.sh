#!/usr/bin/env bash
# `midframe track` end to end: usage errors (1), bad inputs (2) with the
# joint named; with ../shared/data, CesiumMan frames 0, 3, 6 tracked and
# reported against the truth (the report's figures: frame 0 exact, the mean
# and worst joint errors within 1.5x of those measured, voxels and mesh units
# consistent), and the nearest-bone segmentation's voxel counts adding up.
# (Moved here from tests/test_track.c: CLI behaviour in the CLI tests.)
# usage: track.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
repo="${2:-.}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

# at_most A B: is A <= B (decimals)?
at_most() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a <= b) }'; }

# --- refusals --------------------------------------------------------------------
box_obj "$tmp/box.obj" closed 0 0 0 1 2 1
expect 0 "the box as PLY" "$cli" convert "$tmp/box.obj" "$tmp/box.ply"
mesh="$tmp/box.ply" out="$tmp/out.json" rig="$tmp/rig.json"
# Every joint in the box's middle but the left knee, far outside the grid.
{
    printf '{"format":"midframe-rig/1","joints":{'
    first=1
    for joint in torso_center neck left_shoulder left_elbow right_shoulder right_elbow left_hip left_knee right_hip \
        right_knee; do
        [ "$first" = 1 ] || printf ','
        first=0
        if [ "$joint" = left_knee ]; then printf '"%s":[40,1,0.5]' "$joint"; else printf '"%s":[0.5,1,0.5]' "$joint"; fi
    done
    printf '}}\n'
} >"$rig"
expect 0 "track --help" "$cli" track --help
expect 1 "--up with --rig (it steers the automatic rig, tests/cli/rig.sh)" "$cli" track --rig "$rig" --up y "$mesh" -o "$out"
expect 1 "no -o" "$cli" track --rig "$rig" "$mesh"
expect 1 "--cost both" "$cli" track --rig "$rig" --cost both "$mesh" -o "$out"
expect 1 "the output over the input" "$cli" track --rig "$rig" "$mesh" -o "$mesh"
expect 2 "a missing frame" "$cli" track --rig "$rig" "$tmp/missing.ply" -o "$out"
expect 2 "a joint off the grid" "$cli" track --rig "$rig" --resolution 32 "$mesh" -o "$out"
says err "left_knee" "the joint off the grid is named"

# --- CesiumMan -----------------------------------------------------------------------
if shared_cesiumman "$repo" "cesiumman tracking"; then
    expect 0 "track CesiumMan 0, 3, 6 against the truth" "$cli" track --rig "$data/rig.json" \
        --labels "$data/labels.txt" --truth "$data/joints.json" --fps 8 --resolution 64 \
        "$data/frames/frame_000.ply" "$data/frames/frame_003.ply" "$data/frames/frame_006.ply" -o "$out"
    [ "$(jq -r .format "$out")" = "midframe-motion/1" ] || fail "the motion's format is $(jq -r .format "$out")"
    [ "$(jq '.frames | length' "$out")" = 3 ] || fail "the motion does not hold 3 frames"
    [ "$(jq .fps "$out")" = 8 ] || fail "the motion's fps is $(jq .fps "$out"), not 8"
    [ "$(jq '.frames[2].evaluations' "$out")" -gt 0 ] || fail "frame 2 has no cost evaluations"
    says out "truth step 3" "the report's truth step"
    # The report's figures (measured at -r 64: all joints mean 0.584, max 0.899 voxels).
    read -r voxel <<<"$(sed -n 's/.*voxel = \([0-9.e+-]*\) mesh units.*/\1/p' "$tmp/out")"
    read -r _ _ mean_vox max_vox mean_mesh max_mesh <<<"$(grep '^all joints ' "$tmp/out")"
    read -r _ knee_mean knee_max _ <<<"$(grep '^left_knee ' "$tmp/out")"
    read -r _ _ frame0_mean frame0_max _ <<<"$(grep '^0 ' "$tmp/out")"
    [ -n "$voxel" ] && [ -n "$mean_vox" ] && [ -n "$knee_mean" ] && [ -n "$frame0_mean" ] ||
        fail "the report lacks its voxel size, the all-joints row, the left_knee row or frame 0"
    [ "$frame0_mean" = 0.000 ] && [ "$frame0_max" = 0.000 ] || fail "frame 0 is not exact: $frame0_mean $frame0_max"
    at_most "$mean_vox" 0.88 || fail "all joints: mean error $mean_vox voxels > 0.88 (0.584 measured)"
    at_most "$max_vox" 1.35 || fail "all joints: worst error $max_vox voxels > 1.35 (0.899 measured)"
    at_most "$knee_mean" "$knee_max" || fail "left_knee: mean $knee_mean above its max $knee_max"
    awk -v v="$mean_vox" -v m="$mean_mesh" -v u="$voxel" 'BEGIN { exit !(m - v * u < 1e-4 && v * u - m < 1e-4) }' ||
        fail "all joints: $mean_vox voxels of $voxel is not $mean_mesh mesh units"
    awk -v v="$max_vox" -v m="$max_mesh" -v u="$voxel" 'BEGIN { exit !(m - v * u < 1e-4 && v * u - m < 1e-4) }' ||
        fail "all joints: $max_vox voxels of $voxel is not $max_mesh mesh units"

    # Nearest-bone segmentation (no labels) reports its voxel counts, which add up.
    expect 0 "track CesiumMan with the rig alone" "$cli" track --rig "$data/rig.json" --resolution 48 \
        "$data/frames/frame_000.ply" "$data/frames/frame_001.ply" -o "$out"
    says err "nearest bone" "the nearest-bone segmentation is reported"
    says err "right_shin" "the segments' voxel counts are listed"
    total=$(sed -n 's/^frame 0: \([0-9]*\) reference voxels (nearest bone):$/\1/p' "$tmp/err")
    sum=$(awk '/^  [a-z_]+ +[0-9]+ voxels$/ { s += $2; n++ } END { if (n == 10) print s }' "$tmp/err")
    [ -n "$total" ] && [ "$total" = "$sum" ] || fail "the segments' voxels ($sum) do not add up to $total"
fi

finish track.sh
