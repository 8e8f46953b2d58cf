#!/usr/bin/env bash
# The automatic rig on the command line (issue 15): `midframe rig` on a
# `midframe synth` frame writes a midframe-rig/1 file with the 10 joints and
# 5 ends, --labels-out one segment 0..9 per vertex, one summary line on
# stderr (-q: none, -v: every point), and the usage (1), input (2) and output
# (3) exit codes; a shape that is no person (a cube, two spheres) exits 2
# saying what was found and pointing to --rig, its preview still written.
# `run` without --rig rigs input 0 the same way, says so in one line, writes
# OUT/rig.json (what `midframe rig` gives) and OUT/rig.png, and equals a run
# given OUT/rig.json byte for byte; `run --rig FILE` copies FILE to
# OUT/rig.json and leaves no rig.png; a run that fails at frame 0 leaves no
# rig.json of its own (and never removes the rig file it was given); a
# resume of an automatic run resumes, also given its rig.json; `track`
# writes the rig it used beside its motion (motion.json -> motion.rig.json).
# A cube and two spheres are no person: exit 2 naming the file and --rig,
# no rig written, the preview of what was found written anyway.
# usage: rig.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1
export OMP_WAIT_POLICY=passive
"$cli" synth -q --motion walk --frames 4 --resolution 40 -o seq || { echo "FAIL: synth" >&2; exit 1; }
frame=seq/frame_0000.ply
body=(--resolution 40 --threads 1)

# is_png FILE: FILE is a PNG of some size.
is_png() { [ -s "$1" ] && [ "$(image_size "$1")" != "not an image" ]; }

# sphere_obj CX CY CZ R OFFSET: a closed UV sphere (8 x 12) as OBJ lines,
# its vertex numbers after OFFSET earlier vertices.
sphere_obj() {
    awk -v cx="$1" -v cy="$2" -v cz="$3" -v r="$4" -v o="$5" 'BEGIN {
        rings = 8; sectors = 12; pi = atan2(0, -1)
        printf "v %g %g %g\n", cx, cy + r, cz
        for (i = 1; i < rings; i++)
            for (j = 0; j < sectors; j++) {
                t = pi * i / rings; p = 2 * pi * j / sectors
                printf "v %g %g %g\n", cx + r * sin(t) * cos(p), cy + r * cos(t), cz + r * sin(t) * sin(p)
            }
        printf "v %g %g %g\n", cx, cy - r, cz
        last = 2 + (rings - 1) * sectors
        for (j = 0; j < sectors; j++) {
            a = 2 + j; b = 2 + (j + 1) % sectors
            printf "f %d %d %d\n", o + 1, o + b, o + a
            printf "f %d %d %d\n", o + last, o + a + (rings - 2) * sectors, o + b + (rings - 2) * sectors
        }
        for (i = 0; i < rings - 2; i++)
            for (j = 0; j < sectors; j++) {
                a = 2 + i * sectors + j; b = 2 + i * sectors + (j + 1) % sectors
                printf "f %d %d %d\nf %d %d %d\n", o + a, o + b, o + b + sectors, o + a, o + b + sectors, o + a + sectors
            }
    }'
}

# --- midframe rig ------------------------------------------------------------------
expect 0 "rig --help" "$cli" rig --help
for option in --output --preview --labels-out --up --facing --resolution --quiet --verbose; do
    says out "$option" "rig --help lists $option"
done
expect 0 "rig of a synth frame" "$cli" rig "$frame" -o rig.json --labels-out labels.txt
[ "$(jq -r .format rig.json)" = midframe-rig/1 ] || fail "the rig's format is $(jq -r .format rig.json)"
[ "$(jq '[.joints[] | select(length == 3 and all(type == "number"))] | length' rig.json)" = 10 ] ||
    fail "the rig does not hold 10 joints of 3 numbers"
[ "$(jq '[.ends[] | select(length == 3 and all(type == "number"))] | length' rig.json)" = 5 ] ||
    fail "the rig does not hold 5 ends of 3 numbers"
for name in torso_center neck left_shoulder left_elbow right_shoulder right_elbow left_hip left_knee right_hip \
    right_knee; do
    [ "$(jq ".joints.$name | length" rig.json)" = 3 ] || fail "the rig lacks the joint $name"
done
for name in head_top left_hand right_hand left_foot right_foot; do
    [ "$(jq ".ends.$name | length" rig.json)" = 3 ] || fail "the rig lacks the end $name"
done
[ "$(grep -c . "$tmp/err")" = 1 ] || fail "rig printed $(grep -c . "$tmp/err") lines on stderr, not one"
for text in "$frame: height " ", up " ", facing " "(cue: "; do says err "$text" "the summary line"; done
vertices="$("$cli" info "$frame" | awk '$1 == "vertices" { print $2 }')"
[ -n "$vertices" ] && [ "$(wc -l <labels.txt)" = "$vertices" ] ||
    fail "--labels-out has $(wc -l <labels.txt) lines for $vertices vertices"
