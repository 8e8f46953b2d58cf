#!/usr/bin/env bash
# Special files as inputs (issue 14, item 1): a named pipe (FIFO) given as a
# frame, inside an input folder, as --rig, as --labels, and to `info`, is
# refused at once as "not a regular file" (exit 2): files are opened without
# blocking and their type checked before anything is read, so no command
# waits for a writer that never comes. Each command runs under `timeout`, so a
# regression fails here instead of hanging the suite.
# usage: special_files.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

"$cli" synth -q --motion arms --frames 3 --resolution 40 -o "$tmp/clip" || fail "synth"
mkfifo "$tmp/pipe.ply" "$tmp/pipe.json" "$tmp/pipe.txt"
mkdir "$tmp/folder"
cp "$tmp/clip/frame_0000.ply" "$tmp/clip/frame_0001.ply" "$tmp/folder/"
mkfifo "$tmp/folder/frame_0002.ply"
rig="$tmp/clip/rig.json" labels="$tmp/clip/labels.txt"
frames=("$tmp/clip/frame_0000.ply" "$tmp/clip/frame_0001.ply")
limit=20 # seconds; the refusal takes milliseconds

# refused DESCRIPTION PATH COMMAND...: exit 2 within the limit, naming the pipe.
refused() {
    local what="$1" path="$2"
    shift 2
    expect 2 "$what" timeout "$limit" "$@"
    says err "$path: not a regular file" "$what"
}

refused "info on a FIFO" "$tmp/pipe.ply" "$cli" info "$tmp/pipe.ply"
refused "convert from a FIFO" "$tmp/pipe.ply" "$cli" convert "$tmp/pipe.ply" "$tmp/out.obj"
refused "run with a FIFO frame" "$tmp/pipe.ply" \
    "$cli" run -q --rig "$rig" --labels "$labels" "${frames[@]}" "$tmp/pipe.ply" -o "$tmp/run1"
refused "run with a FIFO in the input folder" "$tmp/folder/frame_0002.ply" \
    "$cli" run -q --rig "$rig" --labels "$labels" "$tmp/folder" -o "$tmp/run2"
refused "run with a FIFO as --rig" "$tmp/pipe.json" \
    "$cli" run -q --rig "$tmp/pipe.json" --labels "$labels" "${frames[@]}" -o "$tmp/run3"
refused "run with a FIFO as --labels" "$tmp/pipe.txt" \
    "$cli" run -q --rig "$rig" --labels "$tmp/pipe.txt" "${frames[@]}" -o "$tmp/run4"
refused "track with a FIFO as --rig" "$tmp/pipe.json" \
    "$cli" track -q --rig "$tmp/pipe.json" "${frames[@]}" -o "$tmp/motion.json"
refused "track with a FIFO frame" "$tmp/pipe.ply" \
    "$cli" track -q --rig "$rig" "${frames[@]}" "$tmp/pipe.ply" -o "$tmp/motion.json"
refused "voxelize a FIFO" "$tmp/pipe.ply" "$cli" voxelize -q "$tmp/pipe.ply" -o "$tmp/clouds"
mkdir "$tmp/result"
for i in 0 1 2; do cp "$tmp/clip/frame_0000.ply" "$tmp/result/frame_00000$i.ply"; done
refused "eval with a FIFO truth" "$tmp/pipe.ply" \
    "$cli" eval -q --step 2 --result "$tmp/result" "${frames[@]}" "$tmp/pipe.ply"
for dir in run1 run2 run3 run4; do
    [ ! -e "$tmp/$dir/motion.json" ] || fail "$dir: a refused run wrote motion.json"
done

# An output that is a named pipe (or a device: -o /dev/null as root) is never
# replaced by a regular file: the rename of the temporary would swap the node.
mkfifo "$tmp/out-pipe.json" "$tmp/report-pipe.json"
expect 3 "track -o a FIFO" timeout 60 "$cli" track -q --rig "$rig" "${frames[@]}" -o "$tmp/out-pipe.json"
says err "out-pipe.json: exists and is not a regular file" "track -o a FIFO: named"
[ -p "$tmp/out-pipe.json" ] || fail "track -o a FIFO replaced the pipe"
expect 3 "eval -o a FIFO" timeout 60 "$cli" eval -q --step 2 --result "$tmp/result" "${frames[@]}" \
    "$tmp/clip/frame_0002.ply" -o "$tmp/report-pipe.json"
says err "report-pipe.json: exists and is not a regular file" "eval -o a FIFO: named"
[ -p "$tmp/report-pipe.json" ] || fail "eval -o a FIFO replaced the pipe"

finish special_files.sh
