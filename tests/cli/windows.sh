#!/usr/bin/env bash
# Per-frame windows on one lattice (issue 14, item 2), end to end on a
# synthetic walk (no shared data needed):
#  (a) one input moved 10 m away: the voxel size is the one without it, a
#      warning names that frame, exit 0, and the mid-frames away from it are
#      as good as without it;
#  (b) the subject carried steadily across ~10 m: the voxel size of the body
#      (not of the path), no warning, body-sized windows, and it tracks (the
#      mid-frames against the carried truth, by `midframe eval`);
#  a cut (every input from the fifth on 10 m away) is followed;
#  and `run -v` / `track -v` print the voxel size and frame 0's window.
# usage: windows.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

cd "$tmp" || exit 1

# translate IN OUT DX: the mesh IN moved by DX along x, as ASCII PLY.
translate() {
    "$cli" convert -q --format ply-ascii "$1" "$2.ascii.ply" || return 1
    awk -v dx="$3" '
        !body && /^element vertex / { n = $3 }
        !body { print; if ($0 == "end_header") body = 1; next }
        k < n { $1 = sprintf("%.9g", $1 + dx); k++ }
        { print }' "$2.ascii.ply" >"$2" && rm "$2.ascii.ply"
}
# voxel_of FILE: the voxel size on the summary line of `run` ("voxel X," or,
# before the windows, "voxel X;").
voxel_of() { sed -n 's/.*[ (]voxel \([0-9.e-]*\)[,;].*/\1/p' "$1" | tail -1; }
# within A B REL: |A - B| <= REL * B.
within() { awk -v a="$1" -v b="$2" -v r="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(b > 0 && d <= r * b) }'; }
at_most() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a <= b) }'; }
# mid_chamfer EVAL_JSON LO HI: the mean program Chamfer of the mid-frames
# outside output frames LO .. HI.
mid_chamfer() {
    jq --argjson lo "$2" --argjson hi "$3" \
        '[.frames[] | select(.kind == "mid" and (.index < $lo or .index > $hi)) | .program.chamfer] | add / length' "$1"
}
# grid_voxel FILE: the voxel size on the -v line "grid: voxel X (...".
grid_voxel() { sed -n 's/^grid: voxel \([0-9.e-]*\) .*/\1/p' "$1" | head -1; }

"$cli" synth -q --motion walk --frames 25 --resolution 60 -o seq || { echo "FAIL: synth" >&2; exit 1; }
rig=(--rig seq/rig.json --labels seq/labels.txt)
grid=(--resolution 64 --threads 2)

# --- (a) one frame 10 m away -----------------------------------------------
mkdir clean far
for ((i = 0; i < 9; i++)); do
    printf -v source 'seq/frame_%04d.ply' $((3 * i))
    printf -v name 'f%02d.ply' "$i"
    cp "$source" "clean/$name"
    if ((i == 4)); then translate "$source" "far/$name" 10; else cp "$source" "far/$name"; fi
done
expect 0 "run without the far frame" "$cli" run -v "${rig[@]}" "${grid[@]}" clean -o out_clean
clean_voxel="$(voxel_of "$tmp/err")"
within "$(grid_voxel "$tmp/err")" "$clean_voxel" 0.001 || fail "run -v prints the voxel size"
says err "frame 0's window" "run -v prints frame 0's window"
expect 0 "run with a frame 10 m away" "$cli" run -v "${rig[@]}" "${grid[@]}" far -o out_far
far_voxel="$(voxel_of "$tmp/err")"
within "$far_voxel" "$clean_voxel" 0.01 ||
    fail "a frame 10 m away changes the voxel size: $far_voxel against $clean_voxel without it"
says err "midframe: warning: far/f04.ply (frame 4): its box lies" "the far frame is named"
[ "$(grep -c "body sizes from its neighbours" "$tmp/err")" = 1 ] || fail "exactly one frame is warned about"
expect 0 "eval without the far frame" "$cli" eval -q --samples 3000 --step 3 --result out_clean seq
expect 0 "eval with the far frame" "$cli" eval -q --samples 3000 --step 3 --result out_far seq
# Output frames 9 .. 15 reach input 4 (its two pairs: it costs itself); the
# pairs beside them (frames 6 .. 18) lose their smooth neighbour across the
# jump (timing as at the ends of a sequence); the rest are as good.
clean_chamfer="$(mid_chamfer out_clean/eval.json 6 18)"
far_chamfer="$(mid_chamfer out_far/eval.json 6 18)"
echo "far frame: voxel $far_voxel (without it $clean_voxel); other mid-frames' chamfer $far_chamfer (without it $clean_chamfer)"
at_most "$far_chamfer" "$(awk -v c="$clean_chamfer" 'BEGIN { print 1.05 * c + 1e-5 }')" ||
    fail "the other mid-frames get worse with the far frame: chamfer $far_chamfer against $clean_chamfer"
clean_chamfer="$(mid_chamfer out_clean/eval.json 9 15)"
far_chamfer="$(mid_chamfer out_far/eval.json 9 15)"
at_most "$far_chamfer" "$(awk -v c="$clean_chamfer" 'BEGIN { print 1.5 * c + 1e-5 }')" ||
    fail "the pairs beside the far frame's get much worse: chamfer $far_chamfer against $clean_chamfer"

