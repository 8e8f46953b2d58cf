#!/usr/bin/env bash
# Inputs and resource limits (issue 14, items 5, 6, 9-13, 16): duplicates in a
# folder, one or two inputs said on stderr, the output count and disk space
# refused before writing, the full search's candidates refused at parse
# time, JSON files capped in size, a leading UTF-8 BOM accepted in every text
# format and unprintable label bytes shown escaped, the default thread
# count sized from the free cores.
# usage: inputs_limits.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
busy_pids=()
cleanup() {
    for pid in "${busy_pids[@]}"; do kill "$pid" 2>/dev/null; done
    rm -rf "$tmp"
}
trap cleanup EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

"$cli" synth -q -n 4 --resolution 48 -o "$tmp/s" || fail "synth"
s="$tmp/s"

# ------------------------------------------------ 5: duplicates in a folder
mkdir "$tmp/linked" "$tmp/stems"
cp "$s"/frame_000[012].ply "$tmp/linked/"
ln -s frame_0001.ply "$tmp/linked/frame_0003.ply"
expect 2 "a folder with a link to one of its frames" "$cli" track -q --rig "$s/rig.json" "$tmp/linked" -o "$tmp/m.json"
says err "frame_0003.ply: the same file as $tmp/linked/frame_0001.ply" "the link and its target are named"
cp "$s"/frame_000[01].ply "$tmp/stems/"
"$cli" convert "$s/frame_0001.ply" "$tmp/stems/frame_0001.obj" || fail "convert"
expect 2 "a folder with one frame in two formats" "$cli" run -q --rig "$s/rig.json" "$tmp/stems" -o "$tmp/o5"
says err "$tmp/stems/frame_0001.obj and $tmp/stems/frame_0001.ply: the same frame in two formats" "both named"
[ ! -e "$tmp/o5" ] || fail "the refused run wrote $tmp/o5"
expect 2 "explicit files: one given twice" "$cli" voxelize -q "$s/frame_0000.ply" "$tmp/linked/../linked/frame_0000.ply" \
    "$s/frame_0000.ply" -o "$tmp/v5"
says err "input given twice" "explicit duplicates still refused"

# ------------------------------------------------ 6: one or two inputs
expect 0 "run with one input" "$cli" run --rig "$s/rig.json" "$s/frame_0000.ply" -o "$tmp/o6a"
says err "1 input frame: nothing to interpolate" "run says one input is copied"
expect 0 "run with two inputs, two --factor (the last counts)" "$cli" run --rig "$s/rig.json" --factor 5 --factor 3 \
    "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/o6b"
says err "2 input frames: one pair, 2 mid-frames; the smooth timing needs the inputs around a pair" "run says two"
[ "$(ls "$tmp/o6b" | grep -c '^frame_')" = 4 ] || fail "--factor 5 --factor 3 is --factor 3 (4 frames)"
expect 0 "run -q with one input" "$cli" run -q --rig "$s/rig.json" "$s/frame_0000.ply" -o "$tmp/o6c"
[ ! -s "$tmp/err" ] || fail "run -q printed: $(cat "$tmp/err")"
expect 0 "track with one frame" "$cli" track --rig "$s/rig.json" "$s/frame_0000.ply" -o "$tmp/m6a.json"
says err "1 frame: only the reference pose" "track says one frame"
expect 0 "track with two frames" "$cli" track --rig "$s/rig.json" "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/m6b.json"
says err "2 frames: one motion tracked" "track says two frames"

# ------------------------------------------------ 9: output count and disk space
expect 1 "--fps-in 0.001 --fps-out 1000" timeout 60 "$cli" run -q --rig "$s/rig.json" --fps-in 0.001 --fps-out 1000 \
    "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/o9"
says err "plan 1000001 output frames, above --max-output-frames 1000000" "the count and the limit"
[ ! -e "$tmp/o9" ] || fail "the refused run created $tmp/o9"
expect 1 "--max-output-frames 3 with 2 inputs at factor 3" "$cli" run -q --rig "$s/rig.json" --max-output-frames 3 \
    "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/o9b"
says err "plan 4 output frames, above --max-output-frames 3" "a lower cap"
expect 0 "--max-output-frames 4 is enough" "$cli" run -q --rig "$s/rig.json" --max-output-frames 4 \
    "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/o9c"
# A file system too small for the plan: a 1 MiB tmpfs in a private mount namespace.
frame_kib=$(( $(stat -c %s "$s/frame_0000.ply") / 1024 ))
mkdir "$tmp/small"
cp "$s/rig.json" "$s/frame_0000.ply" "$s/frame_0001.ply" "$tmp/"
unshare -m sh -c "mount -t tmpfs -o size=1m tmpfs '$tmp/small' 2>/dev/null || exit 99; exec '$cli' run -q \
    --rig '$tmp/rig.json' --factor 40 '$tmp/frame_0000.ply' '$tmp/frame_0001.ply' -o '$tmp/small/out'" \
    >"$tmp/out" 2>"$tmp/err"
code=$?
if [ "$code" = 99 ] || [ "$code" = 1 ] && ! grep -q midframe "$tmp/err"; then
    echo "skipped: the disk-space check (no private mount namespace for a small tmpfs)"
    skipped=1
else
    [ "$code" = 3 ] || fail "a plan of 41 frames of ${frame_kib} KiB on 1 MiB: exit $code, expected 3"
    says err "41 output frames of about" "the disk check gives the count"
    says err "MiB free" "the disk check gives the free space"
fi

