#!/usr/bin/env bash
# The fit of each frame against the sequence's typical one (issue 14, item 4),
# in `track` and `run`: a 90-degree turn of the whole body between two inputs
# (the synthetic arms clip, frames 6 on turned about the vertical axis) is
# followed thanks to the torso re-search (the torso within 10 degrees of the
# turn, "refit" recorded at the turn), and not without it (--refit off, --paper); a
# second body in one frame (two copies of the mesh side by side) gives a
# warning naming the frame, and "poor":true in that frame's record only.
# The re-searched motion is the same with 1 and 2 threads.
# usage: fit_check.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"
command -v jq >/dev/null || { echo "skipped: fit_check.sh needs jq"; exit 77; }

cd "$tmp" || exit 1
"$cli" synth -q --motion arms --frames 12 --resolution 80 -o clip || { echo "FAIL: synth" >&2; exit 1; }

# reshaped IN OUT MODE: the ASCII PLY of IN, "turn"ed 90 degrees about the
# vertical axis through x = z = 0 (x' = z, z' = -x), or with a "twin" 0.9 to +x.
reshaped() {
    "$cli" convert -q -f ply-ascii "$1" ascii.ply || fail "convert $1"
    awk -v mode="$3" '
        header { if ($1 == "element" && $2 == "vertex") { nv = $3; if (mode == "twin") $3 = 2 * nv }
                 if ($1 == "element" && $2 == "face") { nf = $3; if (mode == "twin") $3 = 2 * nf }
                 print; if ($0 == "end_header") header = 0; next }
        v < nv { if (mode == "turn") { x = $1; $1 = $3; $3 = -x } vertex[v++] = $0; print; next }
        f < nf { face[f++] = $0; if (mode != "twin") print; next }
        END { if (mode != "twin") exit
              for (i = 0; i < nv; i++) { n = split(vertex[i], a, " "); a[1] += 0.9; s = a[1]; for (k = 2; k <= n; k++) s = s " " a[k]; print s }
              for (i = 0; i < nf; i++) print face[i]
              for (i = 0; i < nf; i++) { n = split(face[i], a, " "); s = a[1]; for (k = 2; k <= n; k++) s = s " " (k <= a[1] + 1 ? a[k] + nv : a[k]); print s } }
    ' header=1 v=0 f=0 ascii.ply >"$2"
}
mkdir turn twin
for i in $(seq 0 11); do
    f="$(printf 'frame_%04d.ply' "$i")"
    if [ "$i" -ge 6 ]; then reshaped "clip/$f" "turn/$f" turn; else cp "clip/$f" turn/; fi
    if [ "$i" = 7 ]; then reshaped "clip/$f" "twin/$f" twin; else cp "clip/$f" twin/; fi
done
body=(--rig clip/rig.json --labels clip/labels.txt --resolution 64)

# torso_angles MOTION: the torso's rotation angle (degrees) in every frame.
torso_angles() {
    jq -r '.frames[] | .rotations.torso[0] | if . > 1 then 1 else . end | acos * 2 * 57.29578' "$1"
}
# turned_within MOTION DEGREES: frames 0-5 within DEGREES of 0, frames 6-11 of 90.
turned_within() {
    torso_angles "$1" | awk -v limit="$2" '{ want = NR > 6 ? 90 : 0; d = $1 - want; if (d < 0) d = -d; if (d > limit) bad = bad " " NR - 1 " (" $1 ")" }
        END { if (bad != "") { print "frames" bad; exit 1 } }'
}

# The turn: followed with the re-search, in track and run.
expect 0 "track the turn" "$cli" track "${body[@]}" turn -o turn.json
turned_within turn.json 10 >why || fail "track: the torso does not follow the 90-degree turn: $(cat why)"
[ "$(jq '[.frames[] | select(.fit.refit)] | map(.index)' turn.json | tr -d ' \n')" = "[6]" ] ||
    fail "track: the re-search is not recorded at frame 6 alone: $(jq -c '[.frames[].fit.refit]' turn.json)"
# Frames before the turn are never poor. (After it the body is followed, but a
# 90-degree turn about an axis off the lattice leaves the reference up to half
# a voxel off the frame's voxels, which whole-voxel translations cannot take
# up: at some voxel sizes the cost stays about 3 times the typical one, and the
# frame may be warned about; that depends on the grid, so it is not asserted.)
[ "$(jq '[.frames[] | select(.index < 6 and .fit.poor)] | length' turn.json)" = 0 ] ||
    fail "track: a frame before the turn marked poor"
# The re-search, like every search, does not depend on the thread count.
expect 0 "track the turn, 1 thread" "$cli" track "${body[@]}" --threads 1 turn -o one.json
expect 0 "track the turn, 2 threads" "$cli" track "${body[@]}" --threads 2 turn -o two.json
sed 's/"ms":[0-9.]*/"ms":_/g' one.json >one_untimed.json
sed 's/"ms":[0-9.]*/"ms":_/g' two.json >two_untimed.json
cmp -s one_untimed.json two_untimed.json || fail "the re-searched turn differs with 1 and 2 threads"
expect 0 "run the turn" "$cli" run -q "${body[@]}" --factor 2 turn -o turn_run
turned_within turn_run/motion.json 10 >why || fail "run: the torso does not follow the turn: $(cat why)"
# ...and not without it (the paper's search has none).
for off in "--refit off" "--paper"; do
    # shellcheck disable=SC2086
    expect 0 "track the turn with $off" "$cli" track "${body[@]}" $off turn -o turn_off.json
    turned_within turn_off.json 10 >/dev/null && fail "track $off: the turn is followed without the re-search"
    [ "$(jq '[.frames[] | select(.fit.refit)] | length' turn_off.json)" = 0 ] || fail "track $off: a re-search recorded"
done

# A second body in frame 7: warned by name, marked poor in that frame only.
expect 0 "track a second body" "$cli" track "${body[@]}" twin -o twin.json
says err "midframe: warning: frame 7 (twin/frame_0007.ply): fit cost " "track: the second body"
says err "per voxel against a typical " "track: the second body"
[ "$(grep -c 'warning: frame' "$tmp/err")" = 1 ] || fail "track: other frames warned too"
[ "$(jq -c '[.frames[] | select(.fit.poor)] | map(.index)' twin.json)" = "[7]" ] ||
    fail "track: frame 7 alone is not marked poor: $(jq -c '[.frames[].fit.poor]' twin.json)"
expect 0 "run with a second body" "$cli" run "${body[@]}" --factor 2 twin -o twin_run
says err "midframe: warning: frame 7 (twin/frame_0007.ply): fit cost " "run: the second body"
[ "$(jq -c '[.frames[] | select(.fit.poor)] | map(.index)' twin_run/motion.json)" = "[7]" ] ||
    fail "run: frame 7 alone is not marked poor in motion.json"
expect 0 "no warning with --poor-fit off" "$cli" track -q "${body[@]}" --poor-fit off twin -o twin_off.json
[ "$(jq '[.frames[] | select(.fit.poor)] | length' twin_off.json)" = 0 ] || fail "--poor-fit off: a frame marked poor"
# The record's fields and their types.
[ "$(jq -r '.frames[7].fit | [(.cost | type), (.typical_cost | type), (.refit | type)] | join(",")' twin.json)" = \
    "number,number,boolean" ] || fail "the fit record's types"

finish fit_check.sh
