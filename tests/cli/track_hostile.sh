#!/usr/bin/env bash
# Hostile and awkward inputs to `midframe track`, each with its exact exit
# code and message: one frame in millimetres among metres, a rig joint off
# the body, labels of the wrong count, a rig missing a joint; and the motion
# byte-identical (but for the timings) with 1 and 2 threads. A segment lost
# while tracking is tested in tests/test_track.c.
# usage: track_hostile.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1
"$cli" synth -q --resolution 40 --frames 3 -o seq || { echo "FAIL: synth" >&2; exit 1; }
track() {
    "$cli" track --resolution 40 "$@"
}

# One frame in millimetres among frames in metres: refused by name.
mkdir mm
cp seq/frame_0000.ply seq/frame_0002.ply mm/
"$cli" convert -q -f ply-ascii seq/frame_0001.ply ascii.ply || fail "convert to ASCII PLY"
awk 'header { print; if ($0 == "end_header") header = 0; else if ($1 == "element" && $2 == "vertex") count = $3; next }
     done < count { $1 *= 1000; $2 *= 1000; $3 *= 1000; done++ }
     { print }' header=1 done=0 ascii.ply >mm/frame_0001.ply
expect 2 "a frame in millimetres" track --rig seq/rig.json mm -o mm.json
says err "midframe: error: mm/frame_0001.ply: its bounding box (diagonal" "a frame in millimetres"
says err "are the frames in different units?" "a frame in millimetres"
[ -e mm.json ] && fail "a frame in millimetres: mm.json written"

# A joint a little off frame 0's body (within 15% of the body's size, the
# rig check's limit; a joint farther off is refused, tests/cli/rig_check.sh):
# a warning naming it.
sed 's/"left_elbow":\[[^]]*\]/"left_elbow":[0.550000,1.079869,-0.008500]/' seq/rig.json >off_body.json
grep -qF '"left_elbow":[0.550000' off_body.json || fail "off_body.json not made"
# (--recover off --passes 1: the wide search of lost limbs, or a third sweep,
# would otherwise swing the forearm back onto the body about its far-off joint.)
expect 0 "a joint off the body" track --recover off --passes 1 --rig off_body.json --labels seq/labels.txt seq -o off_body_motion.json
says err "midframe: warning: off_body.json: joint left_elbow at (0.55, 1.07987, -0.0085) lies" "a joint off the body"
says err "voxels outside the body of seq/frame_0000.ply" "a joint off the body"
# ...and the forearm, turned about it, leaves the body: lost, held, warned.
says err "midframe: warning: seq/frame_0001.ply: frame 1: segment left_forearm lost all its voxels (none lies on the frame's body); held at its last motion" \
    "a segment lost while tracking"
grep -qF '"left_forearm":null' off_body_motion.json || fail "a segment lost while tracking: its cost is not null"
grep -qF "joint left_" err && grep -F "joint " err | grep -vqF "left_elbow" &&
    fail "a joint off the body: another joint is reported"

# A joint outside the grid: an error naming it.
sed 's/"left_knee":\[[^]]*\]/"left_knee":[40.0,0.476571,0.0]/' seq/rig.json >off_grid.json
expect 2 "a joint outside the grid" track --rig off_grid.json seq -o off_grid_motion.json
says err "midframe: error: seq/frame_0000.ply with off_grid.json: rig: joint left_knee at (40, 0.476571, 0) lies outside the grid" \
    "a joint outside the grid"

# Labels of the wrong count for frame 0's mesh: both counts and the file.
vertices=$(wc -l <seq/labels.txt)
head -n $((vertices - 1)) seq/labels.txt >short_labels.txt
expect 2 "labels of the wrong count" track --rig seq/rig.json --labels short_labels.txt seq -o short.json
says err "midframe: error: seq/frame_0000.ply with short_labels.txt and seq/rig.json: labels: $((vertices - 1)) labels for the $vertices vertices of frame 0" \
    "labels of the wrong count"

# A rig missing a joint: the reader names it.
sed 's/"left_knee":\[[^]]*\],//' seq/rig.json >no_knee.json
grep -qF left_knee no_knee.json && fail "no_knee.json still has left_knee"
expect 2 "a rig missing a joint" track --rig no_knee.json seq -o no_knee_motion.json
says err "left_knee" "a rig missing a joint"
says err "no_knee.json" "a rig missing a joint"

# Determinism: the same motion with 1 and 2 threads, but for the timings.
expect 0 "1 thread" track --rig seq/rig.json --labels seq/labels.txt --threads 1 seq -o one.json
expect 0 "2 threads" track --rig seq/rig.json --labels seq/labels.txt --threads 2 seq -o two.json
sed 's/"ms":[0-9.]*/"ms":_/g' one.json >one_untimed.json
sed 's/"ms":[0-9.]*/"ms":_/g' two.json >two_untimed.json
grep -qF '"ms":_' one_untimed.json || fail "determinism: no timings found to mask"
cmp -s one_untimed.json two_untimed.json || fail "determinism: 1 and 2 threads give different motions"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "track_hostile: all passed"