grep -qv '^[0-9]$' labels.txt && fail "--labels-out holds a line that is not one segment 0..9"
[ "$(sort -u labels.txt | wc -l)" -ge 8 ] || fail "--labels-out uses only $(sort -u labels.txt | wc -l) segments"
# The labels are a segmentation run and track take.
expect 0 "track with the rig and its labels" "$cli" track -q --rig rig.json --labels labels.txt "${body[@]}" \
    seq/frame_0000.ply seq/frame_0001.ply -o labelled.json

expect 0 "rig -q" "$cli" rig -q "$frame" -o rig-q.json
[ -s "$tmp/err" ] && fail "rig -q printed: $(head -2 "$tmp/err")"
cmp -s rig.json rig-q.json || fail "rig -q wrote another rig"
expect 0 "rig -v" "$cli" rig -v "$frame" -o rig-v.json
for name in torso_center right_knee head_top right_foot; do says err "  $name " "-v lists $name"; done

expect 1 "rig without FRAME" "$cli" rig -o x.json
expect 1 "rig without -o" "$cli" rig "$frame"
expect 1 "rig with two frames" "$cli" rig "$frame" seq/frame_0001.ply -o x.json
expect 2 "rig of a missing frame" "$cli" rig missing.ply -o x.json
says err "missing.ply" "the missing frame is named"
printf 'ply\nformat ascii 1.0\nelement vertex 2\n' >broken.ply
expect 2 "rig of a broken frame" "$cli" rig broken.ply -o x.json
says err "broken.ply" "the broken frame is named"
expect 3 "rig -o in a missing folder" "$cli" rig "$frame" -o nowhere/rig.json
expect 1 "--up q" "$cli" rig "$frame" -o x.json --up q
says err "x, y, z, +x, -x, +y, -y, +z, -z or auto" "--up lists the allowed values"
expect 1 "--up y --facing y" "$cli" rig "$frame" -o x.json --up y --facing y
expect 1 "--up +z --facing -Z" "$cli" rig "$frame" -o x.json --up +z --facing -Z
expect 1 "--resolution 8" "$cli" rig "$frame" -o x.json --resolution 8
cp "$frame" copy.ply
expect 1 "-o over FRAME" "$cli" rig copy.ply -o copy.ply
cmp -s copy.ply "$frame" || fail "rig -o FRAME changed the frame"
expect 1 "--labels-out over -o" "$cli" rig "$frame" -o same.txt --labels-out same.txt
[ -e x.json ] && fail "a refused rig wrote x.json"

# The preview.
expect 0 "rig --preview" "$cli" rig "$frame" -o rig-p.json --preview preview.png
is_png preview.png || fail "rig --preview wrote no PNG"

# --- no person: a cube, two spheres (needs the real shape analysis) ----------------
box_obj cube.obj closed 0 0 0 1 1 1
{ sphere_obj 0 0 0 0.5 0; sphere_obj 3 0 0 0.5 86; } >spheres.obj
for shape in cube spheres; do
    expect 2 "rig of $shape.obj" "$cli" rig "$shape.obj" -o "$shape-rig.json" --preview "$shape.png"
    says err "midframe: error: $shape.obj: " "$shape: the error names the file"
    says err "--rig" "$shape: the error points to --rig"
    [ -e "$shape-rig.json" ] && fail "$shape: a rig was written for no person"
    is_png "$shape.png" || fail "$shape: no preview of what was found"
done
expect 2 "run of the cube" "$cli" run "${body[@]}" cube.obj -o cube-run
says err "input 0 (cube.obj)" "run: the error names input 0"
says err "--rig" "run: the error points to --rig"
[ -e cube-run/.midframe-run.json ] && fail "run of the cube: a run marker"
is_png cube-run/rig.png || fail "run of the cube: no OUT/rig.png"
expect 2 "track of the cube" "$cli" track "${body[@]}" cube.obj -o cube-motion.json
says err "--rig" "track: the error points to --rig"

# --- run without --rig ---------------------------------------------------------------
expect 0 "run without --rig" "$cli" run "${body[@]}" seq -o auto
cmp -s auto/rig.json rig.json || fail "OUT/rig.json is not what 'midframe rig' gives for input 0"
[ "$(grep -c "rigged automatically" "$tmp/err")" = 1 ] || fail "run does not say in one line that it rigged input 0"
for text in "height " ", up " ", facing " "(cue: " "auto/rig.json" "auto/rig.png"; do
    says err "$text" "run's automatic rig line"
