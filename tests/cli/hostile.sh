#!/usr/bin/env bash
# Hostile and awkward inputs through the command line (info, convert,
# voxelize, synth), each with its exact exit code and message, and outputs
# byte-identical with 1 and 2 OpenMP threads. The library-level cases are in
# tests/test_hostile.c.
# usage: hostile.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

# box FILE X0 Y0 Z0 X1 Y1 Z1: a closed box as OFF.
box() {
    awk -v x0="$2" -v y0="$3" -v z0="$4" -v x1="$5" -v y1="$6" -v z1="$7" 'BEGIN {
        print "OFF"; print "8 6 0"
        for (v = 0; v < 8; v++) {
            x = (v % 2 == 1) != (int(v / 2) % 2 == 1) ? x1 : x0
            y = int(v / 2) % 2 == 1 ? y1 : y0
            z = int(v / 4) == 1 ? z1 : z0
            print x, y, z
        }
        print "4 0 3 2 1"; print "4 4 5 6 7"; print "4 0 1 5 4"
        print "4 2 3 7 6"; print "4 0 4 7 3"; print "4 1 2 6 5"
    }' >"$1"
}

# A walking "person" of boxes in metres; frame c in millimetres.
mkdir "$tmp/seq"
box "$tmp/seq/a.off" -0.4 0 -0.2 0.4 1.8 0.2
box "$tmp/seq/b.off" -0.4 0 0.1 0.4 1.8 0.5
box "$tmp/mm.off" -400 0 400 400 1800 800

# --- frames that differ wildly in scale or position
expect 2 "a frame in millimetres" "$cli" voxelize -q "$tmp/seq/a.off" "$tmp/seq/b.off" "$tmp/mm.off" -o "$tmp/v1"
says err "midframe: error: $tmp/mm.off: its bounding box (diagonal 2009.98) is 1000 times the size of the median frame's (2.00998)" "mm frame message"
says err "are the frames in different units?" "mm frame hint"
[ -e "$tmp/v1" ] && fail "a refused sequence creates no output folder"
box "$tmp/far.off" 99.6 0 -0.2 100.4 1.8 0.2
# A frame 100 m away is not refused (a stage may be that large) but named;
# its window is its own, so the voxels stay those of the body.
expect 0 "a frame 100 m away" "$cli" voxelize "$tmp/seq/a.off" "$tmp/far.off" "$tmp/seq/b.off" -o "$tmp/v1"
says err "midframe: warning: $tmp/far.off (frame 1): its box lies 49.8 body sizes from its neighbours'" "far frame warning"
says out "grid: voxels of 0.0160714, frame 0's window 66 x 128 x 41" "far frame: body-sized voxels and window"
rm -r "$tmp/v1"
expect 0 "the metre frames alone" "$cli" voxelize -q -s 0.05 "$tmp/seq/a.off" "$tmp/seq/b.off" -o "$tmp/v1"
[ -s "$tmp/v1/a_voxels.ply" ] && [ -s "$tmp/v1/b_voxels.ply" ] || fail "the point clouds are written"

# --- more memory than --max-memory: refused before allocating, saying how much
expect 2 "voxel size over --max-memory" "$cli" voxelize -q -s 0.002 --max-memory 64 "$tmp/seq/a.off" -o "$tmp/v2"
says err "midframe: error: $tmp/seq/a.off: grid: 417 x 916 x 217 voxels would need up to 1029.1 MiB per frame, above the limit of 64.0 MiB" "memory message"
[ -e "$tmp/v2" ] && fail "a refused grid creates no output folder"
expect 2 "resolution over --max-memory" "$cli" voxelize -q -r 2000 --max-memory 100 "$tmp/seq/a.off" -o "$tmp/v2"
says err "would need up to" "resolution memory message"
says err "above the limit of 100.0 MiB" "resolution memory limit"
# Beyond any machine, with the default limit: refused at once.
expect 2 "an absurd voxel size" "$cli" voxelize -q -s 1e-7 "$tmp/seq/a.off" -o "$tmp/v2"
says err "is above the limit of 65536" "axis limit message"

# --- degenerate meshes
printf 'ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n' >"$tmp/empty.ply"
expect 0 "info on an empty mesh" "$cli" info "$tmp/empty.ply"
says out "bounding box    (empty)" "empty mesh bounds"
expect 2 "voxelize an empty mesh" "$cli" voxelize -q "$tmp/empty.ply" -o "$tmp/v3"
says err "midframe: error: $tmp/empty.ply: no vertices to fit the grid around (an empty frame)" "empty mesh message"
expect 2 "an empty frame among others" "$cli" voxelize -q "$tmp/seq/a.off" "$tmp/empty.ply" -o "$tmp/v3"
says err "$tmp/empty.ply: no vertices" "empty frame in a sequence"
: >"$tmp/zero.ply"
expect 2 "a file of zero bytes" "$cli" info "$tmp/zero.ply"
says err "$tmp/zero.ply: empty file" "zero-byte message"

printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >"$tmp/triangle.off"
expect 0 "voxelize a single triangle" "$cli" voxelize -r 24 "$tmp/triangle.off" -o "$tmp/v4"
[ -s "$tmp/v4/triangle_voxels.ply" ] || fail "single triangle point cloud"
# an open sheet encloses nothing: inside volume 0 (column 4 of the frame line)
[ "$(awk '$1 == "triangle.off" {print $4}' "$tmp/out")" = "0" ] || fail "single triangle inside volume is 0"

printf 'v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\n' >"$tmp/point.obj"
expect 2 "all vertices identical" "$cli" voxelize -q "$tmp/point.obj" -o "$tmp/v5"
says err "grid: the bounding box is a single point; give a voxel size" "single point message"
expect 0 "all vertices identical, with a voxel size" "$cli" voxelize -q -s 0.1 "$tmp/point.obj" -o "$tmp/v5"

printf 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n' >"$tmp/nan.obj"
expect 2 "NaN in one vertex" "$cli" voxelize -q "$tmp/nan.obj" -o "$tmp/v6"
says err "midframe: error: $tmp/nan.obj: line 2: vertex 1 has a non-finite y coordinate" "NaN message"
expect 2 "NaN in one vertex (convert)" "$cli" convert "$tmp/nan.obj" "$tmp/nan.ply"
[ -e "$tmp/nan.ply" ] && fail "nothing is written from a NaN mesh"

printf 'ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 2147483648\nproperty list uchar int vertex_indices\nend_header\n\003\0\0\0\0' >"$tmp/huge.ply"
expect 2 "2^31 faces declared in a tiny file" "$cli" info "$tmp/huge.ply"
says err "$tmp/huge.ply: line 7: element face declares 2147483648 records but only 5 bytes are left, enough for at most 0" "2^31 faces message"

# --- inputs given twice, output folder = input folder
expect 2 "an input given twice" "$cli" voxelize -q "$tmp/seq/a.off" "$tmp/seq/a.off" -o "$tmp/v7"
says err "midframe: error: $tmp/seq/a.off: input given twice (also as $tmp/seq/a.off)" "twice message"
(cd "$tmp" && expect 2 "an input given twice under two names" "$cli" voxelize -q seq/a.off ./seq/../seq/a.off -o v7)
says err "input given twice" "twice under two names"
expect 1 "output folder = input folder" "$cli" voxelize -q "$tmp/seq" -o "$tmp/seq"
says err "midframe: error: the output folder $tmp/seq holds the input $tmp/seq/a.off; choose another folder" "same folder message"
expect 1 "output folder = a file's folder" "$cli" voxelize -q "$tmp/seq/b.off" -o "$tmp/seq/."
says err "holds the input $tmp/seq/b.off" "same folder by another name"
[ "$(ls "$tmp/seq")" = "$(printf 'a.off\nb.off')" ] || fail "the input folder is left as it was"

# --- a frame that cannot be read in the middle: named, nothing written
box "$tmp/seq2-c.off" -0.4 0 0.3 0.4 1.8 0.7
printf 'OFF\n8 6 0\n0 0 0\n' >"$tmp/seq2-b.off"
expect 2 "an unreadable frame in the middle" "$cli" voxelize -q "$tmp/seq/a.off" "$tmp/seq2-b.off" "$tmp/seq2-c.off" -o "$tmp/v8"
says err "midframe: error: $tmp/seq2-b.off: line 2: 8 vertices and 6 faces declared" "unreadable frame named"
[ -e "$tmp/v8" ] && fail "an unreadable frame stops voxelize before it writes anything"

# --- determinism: byte-identical outputs with 1 and 2 threads
OMP_NUM_THREADS=1 expect 0 "synth, 1 thread" "$cli" synth -q --motion dance --frames 3 --resolution 40 --threads 1 -o "$tmp/s1"
OMP_NUM_THREADS=2 expect 0 "synth, 2 threads" "$cli" synth -q --motion dance --frames 3 --resolution 40 --threads 2 -o "$tmp/s2"
diff -r "$tmp/s1" "$tmp/s2" >/dev/null || fail "synth output depends on the thread count"
for metric in l1 euclidean; do
    OMP_NUM_THREADS=1 expect 0 "voxelize $metric, 1 thread" "$cli" voxelize -q -r 56 -d "$metric" "$tmp/s1" -o "$tmp/w1-$metric"
    OMP_NUM_THREADS=2 expect 0 "voxelize $metric, 2 threads" "$cli" voxelize -q -r 56 -d "$metric" "$tmp/s1" -o "$tmp/w2-$metric"
    diff -r "$tmp/w1-$metric" "$tmp/w2-$metric" >/dev/null || fail "voxelize $metric output depends on the thread count"
    [ "$(ls "$tmp/w1-$metric" | wc -l)" -eq 3 ] || fail "voxelize $metric wrote one cloud per frame"
done

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "hostile: all checks passed"