# The same through track.
expect 0 "track -v with the far frame" "$cli" track -v "${rig[@]}" "${grid[@]}" far -o far_motion.json
within "$(grid_voxel "$tmp/err")" "$clean_voxel" 0.001 || fail "track -v prints the voxel size"
says err "frame 0's window" "track -v prints frame 0's window"
says err "midframe: warning: far/f04.ply (frame 4)" "track names the far frame"

# --- a cut: from input 4 on, the subject is 10 m away --------------------------
# The tracker follows a jump beyond the body's size (the start pose jumps with
# the box centre), so the inputs after the cut are tracked as the clean ones,
# 10 m along x.
mkdir cut
for ((i = 0; i < 9; i++)); do
    printf -v name 'f%02d.ply' "$i"
    if ((i >= 4)); then translate "clean/$name" "cut/$name" 10; else cp "clean/$name" "cut/$name"; fi
done
expect 0 "track the clean inputs" "$cli" track -q "${rig[@]}" "${grid[@]}" clean -o clean_motion.json
expect 0 "track across the cut" "$cli" track -q "${rig[@]}" "${grid[@]}" cut -o cut_motion.json
for frame in 4 6 8; do
    # shellcheck disable=SC2016
    shift_x=$(jq -n --slurpfile c clean_motion.json --slurpfile k cut_motion.json --argjson f "$frame" \
        '$k[0].frames[$f].joints.torso_center[0] - $c[0].frames[$f].joints.torso_center[0]')
    within "$shift_x" 10 0.01 || fail "after the cut, input $frame is not followed: torso moved $shift_x along x, not 10"
done
# ...and the jump costs no search: the start pose jumps with the body, so input
# 4 takes about the evaluations of the others (the descent would otherwise
# walk the 280 voxels there, about twice the work).
jump_work=$(jq '.frames[4].evaluations' cut_motion.json)
usual_work=$(jq '[.frames[1:] | .[].evaluations] | sort | .[length / 2 | floor]' cut_motion.json)
at_most "$jump_work" "$(awk -v u="$usual_work" 'BEGIN { print 1.3 * u }')" ||
    fail "the cut costs the search: $jump_work evaluations at input 4, against a median of $usual_work"

# --- (b) carried steadily across ~10 m ----------------------------------------
# A walk of 55 frames carried 0.18 m a frame along x: 19 inputs 0.54 m
# apart, 9.7 m in all (voxels of 0.053, to keep the test short).
"$cli" synth -q --motion walk --frames 55 --resolution 48 -o long || { echo "FAIL: synth" >&2; exit 1; }
grid=(--resolution 48 --threads 2)
mkdir truth walk still
for ((i = 0; i < 55; i++)); do
    printf -v source 'long/frame_%04d.ply' "$i"
    printf -v name 't%03d.ply' "$i"
    translate "$source" "truth/$name" "$(awk -v i="$i" 'BEGIN { print 0.18 * i }')"
    if ((i % 3 == 0)); then
        cp "truth/$name" "walk/$name"
        cp "$source" "still/$name"
    fi
done
expect 0 "voxelize the walk in place" "$cli" voxelize -r 48 still -o vox
still_voxel="$(sed -n 's/.*voxels of \([0-9.e-]*\).*/\1/p' "$tmp/out" | head -1)"
read -r s0 s1 s2 < <(sed -n 's/.*the largest \([0-9]*\) x \([0-9]*\) x \([0-9]*\).*/\1 \2 \3/p' "$tmp/out")
expect 0 "run across 10 m" "$cli" run -v --rig long/rig.json --labels long/labels.txt "${grid[@]}" walk -o out_walk
walk_voxel="$(voxel_of "$tmp/err")"
within "$walk_voxel" "$still_voxel" 0.01 ||
    fail "walking across 10 m changes the voxel size: $walk_voxel against $still_voxel in place"
grep -q "body sizes from its neighbours" "$tmp/err" && fail "steady motion is warned about: $(cat "$tmp/err")"
# Body-sized windows: the largest is that of the walk in place (+-1 voxel).
read -r l0 l1 l2 < <(sed -n 's/.*the largest \([0-9]*\) x \([0-9]*\) x \([0-9]*\).*/\1 \2 \3/p' "$tmp/err")
if [ -z "${l2:-}" ] || [ -z "${s2:-}" ]; then
    fail "run -v or voxelize does not print the largest window"
elif ((l0 > s0 + 1 || l1 > s1 + 1 || l2 > s2 + 1)); then
    fail "windows of up to $l0 x $l1 x $l2 voxels across 10 m, $s0 x $s1 x $s2 in place"
fi
expect 0 "eval across 10 m" "$cli" eval -q --samples 3000 --step 3 --result out_walk truth
walk_ratio="$(jq '.summary.ratio_chamfer' out_walk/eval.json)"
echo "across 10 m: voxel $walk_voxel (in place $still_voxel), windows up to $l0 x $l1 x $l2, chamfer ratio $walk_ratio"
at_most "$walk_ratio" 0.3 || fail "across 10 m: chamfer ratio $walk_ratio > 0.3 against the repeated frames"

finish windows.sh