done
is_png auto/rig.png || fail "run without --rig wrote no OUT/rig.png"
[ -e auto/motion.json ] || fail "run without --rig wrote no motion.json"
expect 0 "run -q without --rig" "$cli" run -q "${body[@]}" seq -o auto-q
[ -s "$tmp/err" ] && fail "run -q printed: $(head -2 "$tmp/err")"
# Exactly the run given that rig.json.
expect 0 "run --rig OUT/rig.json of the automatic run" "$cli" run -q --rig auto/rig.json "${body[@]}" seq -o given
for name in auto/frame_*.ply auto/motion.json; do
    cmp -s "$name" "given/${name#auto/}" || fail "${name#auto/}: the automatic run differs from the run given its rig"
done
expect 1 "run --rig with --up" "$cli" run --rig rig.json --up y "${body[@]}" seq -o x
expect 1 "run --up y --facing -y" "$cli" run --up y --facing -y "${body[@]}" seq -o x

# --rig FILE is copied to OUT/rig.json; no rig.png; a stale one goes.
jq '.joints.left_elbow[1] -= 0.01' rig.json >edited.json
expect 0 "run --rig edited.json" "$cli" run -q --rig edited.json "${body[@]}" seq -o copied
[ "$(jq -S . copied/rig.json)" = "$(jq -S . edited.json)" ] || fail "OUT/rig.json is not the --rig file's content"
[ -e copied/rig.png ] && fail "run --rig wrote a rig.png"
cp -r auto stale
touch stale/rig.png
expect 0 "run --force --rig over an automatic run" "$cli" run -q --force --rig edited.json "${body[@]}" seq -o stale
[ -e stale/rig.png ] && fail "the earlier automatic run's rig.png stays beside another rig"
[ "$(jq -S . stale/rig.json)" = "$(jq -S . edited.json)" ] || fail "--force: OUT/rig.json is not the new rig"

# A run that stops at frame 0 (a rig refused there) leaves no rig.json of its
# own, and never removes the rig file it was given, even in OUT.
centre="$(jq -c .joints.torso_center rig.json)"
jq -c "(.joints[], .ends[]) |= $centre" rig.json >one_point.json
expect 2 "run with a rig refused at frame 0" "$cli" run -q --rig one_point.json "${body[@]}" seq -o refused
[ -e refused/rig.json ] && fail "a run stopped at frame 0 left its rig.json"
mkdir own
cp one_point.json own/rig.json
expect 2 "run --rig OUT/rig.json refused at frame 0" "$cli" run -q --rig own/rig.json "${body[@]}" seq -o own
cmp -s own/rig.json one_point.json || fail "a run stopped at frame 0 removed or changed the rig file it was given"

# --- resume of an automatic run ------------------------------------------------------
# interrupted DIR: DIR's complete run made an interrupted one (no motion.json).
interrupted() {
    rm -f "$1/motion.json"
    sed -i 's/"state":"complete"/"state":"stopped"/' "$1/.midframe-run.json"
}
cp -r auto resumed
interrupted resumed
expect 0 "resume of an automatic run" "$cli" run -q "${body[@]}" --resume seq -o resumed
cmp -s resumed/motion.json auto/motion.json || fail "the resumed automatic run differs"
interrupted resumed
expect 0 "resume of an automatic run, given its rig.json" "$cli" run -q "${body[@]}" --rig resumed/rig.json --resume \
    seq -o resumed
interrupted resumed
expect 2 "resume with another rig" "$cli" run -q "${body[@]}" --rig edited.json --resume seq -o resumed
says err "rig: the run has '" "another rig: named"
expect 2 "resume with another --facing" "$cli" run -q "${body[@]}" --facing -z --resume seq -o resumed
says err "cannot resume" "another --facing: refused"

# --- track ------------------------------------------------------------------------
expect 0 "track without --rig" "$cli" track "${body[@]}" seq -o motion.json
cmp -s motion.rig.json rig.json || fail "track: motion.rig.json is not what 'midframe rig' gives for frame 0"
says err "rigged automatically" "track says it rigged frame 0"
expect 0 "track --rig edited.json -o m2" "$cli" track -q --rig edited.json "${body[@]}" seq -o m2
[ "$(jq -S . m2.rig.json)" = "$(jq -S . edited.json)" ] || fail "track -o m2: m2.rig.json is not the given rig"
expect 0 "track given the rig beside its motion" "$cli" track -q --rig motion.rig.json "${body[@]}" seq -o motion.json
cmp -s motion.rig.json rig.json || fail "track changed the rig file it was given"
expect 1 "track, the rig beside over an input" "$cli" track -q --rig rig.json --labels m3.rig.json "${body[@]}" seq \
    -o m3.json
expect 1 "track --rig with --facing" "$cli" track -q --rig rig.json --facing x "${body[@]}" seq -o m4.json

finish rig
