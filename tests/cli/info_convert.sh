#!/usr/bin/env bash
# `midframe info` figures (format, counts, bounds, boundary and non-manifold
# edges, components, closed) on a closed box, an open one and a box with a
# fin, a bad file among good ones; `midframe convert` between formats
# (content decides over the name), exact round trips and its refusals.
# (Moved here from tests/test_mesh_io.c: CLI behaviour in the CLI tests.)
# usage: info_convert.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

# --- info ------------------------------------------------------------------------
box_obj "$tmp/box.obj"
expect 0 "convert the box to PLY" "$cli" convert "$tmp/box.obj" "$tmp/cube.ply"
box_obj "$tmp/open.obj" open
# The box and a fin triangle on its edge 0-1 to a 9th vertex, every vertex coloured 200.
{
    sed -n 's/^v .*/& 0.784314 0.784314 0.784314/p' "$tmp/box.obj"
    echo "v 0.5 -1 -1 0.784314 0.784314 0.784314"
    grep '^f ' "$tmp/box.obj"
    echo "f 1 2 9"
} >"$tmp/fin.obj"
expect 0 "convert the fin to OFF" "$cli" convert "$tmp/fin.obj" "$tmp/fin.off"

expect 0 "info on three meshes" "$cli" info "$tmp/cube.ply" "$tmp/open.obj" "$tmp/fin.off"
has_value cube.ply format "ply binary_little_endian"
has_value cube.ply vertices 8
has_value cube.ply triangles 12
has_value cube.ply colours no
has_value cube.ply "bounding box" "[0, 0, 0] .. [1, 2, 3]"
has_value cube.ply "boundary edges" 0
has_value cube.ply non-manifold "0 edges"
has_value cube.ply components 1
has_value cube.ply closed yes
has_value open.obj format obj
has_value open.obj triangles 10
has_value open.obj "boundary edges" 4
has_value open.obj closed no
has_value fin.off format off
has_value fin.off colours yes
has_value fin.off "boundary edges" 2
has_value fin.off non-manifold "1 edges"
has_value fin.off closed no
has_value fin.off "bounding box" "[0, -1, -1] .. [1, 2, 3]"

# A bad file among good ones: the others are still shown, exit code 2.
printf 'ply\nformat ascii 9.9\nend_header\n' >"$tmp/bad.ply"
expect 2 "info with a bad file first" "$cli" info "$tmp/bad.ply" "$tmp/cube.ply"
says err "midframe: error: " "the bad file's error"
says err "bad.ply: line 2: unsupported PLY version 9.9" "the bad file named with its line"
has_value cube.ply closed yes

# --- convert -----------------------------------------------------------------------
# A box with jittered coordinates (9 significant digits) and colours, as ASCII PLY.
{
    printf 'ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n'
    printf 'property uchar red\nproperty uchar green\nproperty uchar blue\n'
    printf 'element face 12\nproperty list uchar int vertex_indices\nend_header\n'
    printf '%s\n' "-1.00012207 -2.00001478 -3.00231147 12 200 31" "1.00043464 -2.00170994 -3.00087142 250 0 7" \
        "1.00009632 2.00034523 -3.0000205 3 4 5" "-1.00063396 2.00191307 -3.00061536 100 101 102" \
        "-1.00007737 -2.00039911 3.00010014 9 8 7" "1.00086784 -2.00004768 3.00170183 255 255 255" \
        "1.00021935 2.00150013 3.00043297 0 0 0" "-1.00034523 2.00004005 3.00120091 77 66 55"
    printf '3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 3 7 6\n3 3 6 2\n3 0 4 7\n3 0 7 3\n3 1 2 6\n3 1 6 5\n'
} >"$tmp/in.ply"
expect 0 "convert ply -> obj" "$cli" convert "$tmp/in.ply" "$tmp/out.obj"
expect 0 "info on the OBJ" "$cli" info "$tmp/out.obj"
has_value out.obj format obj
has_value out.obj colours yes
expect 0 "convert obj -> ply-be (into a .txt)" "$cli" convert --format ply-be "$tmp/out.obj" "$tmp/out.txt"
expect 0 "info on the .txt" "$cli" info "$tmp/out.txt"
has_value out.txt format "ply binary_big_endian"
# Exact: in.ply and the ply -> obj -> ply-be chain give the same ASCII PLY.
expect 0 "in.ply as ASCII PLY" "$cli" convert --format ply-ascii "$tmp/in.ply" "$tmp/direct.ply"
expect 0 "the chain's end as ASCII PLY" "$cli" convert --format ply-ascii "$tmp/out.txt" "$tmp/chain.ply"
cmp -s "$tmp/direct.ply" "$tmp/chain.ply" || fail "convert ply -> obj -> ply-be changed the mesh"
grep -q -- "-1.00012207 -2.00001478 -3.00231147 12 200 31" "$tmp/chain.ply" ||
    fail "a coordinate or colour lost its digits: $(sed -n '/end_header/{n;p}' "$tmp/chain.ply")"

# Refusals: the same file (also by another name), bad inputs, bad outputs.
expect 1 "convert onto its input" "$cli" convert -q "$tmp/in.ply" "$tmp/in.ply"
expect 1 "convert onto its input by another name" bash -c "cd '$tmp' && '$cli' convert -q in.ply ./in.ply"
expect 2 "convert a missing file" "$cli" convert -q "$tmp/none.ply" "$tmp/out.obj"
expect 3 "convert into a missing folder" "$cli" convert -q "$tmp/in.ply" "$tmp/no/dir/x.ply"
expect 1 "convert to an unknown extension" "$cli" convert -q "$tmp/in.ply" "$tmp/x.unknown"
expect 1 "convert --format stl" "$cli" convert --format stl "$tmp/in.ply" "$tmp/out.obj"
expect 1 "convert without an output" "$cli" convert "$tmp/in.ply"
expect 0 "convert --help" "$cli" convert --help

finish info_convert.sh
