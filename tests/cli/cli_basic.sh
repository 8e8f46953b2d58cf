#!/usr/bin/env bash
# The midframe program's basic contract: help, version, exit codes
# (0 ok, 1 usage, 2 bad input, 3 output failure) through info and convert.
# usage: cli_basic.sh /path/to/midframe /path/to/repo
set -u
cli="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

# expect CODE DESCRIPTION COMMAND...: runs the command, checks its exit code.
expect() {
    local want="$1" what="$2"
    shift 2
    "$@" >"$tmp/out" 2>"$tmp/err"
    local got=$?
    if [ "$got" -ne "$want" ]; then
        echo "FAIL: $what: exit $got, expected $want" >&2
        sed 's/^/  stdout: /' "$tmp/out" >&2
        sed 's/^/  stderr: /' "$tmp/err" >&2
        failures=$((failures + 1))
    fi
}

# expect_text FILE PATTERN DESCRIPTION: the last command's stdout/stderr has PATTERN.
expect_text() {
    if ! grep -q -- "$2" "$tmp/$1"; then
        echo "FAIL: $3: '$2' not in $1" >&2
        sed "s/^/  $1: /" "$tmp/$1" >&2
        failures=$((failures + 1))
    fi
}

# A unit cube as ascii PLY.
cat >"$tmp/cube.ply" <<'PLY'
ply
format ascii 1.0
element vertex 8
property float x
property float y
property float z
element face 6
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
0 0 1
1 0 1
1 1 1
0 1 1
4 0 3 2 1
4 4 5 6 7
4 0 1 5 4
4 2 3 7 6
4 0 4 7 3
4 1 2 6 5
PLY

expect 0 "--help" "$cli" --help
expect_text out "usage: midframe" "--help prints the usage"
expect_text out "info" "--help lists info"
expect_text out "convert" "--help lists convert"
expect 0 "-h" "$cli" -h
expect 0 "--version" "$cli" --version
expect_text out "midframe [0-9]*\.[0-9]*\.[0-9]*" "--version prints the version"
expect 1 "no command" "$cli"
expect 1 "unknown command" "$cli" frobnicate
expect_text err "midframe: error: unknown command" "unknown command message"

expect 0 "info --help" "$cli" info --help
expect_text out "usage: midframe info" "info --help"
expect 0 "convert --help" "$cli" convert --help
expect_text out "--format" "convert --help lists --format"
expect 1 "info bad option" "$cli" info --bogus "$tmp/cube.ply"
expect_text err "midframe: error: " "bad option message"
expect 1 "info without files" "$cli" info
expect 1 "convert bad option" "$cli" convert --bogus "$tmp/cube.ply" "$tmp/x.obj"
expect 1 "convert --format without value" "$cli" convert "$tmp/cube.ply" "$tmp/x.obj" --format

expect 0 "info on a cube" "$cli" info "$tmp/cube.ply"
expect_text out "triangles  *12" "cube triangle count"
expect_text out "closed  *yes" "cube is closed"
expect 2 "info on a missing file" "$cli" info "$tmp/missing.ply"
expect_text err "missing.ply: cannot open" "missing file message"
expect 2 "convert a missing file" "$cli" convert "$tmp/missing.ply" "$tmp/out.obj"

expect 0 "convert ply to off" "$cli" convert "$tmp/cube.ply" "$tmp/cube.off"
expect 0 "info on the converted file" "$cli" info "$tmp/cube.off"
expect_text out "format  *off" "converted format"
expect 3 "convert to a missing folder" "$cli" convert "$tmp/cube.ply" "$tmp/no/such/dir/cube.obj"
mkdir "$tmp/readonly"
chmod 0555 "$tmp/readonly"
if [ ! -w "$tmp/readonly" ]; then # root can write anywhere: then only the missing folder counts
    expect 3 "convert into a read-only folder" "$cli" convert "$tmp/cube.ply" "$tmp/readonly/cube.obj"
fi
chmod 0755 "$tmp/readonly"
cp "$tmp/cube.ply" "$tmp/cube.orig"
expect 1 "convert onto its own input" "$cli" convert "$tmp/cube.ply" "$tmp/cube.ply"
expect_text err "same file" "same-file message"
if ! cmp -s "$tmp/cube.ply" "$tmp/cube.orig"; then
    echo "FAIL: convert changed its input" >&2
    failures=$((failures + 1))
fi

if [ "$failures" -ne 0 ]; then
    echo "$failures check(s) failed" >&2
    exit 1
fi
echo "all checks passed"