# --max-memory bounds a frame's volumes and the tracker's arrays together, in
# run and track: two copies of one frame (one window), a limit just above the
# volumes' own figure is refused by the tracker's check, with both figures.
mkdir "$tmp/same"
cp "$s/frame_0000.ply" "$tmp/same/a.ply" && cp "$s/frame_0000.ply" "$tmp/same/b.ply"
expect 2 "track --max-memory 0.001" "$cli" track -q --rig "$s/rig.json" --max-memory 0.001 "$tmp/same" -o "$tmp/mm.json"
volumes_mib=$(sed -n 's/.*would need up to \([0-9.]*\) MiB per frame.*/\1/p' "$tmp/err")
[ -n "$volumes_mib" ] || fail "no volume figure in: $(cat "$tmp/err")"
limit=$(awk -v v="${volumes_mib:-1}" 'BEGIN { print v * 1.05 }')
for command in track run; do
    out="$tmp/mm-$command"
    [ "$command" = track ] && out="$tmp/mm.json"
    expect 2 "$command --max-memory just above the volumes" "$cli" "$command" -q --rig "$s/rig.json" \
        --max-memory "$limit" "$tmp/same" -o "$out"
    says err "and the tracker's arrays for" "$command: the tracker's working memory is counted"
    [ -e "$tmp/mm-run/frame_000000.ply" ] && fail "run refused for memory wrote a frame"
    force=()
    [ "$command" = run ] && force=(--force)
    expect 0 "$command --max-memory with room for both" "$cli" "$command" -q "${force[@]}" --rig "$s/rig.json" \
        --max-memory "$(awk -v v="${volumes_mib:-1}" 'BEGIN { print v * 4 }')" "$tmp/same" -o "$out"
done

# ------------------------------------------------ 10: the full search's candidates
expect 1 "--search full --range 180 --step 0.5" "$cli" run -q --rig "$s/rig.json" --search full --range 180 --step 0.5 \
    "$s/frame_0000.ply" "$s/frame_0001.ply" -o "$tmp/o10"
says err "lists 374805361 candidates" "the count"
says err "above --max-candidates 2000000" "the limit and its option"
expect 1 "track too" "$cli" track -q --rig "$s/rig.json" --search full --range 100 --step 1 "$s/frame_0000.ply" -o "$tmp/m10.json"
says err "lists 8120601 candidates" "track gives the count"
expect 0 "--max-candidates raises the limit" "$cli" track -q --rig "$s/rig.json" --search full --range 40 --step 2 \
    --max-candidates 68921 "$s/frame_0000.ply" -o "$tmp/m10b.json"

# ------------------------------------------------ 11: JSON size caps
{ head -c -2 "$s/rig.json"; head -c 1200000 /dev/zero | tr '\0' ' '; echo '}'; } >"$tmp/big-rig.json"
expect 2 "a 1.2 MB rig" "$cli" track -q --rig "$tmp/big-rig.json" "$s/frame_0000.ply" -o "$tmp/m11.json"
says err "big-rig.json: 1.1 MiB, above the limit of 1.0 MiB for a rig file" "the rig's size and limit"
truncate -s 520M "$tmp/big-joints.json"
expect 2 "a 520 MB joints file" "$cli" track -q --rig "$s/rig.json" --truth "$tmp/big-joints.json" "$s/frame_0000.ply"
says err "big-joints.json: 520.0 MiB, above the limit of 512.0 MiB for a motion or joints file" "the motion cap"
rm -f "$tmp/big-joints.json"

# ------------------------------------------------ 13: BOMs and unprintable bytes
bom() { printf '\xEF\xBB\xBF'; cat "$1"; }
bom "$s/labels.txt" >"$tmp/bom-labels.txt"
bom "$s/rig.json" >"$tmp/bom-rig.json"
expect 0 "labels and rig with a BOM" "$cli" track -q --rig "$tmp/bom-rig.json" --labels "$tmp/bom-labels.txt" \
    "$s/frame_0000.ply" -o "$tmp/m13.json"
bom "$s/joints.json" >"$tmp/bom-joints.json"
expect 0 "joints with a BOM" "$cli" track -q --rig "$s/rig.json" --truth "$tmp/bom-joints.json" "$s/frame_0000.ply"
box_obj "$tmp/box.obj"
"$cli" convert "$tmp/box.obj" "$tmp/box.off" && "$cli" convert -f ply-ascii "$tmp/box.obj" "$tmp/box.ply" || fail "convert"
for format in obj off ply; do
    bom "$tmp/box.$format" >"$tmp/bom-box.$format"
    expect 0 "info on a $format with a BOM" "$cli" info "$tmp/bom-box.$format"
    has_value "bom-box.$format" vertices 8
done
{ sed -n 1,2p "$s/labels.txt"; printf '\x01\xfe\n'; sed -n '4,$p' "$s/labels.txt"; } >"$tmp/junk-labels.txt"
expect 2 "binary junk in the labels" "$cli" track -q --rig "$s/rig.json" --labels "$tmp/junk-labels.txt" \
    "$s/frame_0000.ply" -o "$tmp/m13b.json"
says err 'junk-labels.txt: line 3 (byte 4): expected one segment index 0..9, got "\x01\xFE"' "escaped, with the place"

# ------------------------------------------------ 12: the default team, under load
cores=$(nproc)
for _ in $(seq "$cores"); do
    (while :; do :; done) &
    busy_pids+=($!)
done
sleep 0.5
env -u OMP_NUM_THREADS "$cli" voxelize -v "$tmp/box.obj" -o "$tmp/v12" >"$tmp/out" 2>"$tmp/err"
says err "default OpenMP team: 1 thread (" "every core busy: one thread"
for pid in "${busy_pids[@]}"; do kill "$pid" 2>/dev/null; done
busy_pids=()

finish inputs_limits
