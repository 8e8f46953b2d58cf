#!/usr/bin/env bash
# `midframe run` when things go wrong, each with its exact exit code and
# message: SIGINT and SIGTERM during the run (exit 130 and 143, the frames
# written so far whole, no temporary file, no motion.json), a frame that
# cannot be read (refused by the bounds pass before anything is written, or
# broken while the run is going: named, exit 2, the frames before it whole),
# one frame in millimetres among metres; and every output byte-identical
# (motion.json included: it records no timings) with 1 and 2 threads.
# usage: run_reliability.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1
"$cli" synth -q --motion walk --frames 16 --resolution 40 -o seq || { echo "FAIL: synth" >&2; exit 1; }
rig=(--rig seq/rig.json --labels seq/labels.txt)

long_input 48

# check_partial DIR WHAT: the folder of a run that stopped early holds output
# frames 0 .. n-1, every one readable, no motion.json and no temporary file.
# Sets $partial to n.
check_partial() {
    local dir="$1" what="$2" k=0 name
    partial=0
    [ -e "$dir/motion.json" ] && fail "$what: motion.json written by a run that did not finish"
    local hidden
    hidden="$(find "$dir" -mindepth 1 -maxdepth 1 -name '.*' ! -name .midframe-run.json ! -name .midframe-checkpoint)"
    [ -z "$hidden" ] || fail "$what: temporary files left: $hidden"
    for name in "$dir"/frame_*; do
        [ -e "$name" ] || break
        [ "$name" = "$(printf '%s/frame_%06d.ply' "$dir" "$k")" ] || fail "$what: $name out of sequence (expected frame $k)"
        "$cli" info "$name" >/dev/null 2>"$tmp/info-err" || fail "$what: $name does not read back: $(cat "$tmp/info-err")"
        k=$((k + 1))
    done
    partial=$k
}

# start_run DIR OUT: a run of the frames in DIR in the background (one thread:
# OpenMP threads that spin on a loaded machine make it erratic), $pid; SIGINT
# set back to its default (a script's background job ignores it otherwise).
start_run() {
    env --default-signal=INT "$cli" run "${rig[@]}" --resolution 40 --threads 1 "$1" -o "$2" >"$tmp/out" 2>"$tmp/err" &
    pid=$!
}

# await_first_output OUT: until OUT/frame_000000.ply appears (whole: written
# under a temporary name, then renamed) or the run ends; a minute or two at most.
await_first_output() {
    local tries
    for ((tries = 0; tries < 6000; tries++)); do
        [ -e "$1/frame_000000.ply" ] && return
        kill -0 "$pid" 2>/dev/null || return
        sleep 0.01
    done
}

# --- SIGINT and SIGTERM during the run: stops soon, the frames so far whole.
# Should the run finish before the signal is sent, it tries a 4x longer input.
interrupt() {
    local signal="$1" want="$2" code
    for _ in 1 2 3; do
        rm -rf "stopped-$signal"
        start_run long "stopped-$signal"
        await_first_output "stopped-$signal"
        kill -s "$signal" "$pid" 2>/dev/null
        code=0
        wait "$pid" || code=$?
        if [ "$code" -eq 0 ]; then
            echo "run_reliability: $frames frames finished before $signal; trying $((4 * frames))"
            long_input $((4 * frames))
            continue
        fi
        [ "$code" -eq "$want" ] || { fail "$signal: exit $code, expected $want"; sed 's/^/  stderr: /' "$tmp/err" >&2; }
        says err "midframe: error: interrupted (SIG$signal)" "$signal message"
        check_partial "stopped-$signal" "$signal"
        [ "$partial" -ge 1 ] || fail "$signal: the first output frame is gone"
        [ "$partial" -lt $((3 * (frames - 1) + 1)) ] || fail "$signal: every frame written, yet interrupted"
        says err "stopped-$signal/ holds the $partial complete output frames up to" "$signal: what is left"
        echo "run_reliability: $signal after $partial of $((3 * (frames - 1) + 1)) output frames"
        return
    done
    fail "$signal: the run always finished before the signal"
}
interrupt INT 130
interrupt TERM 143

