#!/bin/sh
# add-mf-api.sh [--check | --list] HEADER...
# Puts MF_API on its own line above every function declaration of the public
# headers that lacks it (a declaration: a line at column 0 that is not a
# typedef or a directive and names mf_something followed by '('), in place;
# running it again changes nothing. The declarations themselves are left
# byte for byte as they were, so this can be re-run on a merged header:
#     sh scripts/add-mf-api.sh include/midframe.h include/midframe_tools.h
# --check: change nothing; name each declaration without MF_API, exit 1 if any.
# --list:  change nothing; print the declared function names, one a line.
set -eu
mode=apply
case "${1:-}" in
    --check) mode=check; shift ;;
    --list) mode=list; shift ;;
esac
[ $# -ge 1 ] || { echo "usage: add-mf-api.sh [--check | --list] HEADER..." >&2; exit 1; }
status=0
for header in "$@"; do
    out=$(awk -v mode="$mode" -v file="$header" '
        function is_declaration(line) {
            return line ~ /^[A-Za-z_][A-Za-z0-9_ ]*[ *]+mf_[a-z0-9_]+\(/ && line !~ /^typedef[ \t]/
        }
        {
            if (is_declaration($0)) {
                match($0, /mf_[a-z0-9_]+\(/)
                name = substr($0, RSTART, RLENGTH - 1)
                if (mode == "list")
                    print name
                else if (previous != "MF_API") {
                    if (mode == "check")
                        printf "%s:%d: %s has no MF_API\n", file, NR, name > "/dev/stderr"
                    else
                        print "MF_API"
                    missing++
                }
            }
            if (mode == "apply")
                print
            previous = $0
        }
        END { if (mode == "check" && missing) exit 1 }' "$header") || status=1
    case $mode in
        apply) printf '%s\n' "$out" > "$header.tmp" && mv "$header.tmp" "$header" ;;
        list) [ -z "$out" ] || printf '%s\n' "$out" ;;
    esac
done
exit $status
