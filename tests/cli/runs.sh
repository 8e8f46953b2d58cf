#!/usr/bin/env bash
# `midframe run` output folders hold one run, and an interrupted run resumes
# (issue 14, items 7 and 8): a --force rerun killed with SIGKILL leaves only
# its own frames (the earlier run's are gone before its first frame); a run
# killed (SIGKILL) or stopped (SIGINT) and then resumed with --resume writes
# every file of an uninterrupted run byte for byte; --resume refuses changed
# options or inputs, a complete run and a folder without a run marker; a
# plain rerun is refused saying whether the earlier run was complete; the
# temporaries of a dead writer go, a live writer's stay. With CesiumMan
# (shared data) a killed run resumes byte for byte too.
# usage: runs.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
repo="$(cd "${2:-.}" && pwd)"
tmp="$(mktemp -d)"
live=""
trap '[ -n "$live" ] && kill "$live" 2>/dev/null; rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1
# Passive waiting: spinning OpenMP threads on a loaded machine only slow the run.
export OMP_WAIT_POLICY=passive
"$cli" synth -q --motion walk --frames 16 --resolution 40 -o seq || { echo "FAIL: synth" >&2; exit 1; }
rig=(--rig seq/rig.json --labels seq/labels.txt --resolution 40 --threads 1)

long_input 64
outputs=$((3 * (frames - 1) + 1))

# The uninterrupted runs that the others must equal.
expect 0 "reference run" "$cli" run -q "${rig[@]}" long -o ref
expect 0 "reference run, linear" "$cli" run -q "${rig[@]}" --interp linear long -o ref-linear

