# Shared helpers of the command-line test scripts (sourced, not a test itself:
# CTest registers only tests/cli/*.sh). The script sets $tmp and failures=0 first.

fail() {
    echo "FAIL: $*" >&2
    failures=$((failures + 1))
}

# expect CODE DESCRIPTION COMMAND...: runs the command, checks its exit code.
expect() {
    local want="$1" what="$2"
    shift 2
    "$@" >"$tmp/out" 2>"$tmp/err"
    local got=$?
    if [ "$got" -ne "$want" ]; then
        fail "$what: exit $got, expected $want"
        sed 's/^/  stdout: /' "$tmp/out" >&2
        sed 's/^/  stderr: /' "$tmp/err" >&2
    fi
}

# says FILE TEXT DESCRIPTION: the last command's out/err holds TEXT (fixed string).
says() {
    if ! grep -qF -- "$2" "$tmp/$1"; then
        fail "$3: '$2' not in $1"
        sed "s/^/  $1: /" "$tmp/$1" >&2
    fi
}

# info_value FILE LABEL: the value after LABEL in the block of `midframe info`
# (in $tmp/out) for the input whose path ends in FILE.
info_value() {
    awk -v file="$1" -v label="$2" '
        /^[^ ]/ { inside = ($0 == file || substr($0, length($0) - length(file)) == "/" file) }
        inside && index($0, "  " label " ") == 1 { sub("^  " label " +", ""); print; exit }' "$tmp/out"
}

# has_value FILE LABEL VALUE: `midframe info` said VALUE for LABEL of FILE.
has_value() {
    local got
    got="$(info_value "$1" "$2")"
    [ "$got" = "$3" ] || fail "info $1: $2 is '$got', expected '$3'"
}

# box_obj PATH [open] [X0 Y0 Z0 X1 Y1 Z1]: a box (default [0,1]x[0,2]x[0,3]) as
# OBJ, the vertices and triangles of tests/support's mf_test_make_box (12
# outward triangles). "open" (or "closed") first: with "open" the two z = max
# triangles are left out.
box_obj() {
    local path="$1" kind="${2:-closed}"
    local x0="${3:-0}" y0="${4:-0}" z0="${5:-0}" x1="${6:-1}" y1="${7:-2}" z1="${8:-3}"
    {
        printf 'v %s %s %s\n' "$x0" "$y0" "$z0" "$x1" "$y0" "$z0" "$x1" "$y1" "$z0" "$x0" "$y1" "$z0" \
            "$x0" "$y0" "$z1" "$x1" "$y0" "$z1" "$x1" "$y1" "$z1" "$x0" "$y1" "$z1"
        printf 'f 1 3 2\nf 1 4 3\n'
        [ "$kind" = open ] || printf 'f 5 6 7\nf 5 7 8\n'
        printf 'f 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n'
    } >"$path"
}

# image_size FILE: "WIDTH HEIGHT" of a PNG (its IHDR) or a GIF (its screen).
image_size() {
    local magic
    magic="$(head -c 4 "$1" | od -An -c | tr -d ' ')"
    case "$magic" in
    *PNG*) od -An -tu1 -j16 -N8 "$1" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4, $5 * 16777216 + $6 * 65536 + $7 * 256 + $8 }' ;;
    GIF8) od -An -tu1 -j6 -N4 "$1" | awk '{ print $1 + 256 * $2, $3 + 256 * $4 }' ;;
    *) echo "not an image" ;;
    esac
}

# shared_cesiumman REPO WHAT: true when the CesiumMan folder ($MF_SHARED_DATA_DIR,
# else ../shared/data beside REPO) is there, its path in $data. Otherwise
# records a skip of WHAT ($skipped=1), or a failure when MF_REQUIRE_SHARED_DATA=1.
shared_cesiumman() {
    data="${MF_SHARED_DATA_DIR:-$1/../shared/data}/cesiumman-walk"
    [ -d "$data/frames" ] && return 0
    if [ "${MF_REQUIRE_SHARED_DATA:-0}" = 1 ]; then
        fail "MF_REQUIRE_SHARED_DATA=1 but $data/frames is missing"
    else
        echo "skipped: $2 (no $data)"
        skipped=1
    fi
    return 1
}

# long_input N: long/ holds N frames going back and forth over seq/frame_0000.ply
# .. seq/frame_0015.ply (a 16-frame synth; copies, so the motion stays smooth),
# named in time order; frames=N.
long_input() {
    local i k source target
    frames="$1"
    rm -rf long
    mkdir long
    for ((i = 0; i < frames; i++)); do
        k=$((i % 16))
        (((i / 16) % 2 == 1)) && k=$((15 - k))
        printf -v source 'seq/frame_%04d.ply' "$k"
        printf -v target 'long/f%05d.ply' "$i"
        cp "$source" "$target"
    done
}

# finish NAME: exits 1 after failures, 77 (CTest's "Skipped") after a skip, else 0.
finish() {
    if [ "$failures" -ne 0 ]; then
        echo "$failures check(s) failed" >&2
        exit 1
    fi
    [ "${skipped:-0}" = 0 ] || { echo "$1: passed, some checks skipped"; exit 77; }
    echo "$1: all checks passed"
    exit 0
}
