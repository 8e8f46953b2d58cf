#!/bin/bash
# End-to-end test of `midframe run`: usage errors, the output folder rules
# (never into an input's folder, never over an earlier run unless --force),
# -q, --preview, --fps-in/--fps-out, and the acceptance figures scored by
# `midframe eval`: synthetic arms every 3rd frame (rigid mid-frames <= 10.5%
# of the repeat baseline's Chamfer, 7.0% measured) and, when ../shared/data
# is there, CesiumMan every 3rd frame (<= 36%, 24.1% measured). The limits are
# about 1.5x the measured ratios: dropping the mirror term doubles the arms'.
# Usage: run.sh /path/to/midframe /path/to/repo
set -eu
midframe="$1"
repo="${2:-.}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() {
    echo "FAIL: $*" >&2
    failures=$((failures + 1))
}

# expect CODE COMMAND...: runs the command, fails the test unless it exits with CODE.
expect() {
    local want="$1"
    shift
    local got=0
    "$@" >"$tmp/stdout" 2>"$tmp/stderr" || got=$?
    if [ "$got" -ne "$want" ]; then
        fail "exit $got (wanted $want): $*"
        sed 's/^/  | /' "$tmp/stderr" >&2
    fi
}

# The mean-Chamfer ratio program / repeat from an eval.json.
ratio_of() { jq -r '.summary.ratio_chamfer' "$1"; }
# Is $1 <= $2 (decimals)?
at_most() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a <= b) }'; }

# --- help and usage ---------------------------------------------------------
expect 0 "$midframe" run --help
for option in --rig --labels --factor --fps-in --fps-out --interp --blend --refine --refine-distance \
    --refine-normal --refine-smooth --refine-iterations --color --endpoint-stats --resolution --cost --search \
    --format --force --preview --quiet --verbose; do
    grep -q -- "$option" "$tmp/stdout" || fail "run --help does not list $option"
done
# Without --rig, input 0 is rigged automatically (tests/cli/rig.sh): here it is missing.
expect 2 "$midframe" run -o "$tmp/x" a.ply
grep -q -- "a.ply" "$tmp/stderr" || fail "a missing input 0 without --rig is not named"
expect 1 "$midframe" run --rig r.json --factor 3 --fps-out 24 a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json --fps-out 24 a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json --interp cubic a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json --blend -1 a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json --refine maybe a.ply -o "$tmp/x"
grep -q "on or off" "$tmp/stderr" || fail "a bad --refine value is not explained"
expect 1 "$midframe" run --rig r.json --color red a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json --refine-distance 0 a.ply -o "$tmp/x"
expect 1 "$midframe" run --rig r.json a.ply
expect 1 "$midframe" run --rig r.json --bogus a.ply -o "$tmp/x"
expect 2 "$midframe" run --rig "$tmp/missing.json" "$tmp/missing.ply" -o "$tmp/x"

