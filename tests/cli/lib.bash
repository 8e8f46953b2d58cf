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