# same_run REF DIR WHAT: DIR holds exactly REF's files (the marker and the
# checkpoint aside), each byte-identical, and no temporary.
same_run() {
    local ref="$1" dir="$2" what="$3" name
    [ "$(cd "$ref" && ls)" = "$(cd "$dir" && ls)" ] || fail "$what: other files than the uninterrupted run's"
    for name in "$ref"/*; do
        cmp -s "$name" "$dir/${name#"$ref"/}" || fail "$what: ${name#"$ref"/} differs from the uninterrupted run's"
    done
    local hidden
    hidden="$(find "$dir" -mindepth 1 -maxdepth 1 -name '.*' ! -name .midframe-run.json ! -name .midframe-checkpoint)"
    [ -z "$hidden" ] || fail "$what: temporary files left: $hidden"
}

# only_frames_of REF DIR WHAT: DIR holds frames 0 .. n-1 (n < all), each
# identical to REF's, and no motion.json: one run, cut short. Sets $partial.
only_frames_of() {
    local ref="$1" dir="$2" what="$3" name k=0
    [ -e "$dir/motion.json" ] && fail "$what: motion.json left by a run that did not finish"
    for name in "$dir"/frame_*; do
        [ -e "$name" ] || break
        [ "$name" = "$(printf '%s/frame_%06d.ply' "$dir" "$k")" ] || fail "$what: $name out of sequence (expected frame $k)"
        cmp -s "$name" "$ref/${name#"$dir"/}" || fail "$what: ${name#"$dir"/} is not this run's"
        k=$((k + 1))
    done
    partial=$k
    [ "$partial" -lt "$outputs" ] || fail "$what: every frame written, yet killed"
}

# killed_run OUT SIGNAL FRAME REF ARGS...: a run in the background, sent
# SIGNAL once OUT/FRAME appears (and, with a REF folder, equals REF/FRAME);
# $code is its exit status, 0 when it finished first.
killed_run() {
    local out="$1" signal="$2" frame="$3" ref="$4" tries
    shift 4
    env --default-signal=INT "$cli" run "${rig[@]}" "$@" long -o "$out" >"$tmp/out" 2>"$tmp/err" &
    local pid=$!
    for ((tries = 0; tries < 6000; tries++)); do
        [ -e "$out/$frame" ] && { [ -z "$ref" ] || cmp -s "$out/$frame" "$ref/$frame"; } && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.01
    done
    kill -s "$signal" "$pid" 2>/dev/null
    code=0
    wait "$pid" 2>/dev/null || code=$?
}

# --- SIGKILL during a --force rerun with other options: the old frames and
# motion.json are gone before the first new frame, so no mix, whenever it dies.
# Killed once its mid-frame 31 (not at an input time: the two runs' differ) is written.
cp -r ref killed-force
killed_run killed-force KILL frame_000031.ply ref-linear --force --interp linear
if [ "$code" -eq 0 ]; then
    echo "runs: the --force rerun finished before SIGKILL; its folder checked as complete"
    same_run ref-linear killed-force "--force rerun"
else
    [ "$code" -eq 137 ] || fail "SIGKILL: exit $code, expected 137"
    only_frames_of ref-linear killed-force "killed --force rerun"
    echo "runs: --force rerun killed after $partial of $outputs output frames"
    [ -e killed-force/.midframe-run.json ] || fail "killed --force rerun: no run marker"
    grep -qF '"state":"running"' killed-force/.midframe-run.json || fail "killed --force rerun: the marker's state"
    # A plain rerun is refused: the earlier run was interrupted; --resume or --force.
    expect 3 "rerun into an interrupted run" "$cli" run -q "${rig[@]}" --interp linear long -o killed-force
    says err "already holds an interrupted earlier run" "rerun into an interrupted run: which"
    says err "--resume continues it, --force replaces it" "rerun into an interrupted run: the way out"
    # The resumed rerun: byte for byte the uninterrupted one, and no temporary survives.
    expect 0 "resume of the killed --force rerun" "$cli" run "${rig[@]}" --interp linear --resume long -o killed-force
    same_run ref-linear killed-force "resumed --force rerun"
fi
expect 3 "rerun into a complete run" "$cli" run -q "${rig[@]}" long -o ref
says err "already holds a complete earlier run (motion.json; --force replaces it)" "rerun into a complete run"

# --- SIGKILL, then --resume: byte for byte an uninterrupted run, from the checkpoint.
killed_run killed KILL frame_000090.ply "" --checkpoint-every 4
if [ "$code" -eq 0 ]; then
    fail "SIGKILL: the run finished first"
else
    only_frames_of ref killed "killed run"
    [ -e killed/.midframe-checkpoint ] || fail "killed run: no checkpoint"
    expect 0 "resume after SIGKILL" "$cli" run "${rig[@]}" --checkpoint-every 4 --resume long -o killed
    says err "resumed: " "resume after SIGKILL: said"
    grep -q "resumed: [1-9][0-9]* of $frames inputs from the checkpoint" "$tmp/err" ||
        fail "resume after SIGKILL: started over instead of from the checkpoint: $(cat "$tmp/err")"
    same_run ref killed "resume after SIGKILL"
    [ -e killed/.midframe-checkpoint ] && fail "resume after SIGKILL: the checkpoint of a complete run stays"
    grep -qF '"state":"complete"' killed/.midframe-run.json || fail "resume after SIGKILL: the marker's state"
fi

# --- SIGINT, then --resume (the default checkpoint interval).
killed_run stopped INT frame_000090.ply ""
if [ "$code" -eq 0 ]; then
    fail "SIGINT: the run finished first"
else
    [ "$code" -eq 130 ] || fail "SIGINT: exit $code, expected 130"
    says err "--resume continues it" "SIGINT: the way to continue"
    grep -qF '"state":"stopped"' stopped/.midframe-run.json || fail "SIGINT: the marker's state"
    expect 0 "resume after SIGINT" "$cli" run "${rig[@]}" --resume long -o stopped
    grep -q "resumed: [1-9][0-9]* of $frames inputs" "$tmp/err" || fail "resume after SIGINT: started over"
    same_run ref stopped "resume after SIGINT"
fi

# --- a frame that the checkpoint counts on is gone: the resume starts over.
killed_run lost KILL frame_000090.ply ""
rm -f lost/frame_000005.ply
expect 0 "resume with a frame gone" "$cli" run "${rig[@]}" --resume long -o lost
says err "resumed: 0 of $frames inputs" "resume with a frame gone: starts over"
same_run ref lost "resume with a frame gone"

# --- without checkpoints, a resume starts over: still the same bytes.
killed_run unchecked KILL frame_000030.ply "" --checkpoint-every 0
expect 0 "resume without a checkpoint" "$cli" run "${rig[@]}" --checkpoint-every 0 --resume long -o unchecked
says err "resumed: 0 of $frames inputs" "resume without a checkpoint: starts over"
same_run ref unchecked "resume without a checkpoint"

# --- a damaged checkpoint (one flipped bit) is never used: the resume starts
# over, and the folder still equals the uninterrupted run's.
killed_run damaged KILL frame_000030.ply ""
if [ -s damaged/.midframe-checkpoint ]; then
    byte=$(od -An -tu1 -j200 -N1 damaged/.midframe-checkpoint | tr -d ' ')
    printf "\\$(printf '%03o' $((byte ^ 64)))" | dd of=damaged/.midframe-checkpoint bs=1 seek=200 conv=notrunc status=none
    expect 0 "resume from a damaged checkpoint" "$cli" run "${rig[@]}" --resume long -o damaged
    says err "resumed: 0 of $frames inputs" "a damaged checkpoint: not used"
    same_run ref damaged "resume from a damaged checkpoint"
else
    fail "the killed run left no checkpoint to damage"
fi

# --- --resume refuses what is not the same run, or nothing to resume.
killed_run other KILL frame_000030.ply ""
cp -r other other-kept
expect 2 "resume with other options" "$cli" run -q "${rig[@]}" --interp linear --resume long -o other
says err "midframe: error: other: cannot resume: the inputs or options differ from the run's" "other options"
says err "option.interp: the run has '0', now '1'" "other options: which"
diff -r other other-kept >/dev/null || fail "a refused resume changed the folder"
# The reference body's sources are part of the run: another rig, no labels,
# another fit judgement.
jq '.joints.left_elbow[1] -= 0.05' seq/rig.json >rig2.json
expect 2 "resume with another rig" "$cli" run -q --rig rig2.json --labels seq/labels.txt --resolution 40 --threads 1 \
    --resume long -o other
says err "rig: the run has '" "another rig: which"
expect 2 "resume without the labels" "$cli" run -q --rig seq/rig.json --resolution 40 --threads 1 --resume long -o other
says err "labels: the run has '" "no labels: which"
expect 2 "resume with another --poor-fit" "$cli" run -q "${rig[@]}" --poor-fit 1.1 --resume long -o other
says err "option.poor-fit: the run has '" "another --poor-fit: which"
diff -r other other-kept >/dev/null || fail "a refused resume changed the folder"
expect 2 "resume with fewer inputs" "$cli" run -q "${rig[@]}" --resume long/f0000?.ply -o other
says err "inputs: the run has '$frames', now '10'" "fewer inputs: which"
touch -d '2001-01-01' long/f00007.ply
expect 2 "resume with a changed input" "$cli" run -q "${rig[@]}" --resume long -o other
says err "input.7: the run has '" "a changed input: which"
touch long/f00007.ply
expect 2 "resume of a complete run" "$cli" run -q "${rig[@]}" --resume long -o ref
says err "midframe: error: ref: nothing to resume: the run there is complete (motion.json)" "complete run"
mkdir plain
cp ref/frame_000000.ply plain/
expect 2 "resume without a marker" "$cli" run -q "${rig[@]}" --resume long -o plain
says err "nothing to resume: no run marker (.midframe-run.json) there" "no marker"
expect 2 "resume into nothing" "$cli" run -q "${rig[@]}" --resume long -o missing
says err "nothing to resume: the folder does not exist" "missing folder"
expect 1 "--resume with --force" "$cli" run -q "${rig[@]}" --resume --force long -o other
says err "give either --resume or --force, not both" "--resume with --force"
expect 1 "--resume with --reanchor" "$cli" run -q "${rig[@]}" --reanchor --resume long -o other
says err "--resume cannot continue a --reanchor run" "--resume with --reanchor"

# --- temporaries: a dead writer's go, a live writer's and another host's stay.
tag="$(sed -n 's/.*"writer":"[0-9]*-\([0-9a-f]*\)".*/\1/p' ref/.midframe-run.json)"
[ "${#tag}" -eq 16 ] || fail "the marker names no writer: $(head -c 200 ref/.midframe-run.json)"
sleep 0 &
dead=$!
wait "$dead"
sleep 300 &
live=$!
mkdir temps
dead_temp="temps/.frame_000007.ply.$dead-$tag.Ab12Cd"
live_temp="temps/.frame_000008.ply.$live-$tag.Ef34Gh"
far_temp="temps/.frame_000009.ply.$dead-0123456789abcdef.Ij56Kl"
old_temp="temps/.frame_000010.ply.Mn78Op"
for name in "$dead_temp" "$live_temp" "$far_temp" "$old_temp"; do echo partial >"$name"; done
expect 0 "a run beside leftover temporaries" "$cli" run -q "${rig[@]}" long -o temps
[ -e "$dead_temp" ] && fail "a dead writer's temporary stays"
[ -e "$live_temp" ] || fail "a live writer's temporary was removed"
[ -e "$far_temp" ] || fail "another host's temporary was removed"
[ -e "$old_temp" ] || fail "a temporary of unknown origin was removed"
rm -f "$live_temp" "$far_temp" "$old_temp"
same_run ref temps "a run beside leftover temporaries"
# A marker whose writer is alive: the folder is in use, even for --force.
sed "s/\"writer\":\"[0-9]*-/\"writer\":\"$live-/; s/\"state\":\"complete\"/\"state\":\"running\"/" ref/.midframe-run.json \
    >temps/.midframe-run.json
expect 3 "--force into a live run" "$cli" run -q "${rig[@]}" --force long -o temps
says err "temps: a run (process $live, state running) is writing into this folder now" "--force into a live run"
kill "$live" 2>/dev/null
wait "$live" 2>/dev/null
live=""

# --- CesiumMan: a killed run resumes byte for byte.
if shared_cesiumman "$repo" "CesiumMan resume"; then
    mkdir cesium
    for name in $(ls "$data/frames" | head -16); do ln -s "$data/frames/$name" "cesium/$name"; done
    crig=(--rig "$data/rig.json" --threads 1 --resolution 48)
    [ -e "$data/labels.txt" ] && crig+=(--labels "$data/labels.txt")
    expect 0 "CesiumMan run" "$cli" run -q "${crig[@]}" cesium -o cesium-ref
    env --default-signal=INT "$cli" run -q "${crig[@]}" --checkpoint-every 2 cesium -o cesium-killed 2>/dev/null &
    pid=$!
    for ((tries = 0; tries < 6000; tries++)); do
        [ -e cesium-killed/frame_000012.ply ] && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.01
    done
    kill -9 "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    expect 0 "CesiumMan resume" "$cli" run "${crig[@]}" --checkpoint-every 2 --resume cesium -o cesium-killed
    same_run cesium-ref cesium-killed "CesiumMan resume"
fi

finish runs