# --- a frame that cannot be read, from the start: named with the place, nothing written.
mkdir broken
cp seq/frame_00*.ply broken/
head -c 300 seq/frame_0008.ply >broken/frame_0008.ply
expect 2 "an unreadable frame in the middle" "$cli" run "${rig[@]}" --resolution 40 broken -o broken-out
says err "midframe: error: broken/frame_0008.ply: line 4: element vertex declares" "unreadable frame named"
[ -e broken-out ] && fail "an unreadable frame: the bounds pass stops the run before it writes anything"

# --- ...and a frame that breaks while the run is going (the bounds pass read
# it whole): exit 2, named, the frames before it whole. The run is paused
# while a frame some way ahead of it is broken; should it have read that
# frame already (it finishes), a 4x longer input and a frame 4x farther.
for _ in 1 2 3; do
    victim=$((frames / 6))
    printf -v broken 'long/f%05d.ply' "$victim"
    rm -rf late-out
    start_run long late-out
    await_first_output late-out
    kill -STOP "$pid" 2>/dev/null
    # A new file renamed over it: should the run have it open, it reads the old one whole.
    printf 'ply\nformat binary_little_endian 1.0\nelement vertex 8\n' >broken.ply
    mv broken.ply "$broken"
    kill -CONT "$pid" 2>/dev/null
    code=0
    wait "$pid" || code=$?
    [ "$code" -ne 0 ] && break
    echo "run_reliability: frame $victim of $frames read before it broke; trying $((4 * frames))"
    long_input $((4 * frames))
done
if [ "$code" -ne 2 ]; then
    fail "a frame broken during the run: exit $code, expected 2"
    sed 's/^/  stderr: /' "$tmp/err" >&2
fi
says err "midframe: error: $broken: line 4: the header has no end_header line" "a frame broken during the run: named"
check_partial late-out "a frame broken during the run"
# The pairs before input v - 1 are in, at 3x; the pair (v - 1, v) needs the broken frame.
[ "$partial" -eq $((3 * (victim - 1))) ] || fail "a frame broken during the run: $partial frames, not $((3 * (victim - 1)))"
says err "late-out/ holds the $partial complete output frames up to" "a frame broken during the run: what is left"

# --- one frame in millimetres among frames in metres: refused by name.
mkdir mm
cp seq/frame_00*.ply mm/
"$cli" convert -q -f ply-ascii seq/frame_0005.ply ascii.ply || fail "convert to ASCII PLY"
awk 'header { print; if ($0 == "end_header") header = 0; else if ($1 == "element" && $2 == "vertex") count = $3; next }
     done < count { $1 *= 1000; $2 *= 1000; $3 *= 1000; done++ }
     { print }' header=1 done=0 ascii.ply >mm/frame_0005.ply
expect 2 "a frame in millimetres" "$cli" run "${rig[@]}" mm -o mm-out
says err "midframe: error: mm/frame_0005.ply: its bounding box (diagonal" "a frame in millimetres: named"
says err "are the frames in different units?" "a frame in millimetres: the hint"
[ -e mm-out ] && fail "a frame in millimetres: an output folder was made"

# --- determinism: every output byte-identical with 1 and 2 threads (motion.json but for its timings).
# Passive waiting: spinning OpenMP threads on a loaded machine only slow the run.
export OMP_WAIT_POLICY=passive
OMP_NUM_THREADS=1 expect 0 "1 thread" "$cli" run -q "${rig[@]}" --resolution 40 --threads 1 seq/frame_000?.ply -o one
OMP_NUM_THREADS=2 expect 0 "2 threads" "$cli" run -q "${rig[@]}" --resolution 40 --threads 2 seq/frame_000?.ply -o two
[ "$(ls one)" = "$(ls two)" ] || fail "determinism: 1 and 2 threads write different files"
written=(one/frame_*)
[ "${#written[@]}" -eq 28 ] || fail "determinism: ${#written[@]} frames, not 28"
for name in "${written[@]}"; do
    cmp -s "$name" "two/${name#one/}" || fail "determinism: ${name#one/} differs between 1 and 2 threads"
done
# motion.json carries no wall-clock times ("ms":null), so it is byte-identical too.
grep -qF '"ms":null' one/motion.json || fail "determinism: motion.json records timings"
cmp -s one/motion.json two/motion.json || fail "determinism: motion.json differs between 1 and 2 threads"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "run_reliability: all passed"
