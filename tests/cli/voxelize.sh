#!/usr/bin/env bash
# `midframe voxelize` end to end: one lattice for all frames, point clouds of
# the occupied voxel centres (counts and bounds known exactly for boxes on a
# 0.125 lattice), Euclidean distances, and the refusals (an output that is, or
# links to, an input; two inputs of one name; bad options; missing files).
# (Moved here from tests/test_voxelize.c: CLI behaviour in the CLI tests.)
# usage: voxelize.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

# Frame a: the unit cube (PLY); frame b: [1,2] x [0,1] x [0,3] (OBJ).
box_obj "$tmp/a.obj" closed 0 0 0 1 1 1
expect 0 "the cube as PLY" "$cli" convert "$tmp/a.obj" "$tmp/a.ply"
rm "$tmp/a.obj"
box_obj "$tmp/b.obj" closed 1 0 0 2 1 3
a="$tmp/a.ply" b="$tmp/b.obj" out="$tmp/clouds"

# Voxels of 0.125: each frame in its own window of one lattice, so both
# clouds sit on one lattice of centres at 0.0625 + 0.125 k; every voxel a
# face passes through is occupied too: 10 x 10 x 10 and 10 x 10 x 26.
expect 0 "voxelize two frames" "$cli" voxelize -q -s 0.125 "$a" "$b" -o "$out"
expect 0 "info on the clouds" "$cli" info "$out/a_voxels.ply" "$out/b_voxels.ply"
has_value a_voxels.ply vertices 1000
has_value a_voxels.ply triangles 0
has_value a_voxels.ply "bounding box" "[-0.0625, -0.0625, -0.0625] .. [1.0625, 1.0625, 1.0625]"
has_value b_voxels.ply vertices 2600
has_value b_voxels.ply triangles 0
has_value b_voxels.ply "bounding box" "[0.9375, -0.0625, -0.0625] .. [2.0625, 1.0625, 3.0625]"
# Every centre on the lattice (ASCII copy of the cloud).
expect 0 "the cloud as ASCII" "$cli" convert --format ply-ascii "$out/b_voxels.ply" "$tmp/b-ascii.ply"
off_lattice=$(awk '/^end_header/ { body = 1; next }
    body { for (k = 1; k <= 3; k++) { u = ($k - 0.0625) / 0.125; if (u != int(u) && u != int(u) - 1) bad++ } }
    END { print bad + 0 }' "$tmp/b-ascii.ply")
[ "$off_lattice" = 0 ] || fail "$off_lattice coordinates of b's cloud are off the 0.125 lattice"

# Euclidean works too.
expect 0 "voxelize -d euclidean" "$cli" voxelize -q -d euclidean --voxel-size 0.05 "$a" -o "$out"
expect 0 "info on the Euclidean run's cloud" "$cli" info "$out/a_voxels.ply"
has_value a_voxels.ply triangles 0
# Refusals: an output that is a link to an input, two inputs of one name, bad
# options, no output, a missing file.
rm "$out/a_voxels.ply" && ln -s "$a" "$out/a_voxels.ply"
expect 1 "an output linked to the input" "$cli" voxelize -q "$a" -o "$out"
expect 0 "the input behind the link still reads" "$cli" info "$a"
has_value a.ply vertices 8
mkdir "$tmp/sub" && cp "$a" "$tmp/sub/a.ply"
expect 1 "two inputs named a.ply" "$cli" voxelize -q "$a" "$tmp/sub/a.ply" -o "$tmp/two"
expect 1 "-d chebyshev" "$cli" voxelize -q -d chebyshev "$a" -o "$tmp/x"
expect 1 "-r with -s" "$cli" voxelize -q -r 40 -s 0.1 "$a" -o "$tmp/x"
expect 1 "no -o" "$cli" voxelize -q "$a"
expect 2 "a missing file" "$cli" voxelize -q "$tmp/missing.ply" -o "$tmp/x"
expect 0 "voxelize --help" "$cli" voxelize --help

finish voxelize.sh
