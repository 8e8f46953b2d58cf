#!/bin/bash
# End-to-end test of `midframe eval` on small generated sequences:
# analytic distances (parallel squares), the repeat baseline's choice of
# input, the report, determinism, and the errors for bad result folders.
# Usage: eval.sh /path/to/midframe /path/to/repo
set -eu
midframe="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python=/usr/bin/python3
[ -x "$python" ] || python=python3
failures=0

fail() {
    echo "FAIL: $*" >&2
    failures=$((failures + 1))
}

# A 2x2 square in the plane z = $2, as ASCII OFF ($1) or ASCII PLY.
square_off() {
    printf 'OFF\n4 2 0\n0 0 %s\n2 0 %s\n2 2 %s\n0 2 %s\n3 0 1 2\n3 0 2 3\n' "$2" "$2" "$2" "$2" >"$1"
}
square_ply() {
    printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n' >"$1"
    printf 'element face 2\nproperty list uchar int vertex_indices\nend_header\n' >>"$1"
    printf '0 0 %s\n2 0 %s\n2 2 %s\n0 2 %s\n3 0 1 2\n3 0 2 3\n' "$2" "$2" "$2" "$2" >>"$1"
}
z_of() { awk -v j="$1" -v o="${2:-0}" 'BEGIN { printf "%.4f", 0.25 * j + o }'; }

# Truth: 8 frames, the square rising by 0.25 per frame. Inputs at 0, 3, 6 (step 3).
mkdir -p "$tmp/truth" "$tmp/exact" "$tmp/half" "$tmp/repeat"
for j in 0 1 2 3 4 5 6 7; do
    square_off "$tmp/truth/t$j.off" "$(z_of $j)"
    square_ply "$tmp/exact/frame_$(printf %06d $j).ply" "$(z_of $j)"
    if [ $((j % 3)) -eq 0 ]; then offset=0; else offset=0.125; fi
    square_off "$tmp/half/frame_$(printf %06d $j).off" "$(z_of $j $offset)"
