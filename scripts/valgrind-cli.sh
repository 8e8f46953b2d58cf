#!/usr/bin/env bash
# A quick set of midframe command lines under valgrind memcheck: every
# command on tiny inputs, the success paths and a few error paths (where
# leaks hide). Fails on any memory error, and on any definite or indirect
# leak, of any invocation; also when a command's exit code is not the one
# expected. OMP_NUM_THREADS=1: no worker threads, so no thread-pool noise.
# valgrind is 20-50x slower than the program, so every input is small.
#
# usage: scripts/valgrind-cli.sh [BUILD_DIR]   (default build; needs BUILD_DIR/midframe)
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
build="${1:-build}"
cli="$(pwd)/$build/midframe"
[ -x "$cli" ] || { echo "valgrind-cli: $cli is missing (make build first)" >&2; exit 1; }
command -v valgrind >/dev/null || { echo "valgrind-cli: valgrind is needed (apt-get install valgrind)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
export OMP_NUM_THREADS=1
failures=0
runs=0
start=$(date +%s)

# vg_start COMMAND_ARGS...: starts midframe under memcheck in the background
# ($vg_pid), SIGINT at its default (a script's background job ignores it).
vg_start() {
    runs=$((runs + 1))
    vg_log="$tmp/vg-$runs.log"
    vg_args="$*"
    vg_t0=$(date +%s.%N)
    env --default-signal=INT valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
        --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect --track-origins=yes \
        --log-file="$vg_log" -q "$cli" "$@" >"$tmp/out" 2>"$tmp/err" &
    vg_pid=$!
}

# vg_finish CODE: waits for it; fails on a memcheck report or an exit code other than CODE.
vg_finish() {
    local want="$1" got=0 seconds
    wait "$vg_pid" || got=$?
    seconds=$(awk -v a="$vg_t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
    if [ "$got" -eq 99 ] || [ -s "$vg_log" ]; then
        echo "FAIL (memcheck): midframe $vg_args" >&2
        sed 's/^/  | /' "$vg_log" >&2
        failures=$((failures + 1))
    elif [ "$got" -ne "$want" ]; then
        echo "FAIL (exit $got, expected $want): midframe $vg_args" >&2
        sed 's/^/  | /' "$tmp/err" >&2
        failures=$((failures + 1))
    else
        printf '  ok %5s s  midframe %s\n' "$seconds" "$vg_args"
    fi
}

# vg CODE COMMAND_ARGS...: runs midframe under memcheck, expects exit CODE.
vg() {
    local want="$1"
    shift
    vg_start "$@"
    vg_finish "$want"
}

# await_output FILE: until FILE appears or the command under memcheck ends (at most 2 minutes).
await_output() {
    local tries
    for ((tries = 0; tries < 2400; tries++)); do
        [ -e "$1" ] && return
        kill -0 "$vg_pid" 2>/dev/null || return
        sleep 0.05
    done
}

printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n' >"$tmp/tetra.ply"
printf 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n' >"$tmp/nan.obj"

echo "valgrind memcheck of $cli"
vg 0 --help
vg 0 synth -q --motion walk --frames 4 --resolution 24 --threads 1 -o "$tmp/seq"
vg 0 info "$tmp/tetra.ply" "$tmp/seq/frame_0000.ply"
vg 2 info "$tmp/nan.obj"
vg 2 info "$tmp/tetra.ply" tests/corpus/ply/broken-2pow31-faces-binary.ply
vg 0 convert "$tmp/seq/frame_0001.ply" "$tmp/f1.obj"
vg 0 convert "$tmp/f1.obj" "$tmp/f1.off"
vg 0 convert --format ply-be "$tmp/f1.off" "$tmp/f1-be.ply"
vg 0 convert --format ply-ascii "$tmp/f1-be.ply" "$tmp/f1-ascii.ply"
vg 1 convert "$tmp/tetra.ply" "$tmp/tetra.ply"
vg 0 voxelize -q -r 32 "$tmp/seq" -o "$tmp/vox"
vg 0 voxelize -q -r 32 -d euclidean "$tmp/seq/frame_0000.ply" -o "$tmp/vox-euclidean"
vg 2 voxelize -q -r 32 "$tmp/seq/frame_0000.ply" "$tmp/nan.obj" -o "$tmp/vox-bad"
vg 2 voxelize -q -s 0.0001 --max-memory 16 "$tmp/tetra.ply" -o "$tmp/vox-big"
vg 0 render -q --size 48 "$tmp/seq/frame_0000.ply" "$tmp/seq/frame_0002.ply" -o "$tmp/sheet.png"
# Inputs every 2nd frame, one mid-frame between each pair.
inputs=("$tmp/seq/frame_0000.ply" "$tmp/seq/frame_0002.ply")
rig=(--rig "$tmp/seq/rig.json" --labels "$tmp/seq/labels.txt")
# Every command must be there: a missing one fails here, it is not skipped.
for command in track run eval rig; do
    "$cli" "$command" --help >/dev/null 2>&1 || { echo "FAIL: midframe $command --help" >&2; failures=$((failures + 1)); }
done
# The automatic rig: a frame rigged, its labels; a frame that cannot be read; a run without --rig.
vg 0 rig -q --resolution 32 --labels-out "$tmp/auto-labels.txt" "$tmp/seq/frame_0000.ply" -o "$tmp/auto-rig.json"
vg 2 rig -q "$tmp/nan.obj" -o "$tmp/nan-rig.json"
vg 0 run -q --resolution 32 --factor 2 --threads 1 "${inputs[@]}" -o "$tmp/run-auto"
vg 0 track -q "${rig[@]}" --resolution 32 --threads 1 "${inputs[@]}" -o "$tmp/motion.json"
vg 0 run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 "${inputs[@]}" -o "$tmp/run"
vg 2 run -q --rig "$tmp/seq/rig.json" "$tmp/seq/frame_0000.ply" "$tmp/nan.obj" -o "$tmp/run-bad"
# A frame in millimetres among metres: refused by the bounds pass.
awk '/^[0-9.-]+ [0-9.-]+ [0-9.-]+$/ { $1 *= 1000; $2 *= 1000; $3 *= 1000 } { print }' "$tmp/tetra.ply" >"$tmp/tetra-mm.ply"
vg 2 run -q --rig "$tmp/seq/rig.json" "$tmp/seq/frame_0000.ply" "$tmp/tetra-mm.ply" "$tmp/seq/frame_0002.ply" \
    -o "$tmp/run-mm"
grep -qF "tetra-mm.ply: its bounding box" "$tmp/err" || { echo "FAIL: the frame in millimetres is not named" >&2; failures=$((failures + 1)); }
# A frame 10 m away: not refused, named in a warning, in its own window.
"$cli" convert -q --format ply-ascii "$tmp/seq/frame_0002.ply" "$tmp/f2-ascii.ply"
awk '!body && /^element vertex / { n = $3 } !body { print; if ($0 == "end_header") body = 1; next }
     k < n { $1 += 10; k++ } { print }' "$tmp/f2-ascii.ply" >"$tmp/f2-far.ply"
vg 0 run "${rig[@]}" --resolution 32 --factor 2 --threads 1 "$tmp/seq/frame_0000.ply" "$tmp/f2-far.ply" \
    "$tmp/seq/frame_0003.ply" -o "$tmp/run-far"
grep -qF "f2-far.ply (frame 1): its box lies" "$tmp/err" || { echo "FAIL: the far frame is not named" >&2; failures=$((failures + 1)); }
# A named pipe as a frame, as --rig and in info: refused at once (no writer ever opens it).
mkfifo "$tmp/pipe.ply"
vg 2 info "$tmp/pipe.ply"
vg 2 run -q "${rig[@]}" --resolution 32 --threads 1 "$tmp/seq/frame_0000.ply" "$tmp/pipe.ply" -o "$tmp/run-fifo"
vg 2 track -q --rig "$tmp/pipe.ply" --resolution 32 --threads 1 "${inputs[@]}" -o "$tmp/motion-fifo.json"
# Six frames back and forth (copies); stopped by SIGINT after the first
# output, and, in another run, by a frame broken while the run goes.
mkdir "$tmp/long"
for i in 0 1 2 3 4 5; do
    cp "$tmp/seq/frame_000$((i < 4 ? i : 6 - i)).ply" "$tmp/long/f$i.ply"
done
vg_start run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 --checkpoint-every 2 "$tmp/long" -o "$tmp/run-int"
await_output "$tmp/run-int/frame_000000.ply"
kill -INT "$vg_pid" 2>/dev/null
vg_finish 130
# Resumed from its checkpoint; then a --force rerun with other options killed
# (SIGKILL) after its first checkpoint, and resumed in turn.
vg 0 run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 --checkpoint-every 2 --resume "$tmp/long" \
    -o "$tmp/run-int"
vg_start run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 --checkpoint-every 2 --force --interp linear \
    "$tmp/long" -o "$tmp/run-int"
await_output "$tmp/run-int/.midframe-checkpoint"
kill -KILL "$vg_pid" 2>/dev/null
vg_finish 137
[ -e "$tmp/run-int/motion.json" ] && { echo "FAIL: a killed --force rerun left the earlier motion.json" >&2; failures=$((failures + 1)); }
vg 0 run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 --checkpoint-every 2 --interp linear --resume \
    "$tmp/long" -o "$tmp/run-int"
[ -e "$tmp/run-int/motion.json" ] || { echo "FAIL: the resumed run wrote no motion.json" >&2; failures=$((failures + 1)); }
vg_start run -q "${rig[@]}" --resolution 32 --factor 2 --threads 1 "$tmp/long" -o "$tmp/run-broken"
await_output "$tmp/run-broken/frame_000000.ply"
kill -STOP "$vg_pid" 2>/dev/null
cp "$tmp/nan.obj" "$tmp/long/f4.ply.new" && mv "$tmp/long/f4.ply.new" "$tmp/long/f4.ply"
kill -CONT "$vg_pid" 2>/dev/null
vg_finish 2
grep -qF "long/f4.ply: line 1" "$tmp/err" || { echo "FAIL: the broken frame is not named" >&2; failures=$((failures + 1)); }
vg 0 eval -q --step 2 --result "$tmp/run" --samples 2000 "$tmp/seq/frame_0000.ply" "$tmp/seq/frame_0001.ply" \
    "$tmp/seq/frame_0002.ply" -o "$tmp/eval.json"

echo "valgrind-cli: $runs command(s), $failures failure(s), $(($(date +%s) - start)) s"
[ "$failures" -eq 0 ]
