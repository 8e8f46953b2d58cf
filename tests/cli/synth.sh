#!/usr/bin/env bash
# midframe synth end to end: the files it writes, that `info` finds every
# frame closed, determinism across thread counts, and its usage/output errors.
# usage: synth.sh /path/to/midframe /path/to/repo
set -u
cli="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

expect 0 "help" "$cli" synth --help
grep -q -- "--resolution N" "$tmp/out" || fail "help lists --resolution"
grep -q "default: 160" "$tmp/out" || fail "help gives the resolution default"

expect 0 "arms" "$cli" synth --motion arms --frames 4 --resolution 48 --threads 1 -o "$tmp/a"
for f in frame_0000.ply frame_0003.ply rig.json labels.txt joints.json; do
    [ -s "$tmp/a/$f" ] || fail "arms: $f missing"
done
[ -e "$tmp/a/frame_0004.ply" ] && fail "arms: one frame too many"
head -c 64 "$tmp/a/frame_0001.ply" | grep -q "binary_little_endian" || fail "frames are binary little-endian PLY"
grep -q '"format":"midframe-joints/1","fps":30' "$tmp/a/joints.json" || fail "joints.json header"
grep -q '"format":"midframe-rig/1"' "$tmp/a/rig.json" || fail "rig.json header"
[ "$(grep -c '"rotations"' <(tr '}' '\n' <"$tmp/a/joints.json"))" -eq 4 ] || fail "joints.json has 4 frames"

expect 0 "info on the frames" "$cli" info "$tmp/a"/frame_000*.ply
[ "$(grep -c 'closed          yes' "$tmp/out")" -eq 4 ] || fail "every frame is closed"
grep -q 'misoriented     0 edges' "$tmp/out" || fail "no misoriented edges"
vertices=$(grep -m1 '  vertices' "$tmp/out" | awk '{print $2}')
[ "$(wc -l <"$tmp/a/labels.txt")" -eq "$vertices" ] || fail "labels.txt has one line per vertex of frame 0"

expect 0 "same options, two threads" "$cli" synth -q --motion arms --frames 4 --resolution 48 --threads 2 -o "$tmp/b"
[ -s "$tmp/err" ] && fail "-q prints nothing"
diff -r "$tmp/a" "$tmp/b" >/dev/null || fail "output depends on the thread count"
expect 0 "another seed" "$cli" synth -q --motion arms --frames 4 --resolution 48 --seed 9 -o "$tmp/c"
cmp -s "$tmp/a/frame_0002.ply" "$tmp/c/frame_0002.ply" && fail "the seed changes the frames"

# A shorter sequence into the same folder replaces the earlier one: no frame of it stays.
expect 0 "shorter sequence into the same folder" "$cli" synth --frames 2 --resolution 32 -o "$tmp/a"
grep -q "the earlier sequence there is replaced" "$tmp/err" || fail "no word that the earlier sequence is replaced"
[ "$(cd "$tmp/a" && echo frame_*.ply)" = "frame_0000.ply frame_0001.ply" ] ||
    fail "a shorter sequence left the earlier one's frames: $(cd "$tmp/a" && echo frame_*.ply)"
[ "$(jq '.frames | length' "$tmp/a/joints.json")" -eq 2 ] || fail "joints.json is not the new sequence's"

# A start pose and an outfit: frame 0 in the pose (a T-pose: the wrists level with the
# shoulders in rig.json), the dress part of one closed surface, the truth the body's.
expect 0 "t-pose in a dress" "$cli" synth --pose t-pose --outfit dress --frames 3 --resolution 48 -o "$tmp/t"
for f in frame_0000.ply frame_0002.ply rig.json labels.txt joints.json; do
    [ -s "$tmp/t/$f" ] || fail "t-pose: $f missing"
done
[ -s "$tmp/out" ] && fail "t-pose: something on stdout without -v"
level=$(jq '(.joints.left_shoulder[1] - .ends.left_hand[1]) | fabs < 0.01' "$tmp/t/rig.json" 2>/dev/null)
[ "$level" = "true" ] || fail "t-pose: the left wrist is not level with the shoulder in rig.json: $(cat "$tmp/t/rig.json")"
cmp -s "$tmp/t/rig.json" "$tmp/a/rig.json" && fail "t-pose: the same rig as the default pose"
expect 0 "info on the dressed frames" "$cli" info "$tmp/t"/frame_000*.ply
[ "$(grep -c 'closed          yes' "$tmp/out")" -eq 3 ] || fail "every dressed frame is closed"
[ "$(grep -c 'components      1$' "$tmp/out")" -eq 3 ] || fail "every dressed frame is one component"
expect 0 "t-pose bare" "$cli" synth -q --pose t-pose --frames 3 --resolution 48 -o "$tmp/tb"
cmp -s "$tmp/t/joints.json" "$tmp/tb/joints.json" || fail "the dress changes the true joints"
cmp -s "$tmp/t/frame_0001.ply" "$tmp/tb/frame_0001.ply" && fail "the dress does not change the surface"
expect 0 "help lists the poses and outfits" "$cli" synth --help
grep -q -- "--pose NAME .*default: stand" "$tmp/out" || fail "help gives --pose and its default"
grep -q -- "--outfit NAME .*default: none" "$tmp/out" || fail "help gives --outfit and its default"
grep -q "crouch" "$tmp/out" || fail "help lists the pose names"
expect 1 "unknown pose" "$cli" synth --pose sitting -o "$tmp/x"
grep -q "midframe: error: unknown pose 'sitting' (stand, a-pose, t-pose, thighs, hips, crossed, together, step, crouch)" \
    "$tmp/err" || fail "unknown pose message: $(cat "$tmp/err")"
expect 1 "unknown outfit" "$cli" synth --outfit kilt -o "$tmp/x"
grep -q "midframe: error: unknown outfit 'kilt' (none, dress, coat)" "$tmp/err" || fail "unknown outfit message"
[ -e "$tmp/x" ] && fail "a usage error created the output folder"

expect 1 "unknown motion" "$cli" synth --motion jump -o "$tmp/x"
grep -q "midframe: error: unknown motion 'jump'" "$tmp/err" || fail "unknown motion message"
expect 1 "bad build" "$cli" synth --build fat -o "$tmp/x"
expect 1 "no output" "$cli" synth --frames 3
expect 1 "bad frames" "$cli" synth --frames 0 -o "$tmp/x"
expect 1 "bad resolution" "$cli" synth --resolution 4 -o "$tmp/x"
expect 1 "bad amplitude" "$cli" synth --amplitude 0 -o "$tmp/x"
expect 1 "bad seed" "$cli" synth --seed -3 -o "$tmp/x"
expect 1 "missing value" "$cli" synth -o
expect 1 "unknown option" "$cli" synth --colour -o "$tmp/x"
touch "$tmp/file"
expect 3 "output is a file" "$cli" synth --frames 2 --resolution 32 -o "$tmp/file"
grep -q "midframe: error: .*file.*not a directory" "$tmp/err" || fail "output-is-a-file message"
expect 3 "output parent missing" "$cli" synth --frames 2 --resolution 32 -o "$tmp/none/deeper"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "synth: all checks passed"