# --- a synthetic clip: arms up and down, 31 frames, every 3rd one in --------
expect 0 "$midframe" synth --motion arms --frames 31 -o "$tmp/arms" -q
truth=("$tmp"/arms/frame_*.ply)
[ "${#truth[@]}" -eq 31 ] || fail "synth wrote ${#truth[@]} frames, not 31"
inputs=()
for ((i = 0; i < ${#truth[@]}; i += 3)); do inputs+=("${truth[$i]}"); done
rig=(--rig "$tmp/arms/rig.json" --labels "$tmp/arms/labels.txt")

# Never into the inputs' own folder, even forced.
expect 3 "$midframe" run "${rig[@]}" --force "${inputs[@]}" -o "$tmp/arms"
grep -q "holds the input" "$tmp/stderr" || fail "writing into the input folder not refused clearly"

expect 0 "$midframe" run "${rig[@]}" -q --preview "$tmp/sheet.png" "${inputs[@]}" -o "$tmp/out"
[ ! -s "$tmp/stderr" ] || fail "-q printed on stderr: $(head -3 "$tmp/stderr")"
outputs=("$tmp"/out/frame_*.ply)
[ "${#outputs[@]}" -eq 31 ] || fail "run wrote ${#outputs[@]} frames for 11 inputs at 3x, not 31"
[ -s "$tmp/out/motion.json" ] || fail "no motion.json"
[ "$(jq '.frames | length' "$tmp/out/motion.json")" -eq 11 ] || fail "motion.json does not hold 11 frames"
[ -s "$tmp/sheet.png" ] || fail "no preview sheet"
head -c 8 "$tmp/sheet.png" | od -An -c | grep -q "P   N   G" || fail "the preview is not a PNG"
find "$tmp/out" -mindepth 1 -maxdepth 1 -name '.*' ! -name .midframe-run.json | grep -q . &&
    fail "temporary files left in the output folder"
[ -e "$tmp/out/.midframe-checkpoint" ] && fail "a complete run left its checkpoint"

# Never over an earlier run without --force; the files stay as they were.
before=$(cksum <"$tmp/out/frame_000001.ply")
expect 3 "$midframe" run "${rig[@]}" --interp linear "${inputs[@]}" -o "$tmp/out"
grep -q -- "--force" "$tmp/stderr" || fail "refusal to overwrite does not mention --force"
[ "$(cksum <"$tmp/out/frame_000001.ply")" = "$before" ] || fail "a refused run changed an output"

# Acceptance: rigid mid-frames at most 10.5% of the repeat baseline's Chamfer
# (0.0700 measured; the issue's first target was 30%).
expect 0 "$midframe" eval -q --samples 5000 --step 3 --result "$tmp/out" "${truth[@]}"
rigid=$(ratio_of "$tmp/out/eval.json")
echo "synthetic arms, every 3rd frame: rigid chamfer ratio $rigid"
at_most "$rigid" 0.105 || fail "synthetic arms: rigid chamfer ratio $rigid > 0.105 (0.0700 measured)"
at_most "$(jq -r '.summary.input_chamfer_max' "$tmp/out/eval.json")" 1e-9 ||
    fail "output frames at input times differ from the inputs"

# The same folder with --force and the paper's mid-frames (bench/fidelity.sh reports their figures).
expect 0 "$midframe" run "${rig[@]}" -q --force --interp linear --blend 0 --refine off --color keep \
    --resolution 64 "${inputs[@]}" -o "$tmp/out"
[ "$(cksum <"$tmp/out/frame_000001.ply")" != "$before" ] || fail "--force --interp linear changed nothing"

# Any frame-rate ratio: 11 inputs at 10 fps to 25 fps gives 26 frames (t = 0 .. 10).
expect 0 "$midframe" run "${rig[@]}" -q --fps-in 10 --fps-out 25 --format obj --resolution 64 "${inputs[@]}" -o "$tmp/fps"
outputs=("$tmp"/fps/frame_*.obj)
[ "${#outputs[@]}" -eq 26 ] || fail "--fps-in 10 --fps-out 25 wrote ${#outputs[@]} frames, not 26"
[ "$(jq '.fps' "$tmp/fps/motion.json")" = 10 ] || fail "motion.json fps is not --fps-in"

# -v reports every frame's stage timings; --endpoint-stats scores each pair's s = 1 mesh.
expect 0 "$midframe" run "${rig[@]}" -v --endpoint-stats --resolution 64 "${inputs[@]:0:3}" -o "$tmp/verbose"
[ "$(grep -c '^frame [0-9]*/3 ' "$tmp/stderr")" -eq 3 ] || fail "-v did not report 3 frames"
grep -q "track" "$tmp/stderr" || fail "-v did not give stage timings"
grep -q "refine" "$tmp/stderr" || fail "-v did not time the refinement"
endpoints=$(sed -n 's/.*mean chamfer \([0-9.e+-]*\) articulated, \([0-9.e+-]*\) refined.*/\1 \2/p' "$tmp/stderr")
[ -n "$endpoints" ] || fail "--endpoint-stats printed no summary"
read -r articulated refined <<<"$endpoints"
at_most "$refined" "$articulated" || fail "the refinement moved the s = 1 mesh away from the next input: $endpoints"

# --- CesiumMan, every 3rd frame (8 -> 24 fps) --------------------------------
data="${MF_SHARED_DATA_DIR:-$repo/../shared/data}/cesiumman-walk"
if [ -d "$data/frames" ]; then
    cesium=()
    for ((i = 0; i <= 45; i += 3)); do cesium+=("$(printf '%s/frames/frame_%03d.ply' "$data" "$i")"); done
    expect 0 "$midframe" run -q --rig "$data/rig.json" --labels "$data/labels.txt" "${cesium[@]}" -o "$tmp/cesium"
    truth=()
    for ((i = 0; i <= 45; i++)); do truth+=("$(printf '%s/frames/frame_%03d.ply' "$data" "$i")"); done
    expect 0 "$midframe" eval -q --samples 5000 --step 3 --result "$tmp/cesium" "${truth[@]}"
    ratio=$(ratio_of "$tmp/cesium/eval.json")
    echo "cesiumman, every 3rd frame: rigid chamfer ratio $ratio"
    at_most "$ratio" 0.36 || fail "cesiumman: chamfer ratio $ratio > 0.36 (0.241 measured)"
elif [ "${MF_REQUIRE_SHARED_DATA:-0}" = 1 ]; then
    fail "MF_REQUIRE_SHARED_DATA=1 but $data/frames is missing"
else
    echo "skipped: cesiumman (no $data)"
    skipped=1
fi

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
if [ "${skipped:-0}" = 1 ]; then
    echo "run tests passed, the CesiumMan block skipped"
    exit 77 # CTest's SKIP_RETURN_CODE: shows as "Skipped", not "Passed"
fi
echo "all run tests passed"