done
# The repeat baseline as a result: 1->0, 2->3, 4->3, 5->6, 7->6 (after the last input).
for pair in 0:0 1:0 2:3 3:3 4:3 5:6 6:6 7:6; do
    j=${pair%:*} r=${pair#*:}
    square_off "$tmp/repeat/frame_$(printf %06d $j).off" "$(z_of $r)"
done

run() { "$midframe" eval "$@"; }

# 1. A perfect result scores 0, the baseline 0.25 per frame of distance.
run --step 3 --result "$tmp/exact" --samples 2000 "$tmp/truth" >"$tmp/exact.txt" 2>"$tmp/exact.err" ||
    fail "eval of an exact result failed: $(cat "$tmp/exact.err")"
[ -f "$tmp/exact/eval.json" ] || fail "no default report OUTDIR/eval.json"
grep -q "overall chamfer ratio program/repeat: 0.0000" "$tmp/exact.txt" || fail "exact result: ratio is not 0"
"$python" - "$tmp/exact/eval.json" <<'EOF' || fail "exact result: report figures"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["format"] == "midframe-eval/1" and r["step"] == 3 and r["samples"] == 2000
frames = r["frames"]
assert len(frames) == 8
expect_repeat = {1: 0, 2: 3, 4: 3, 5: 6, 7: 6}
for f in frames:
    j = f["index"]
    assert f["program"]["chamfer"] < 1e-9, f
    if j % 3 == 0:
        assert f["kind"] == "input" and f["repeat"] is None and f["repeat_of"] is None
    else:
        assert f["kind"] == "mid" and f["repeat_of"] == expect_repeat[j], f
        assert abs(f["repeat"]["chamfer"] - 0.25) < 1e-6, f
        assert abs(f["repeat"]["hausdorff95"] - 0.25) < 1e-6, f
        assert f["ratio"] < 1e-8
s = r["summary"]
assert s["mid_frames"] == 5 and s["input_frames"] == 3
assert abs(s["repeat"]["chamfer_mean"] - 0.25) < 1e-6 and s["program"]["chamfer_mean"] < 1e-9
assert s["ratio_chamfer"] < 1e-8
EOF

# 2. Half-way squares are 0.125 from the truth: ratio 0.5. Custom report path.
run --step 3 --result "$tmp/half" --samples 1000 --seed 7 -o "$tmp/half.json" "$tmp"/truth/t*.off \
    >"$tmp/half.txt" 2>"$tmp/half.err" || fail "eval of the half result failed: $(cat "$tmp/half.err")"
grep -q "overall chamfer ratio program/repeat: 0.5000" "$tmp/half.txt" || fail "half result: ratio is not 0.5"
[ ! -e "$tmp/half/eval.json" ] || fail "-o given but OUTDIR/eval.json written too"
"$python" - "$tmp/half.json" <<'EOF' || fail "half result: report figures"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["seed"] == 7
for f in r["frames"]:
    want = 0.0 if f["kind"] == "input" else 0.125
    assert abs(f["program"]["chamfer"] - want) < 1e-6, f
    assert abs(f["program"]["shown_to_truth"]["p95"] - want) < 1e-6, f
s = r["summary"]
assert abs(s["ratio_chamfer"] - 0.5) < 1e-6 and abs(s["ratio_hausdorff95"] - 0.5) < 1e-6
assert abs(s["program"]["chamfer_p95"] - 0.125) < 1e-6
EOF

# 3. A result that is the repeat baseline scores exactly its ratio, 1.
run --step 3 --result "$tmp/repeat" --samples 500 -q "$tmp/truth" >"$tmp/repeat.txt" ||
    fail "eval of the repeat result failed"
[ ! -s "$tmp/repeat.txt" ] || fail "-q still printed the table"
"$python" -c '
import json, sys
r = json.load(open(sys.argv[1]))
assert r["summary"]["ratio_chamfer"] == 1.0, r["summary"]
' "$tmp/repeat/eval.json" || fail "repeat result: ratio is not exactly 1"

# 4. Ties go to the earlier input: step 4 over 9 frames, frames 2 and 6 repeat 0 and 4.
mkdir -p "$tmp/truth9" "$tmp/exact9"
for j in 0 1 2 3 4 5 6 7 8; do
    square_off "$tmp/truth9/$j.off" "$(z_of $j)"
    square_off "$tmp/exact9/frame_$(printf %06d $j).off" "$(z_of $j)"
done
run --step 4 --result "$tmp/exact9" --samples 200 -q "$tmp/truth9" || fail "step 4 eval failed"
"$python" -c '
import json, sys
r = json.load(open(sys.argv[1]))
got = {f["index"]: f["repeat_of"] for f in r["frames"] if f["kind"] == "mid"}
assert got == {1: 0, 2: 0, 3: 4, 5: 4, 6: 4, 7: 8}, got
' "$tmp/exact9/eval.json" || fail "repeat sources with ties"

# 5. Deterministic: the same report twice.
cp "$tmp/half.json" "$tmp/half_first.json"
run --step 3 --result "$tmp/half" --samples 1000 --seed 7 -o "$tmp/half.json" -q "$tmp/truth" ||
    fail "second run failed"
cmp -s "$tmp/half.json" "$tmp/half_first.json" || fail "reports differ between two identical runs"
ls "$tmp" "$tmp/half" | grep -q '\.tmp\.' && fail "a temporary file was left behind"

# 6. Errors.
expect_exit() { # CODE PATTERN ARGS...
    local want="$1" pattern="$2"
    shift 2
    local got=0
    "$midframe" eval --samples 100 "$@" >"$tmp/out.txt" 2>"$tmp/err.txt" || got=$?
    [ "$got" -eq "$want" ] || fail "eval $*: exit $got, expected $want ($(cat "$tmp/err.txt"))"
    grep -q -- "$pattern" "$tmp/err.txt" || fail "eval $*: message lacks '$pattern': $(cat "$tmp/err.txt")"
}
cp -r "$tmp/exact" "$tmp/missing"
rm "$tmp/missing/frame_000004.ply"
expect_exit 2 "frame_000004.ply (or .obj, .off) is missing" --step 3 --result "$tmp/missing" "$tmp/truth"
cp -r "$tmp/exact" "$tmp/extra"
square_ply "$tmp/extra/frame_000008.ply" 2
expect_exit 2 "frame_000008.ply has no truth frame" --step 3 --result "$tmp/extra" "$tmp/truth"
cp -r "$tmp/exact" "$tmp/broken"
echo "this is not a mesh" >"$tmp/broken/frame_000002.ply"
expect_exit 2 "frame_000002.ply" --step 3 --result "$tmp/broken" "$tmp/truth"
cp -r "$tmp/exact" "$tmp/twice"
square_off "$tmp/twice/frame_000001.off" 0
expect_exit 2 "two result files for frame 1" --step 3 --result "$tmp/twice" "$tmp/truth"
printf 'OFF\n3 1 0\n0 0 0\n1 1 1\n2 2 2\n3 0 1 2\n' >"$tmp/flat.off"
expect_exit 2 "no area" --step 3 --result "$tmp/exact" "$tmp/truth/t0.off" "$tmp/truth/t1.off" \
    "$tmp/flat.off" "$tmp/truth/t3.off" "$tmp/truth/t4.off" "$tmp/truth/t5.off" "$tmp/truth/t6.off" \
    "$tmp/truth/t7.off"
expect_exit 2 "cannot open the result folder" --step 3 --result "$tmp/nowhere" "$tmp/truth"
expect_exit 1 "--step K is required" --result "$tmp/exact" "$tmp/truth"
expect_exit 1 "--result OUTDIR is required" --step 3 "$tmp/truth"
expect_exit 1 "no truth frames" --step 3 --result "$tmp/exact"
expect_exit 1 "--step expects" --step 0 --result "$tmp/exact" "$tmp/truth"
expect_exit 1 "--samples expects" --step 3 --samples 0 --result "$tmp/exact" "$tmp/truth"
expect_exit 1 "would overwrite the input frame" --step 3 --result "$tmp/exact" \
    -o "$tmp/truth/t2.off" "$tmp/truth"
cmp -s "$tmp/truth/t2.off" <(square_off /dev/stdout "$(z_of 2)") || fail "a truth frame was overwritten"
expect_exit 3 "cannot create the report" --step 3 --result "$tmp/exact" -o "$tmp/no/such/dir/e.json" "$tmp/truth"
[ -z "$(find "$tmp" -name '*.tmp.*')" ] || fail "a failed run left a temporary report behind"

# 7. Help lists every option with its default.
"$midframe" eval --help >"$tmp/help.txt" || fail "--help failed"
for option in --step --result --samples --seed --output --quiet --verbose --help "default 20000" \
    "default 0" "OUTDIR/eval.json"; do
    grep -q -- "$option" "$tmp/help.txt" || fail "--help does not mention $option"
done

if [ "$failures" -ne 0 ]; then
    echo "$failures failed"
    exit 1
fi
echo "eval.sh: all checks passed"
