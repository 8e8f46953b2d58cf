#!/usr/bin/env bash
# The rig against frame 0's body (issue 14, items 3 and 14), in `run` and
# `track` alike, with --labels and without: a rig whose 15 points sit at one
# place, a bone of no length, a joint far outside the body, and (with labels)
# left and right swapped are refused with exit 2, naming the rig file and the
# joints; a rig in millimetres over frames in metres (or the reverse) asks
# whether the units differ; labels of the wrong count name both files in
# `run` too. Every rig that `midframe synth` makes and the CesiumMan rig (with
# and without its labels) are still accepted.
# usage: rig_check.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
repo="$(cd "${2:-.}" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1
"$cli" synth -q --resolution 40 --frames 2 -o seq || { echo "FAIL: synth" >&2; exit 1; }

# scaled RIG FACTOR: every number of the rig's vectors times FACTOR.
scaled() {
    awk -v k="$2" 'BEGIN { RS = "\\[|\\]"; ORS = "" }
        NR % 2 == 0 { n = split($0, a, ","); s = ""; for (i = 1; i <= n; i++) s = s (i > 1 ? "," : "") sprintf("%.6f", a[i] * k); print "[" s "]"; next }
        { print }' "$1"
}
# point RIG NAME: the "x,y,z" of a joint or end.
point() { grep -o "\"$2\":\\[[^]]*\\]" "$1" | sed 's/.*\[//; s/\]//'; }

centre="$(point seq/rig.json torso_center)"
sed -E "s/\[[-0-9.e]+,[-0-9.e]+,[-0-9.e]+\]/[$centre]/g" seq/rig.json >one_point.json
sed 's/"left_/"LEFT_/g; s/"right_/"left_/g; s/"LEFT_/"right_/g' seq/rig.json >swapped.json
sed -E "s/\"left_elbow\":\[[^]]*\]/\"left_elbow\":[$(point seq/rig.json left_shoulder)]/" seq/rig.json >zero_bone.json
sed 's/"left_elbow":\[[^]]*\]/"left_elbow":[1.000000,1.079869,-0.008500]/' seq/rig.json >far.json
scaled seq/rig.json 1000 >mm.json
grep -qF '"neck":[0.000000,1419.500000' mm.json || fail "mm.json not made"
[ "$(grep -o "\[$centre\]" one_point.json | wc -l)" = 15 ] || fail "one_point.json not made"

# refused WHAT RIG TEXT... : run and track, with and without the labels,
# exit 2 with "FRAME with [LABELS and] RIG: rig: " and each TEXT.
refused() {
    local what="$1" rig="$2" labels
    shift 2
    for labels in "" "--labels seq/labels.txt"; do
        local with="seq/frame_0000.ply with $rig"
        [ -z "$labels" ] || with="seq/frame_0000.ply with seq/labels.txt and $rig"
        # shellcheck disable=SC2086
        expect 2 "run: $what ${labels:+(labels)}" "$cli" run -q --resolution 40 --rig "$rig" $labels seq -o "out_$rig"
        says err "midframe: error: $with: rig: " "run: $what names the rig"
        for text in "$@"; do says err "$text" "run: $what ${labels:+(labels)}"; done
        [ ! -e "out_$rig" ] || [ -z "$(ls "out_$rig")" ] || fail "run: $what: output written"
        # shellcheck disable=SC2086
        expect 2 "track: $what ${labels:+(labels)}" "$cli" track -q --resolution 40 --rig "$rig" $labels seq -o m.json
        says err "midframe: error: $with: rig: " "track: $what names the rig"
        for text in "$@"; do says err "$text" "track: $what ${labels:+(labels)}"; done
    done
}

refused "every rig point at one place" one_point.json "joints torso_center and neck are at the same place"
refused "a bone of no length" zero_bone.json "joints left_shoulder and left_elbow are at the same place"
refused "a joint far outside the body" far.json "joint left_elbow at (1, 1.07987, -0.0085) lies" \
    "voxels outside the body"
refused "a rig in millimetres" mm.json "lies outside the grid" \
    "are the rig and the frames in different units (mm vs m)?"

# Frames in millimetres with the rig in metres: the same question.
mkdir mm_frames
for f in seq/frame_000?.ply; do
    "$cli" convert -q -f ply-ascii "$f" ascii.ply || fail "convert $f"
    awk 'header { print; if ($0 == "end_header") header = 0; else if ($1 == "element" && $2 == "vertex") count = $3; next }
         done < count { $1 *= 1000; $2 *= 1000; $3 *= 1000; done++ }
         { print }' header=1 done=0 ascii.ply >"mm_frames/$(basename "$f")"
done
for command in run track; do
    out=m.json
    [ "$command" = track ] || out=out_mm_frames
    expect 2 "$command: frames in millimetres" "$cli" "$command" -q --resolution 40 --rig seq/rig.json mm_frames -o "$out"
    says err "midframe: error: mm_frames/frame_0000.ply with seq/rig.json: rig: " "$command: frames in millimetres"
    says err "are the rig and the frames in different units (mm vs m)?" "$command: frames in millimetres"
done

# Left and right swapped: only the labels can tell; named both ways.
for command in run track; do
    out=m.json
    [ "$command" = track ] || out=out_swapped
    expect 2 "$command: left and right swapped" "$cli" "$command" -q --resolution 40 --rig swapped.json \
        --labels seq/labels.txt seq -o "$out"
    says err "midframe: error: seq/frame_0000.ply with seq/labels.txt and swapped.json: rig: the labels' left_upper_arm lies at the rig's right_upper_arm (joint right_shoulder), not at its own joint left_shoulder" \
        "$command: left and right swapped"
    says err "are left and right swapped in the rig or in the labels?" "$command: left and right swapped"
done
expect 0 "a mirrored rig without labels is a rig" "$cli" track -q --resolution 40 --rig swapped.json seq -o m.json

# Labels of the wrong count: run names both files, as track does.
head -n 100 seq/labels.txt >short.txt
expect 2 "run: labels of the wrong count" "$cli" run -q --resolution 40 --rig seq/rig.json --labels short.txt seq -o out_short
says err "midframe: error: seq/frame_0000.ply with short.txt and seq/rig.json: labels: 100 labels for the" \
    "run: labels of the wrong count"

# Real rigs pass: every synth motion and build, with and without labels.
for motion in arms walk turn dance; do
    for build in slim average broad; do
        "$cli" synth -q --motion "$motion" --build "$build" --frames 1 --resolution 60 -o "s_$motion$build" ||
            fail "synth $motion $build"
        for resolution in 24 64; do
            expect 0 "synth $motion $build at $resolution (labels)" "$cli" track -q --resolution "$resolution" \
                --rig "s_$motion$build/rig.json" --labels "s_$motion$build/labels.txt" "s_$motion$build" -o m.json
            expect 0 "synth $motion $build at $resolution (rig)" "$cli" track -q --resolution "$resolution" \
                --rig "s_$motion$build/rig.json" "s_$motion$build" -o m.json
        done
    done
done
if shared_cesiumman "$repo" "the CesiumMan rig"; then
    for resolution in 24 64 128; do
        expect 0 "CesiumMan at $resolution (labels)" "$cli" track -q --resolution "$resolution" --rig "$data/rig.json" \
            --labels "$data/labels.txt" "$data/frames/frame_000.ply" -o m.json
        expect 0 "CesiumMan at $resolution (rig)" "$cli" track -q --resolution "$resolution" --rig "$data/rig.json" \
            "$data/frames/frame_000.ply" -o m.json
    done
fi

finish rig_check.sh
