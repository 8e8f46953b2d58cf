#!/usr/bin/env bash
# Mutation testing (`make mutate`; a developer tool, slow, not part of CI):
# plants each one-line bug of a list (scripts/mutations.txt: file, the exact
# line, its replacement, why) on its own in a scratch copy of the tree,
# rebuilds incrementally in one scratch build folder, runs the test suite
# (fastest tests first, stopping at the first failure, each test limited to
# 10x its clean time) and restores the line. Prints a table: caught (and the
# test that caught it), survived, stale (the line is not in the file, or is
# there more than once: re-point the entry after files moved or split), or
# nobuild (the mutant does not compile); then the share caught.
#
# usage: scripts/mutate.sh [--list FILE] [--only N[,N...]] [--check] [--keep]
#   --list   the mutation list (default scripts/mutations.txt)
#   --only   only these mutations (numbers as in the table)
#   --check  only report stale entries (no build, a second)
#   --keep   keep the scratch folder (printed at the end)
# Environment: MF_SHARED_DATA_DIR (default ../shared/data beside the checkout:
# without it the CesiumMan tests skip, and catch nothing), JOBS (build jobs,
# default 2), MUTATE_DIR (where the scratch folder goes, default $TMPDIR).
# The working tree is never touched: the copy is of its tracked and
# untracked-but-not-ignored files, as they are now.
set -uo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
list="$repo/scripts/mutations.txt"
only=""
check=0
keep=0
while [ $# -gt 0 ]; do
    case "$1" in
    --list) list="$2"; shift ;;
    --only) only=",$2,"; shift ;;
    --check) check=1 ;;
    --keep) keep=1 ;;
    -h | --help) sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "mutate: unknown argument $1" >&2; exit 1 ;;
    esac
    shift
done
jobs="${JOBS:-2}"

# --- the list ----------------------------------------------------------------
files=() lines=() withs=() whys=()
parse_list() {
    local text key value n=-1
    while IFS= read -r text || [ -n "$text" ]; do
        case "$text" in '#'* | '') continue ;; esac
        key="${text%%:*}"
        value="${text#*: }"
        case "$key" in
        file) n=$((n + 1)); files[n]="$value"; lines[n]=""; withs[n]=""; whys[n]="" ;;
        line) lines[n]="$value" ;;
        with) withs[n]="$value" ;;
        why) whys[n]="$value" ;;
        *) echo "mutate: $list: unknown key in: $text" >&2; exit 1 ;;
        esac
    done <"$list"
}
[ -r "$list" ] || { echo "mutate: no list $list" >&2; exit 1; }
parse_list
count=${#files[@]}

# matches FILE: how many lines of FILE are $MF_MUTATION_LINE (blanks trimmed).
matches() {
    [ -f "$1" ] || { echo 0; return; }
    awk 'function trim(s) { sub(/^[ \t]+/, "", s); sub(/[ \t]+$/, "", s); return s }
         BEGIN { want = trim(ENVIRON["MF_MUTATION_LINE"]) }
         trim($0) == want { n++ } END { print n + 0 }' "$1"
}

# plant FILE: replaces the one matching line by $MF_MUTATION_WITH, same indentation.
plant() {
    awk 'function trim(s) { sub(/^[ \t]+/, "", s); sub(/[ \t]+$/, "", s); return s }
         BEGIN { want = trim(ENVIRON["MF_MUTATION_LINE"]); with = ENVIRON["MF_MUTATION_WITH"] }
         trim($0) == want { match($0, /^[ \t]*/); print substr($0, 1, RLENGTH) with; next } { print }' \
        "$1" >"$1.mutant" && mv "$1.mutant" "$1"
}

selected() { [ -z "$only" ] || [[ "$only" == *",$(($1 + 1)),"* ]]; }

if [ "$check" = 1 ]; then
    stale=0
    for ((i = 0; i < count; i++)); do
        selected "$i" || continue
        n=$(MF_MUTATION_LINE="${lines[i]}" matches "$repo/${files[i]}")
        if [ "$n" != 1 ]; then
            printf 'stale %2d  %s: the line is there %s times: %s\n' $((i + 1)) "${files[i]}" "$n" "${lines[i]}"
            stale=$((stale + 1))
        fi
    done
    echo "mutate: $count mutations, $stale stale"
    [ "$stale" -eq 0 ]
    exit
fi

# --- the scratch copy and its build ----------------------------------------------
shared="${MF_SHARED_DATA_DIR:-$repo/../shared/data}"
[ -d "$shared" ] && shared="$(cd "$shared" && pwd)" || echo "mutate: no shared data at $shared: the CesiumMan tests skip" >&2
export MF_SHARED_DATA_DIR="$shared"
scratch="$(mktemp -d "${MUTATE_DIR:-${TMPDIR:-/tmp}}/midframe-mutate.XXXXXX")"
[ "$keep" = 1 ] || trap 'rm -rf "$scratch"' EXIT
tree="$scratch/midframe"
build="$scratch/build"
mkdir -p "$tree" "$scratch/shared"
(cd "$repo" && git ls-files -z --cached --others --exclude-standard | tar --null -T - -cf -) | tar -xf - -C "$tree"
ln -s "$shared" "$scratch/shared/data"
echo "mutate: scratch copy in $scratch; building"
cmake -S "$tree" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMF_BENCH=OFF -DMF_WERROR=OFF >"$scratch/cmake.log" 2>&1 &&
    cmake --build "$build" -j "$jobs" >"$scratch/build.log" 2>&1 ||
    { echo "mutate: the clean tree does not build (see $scratch/build.log)" >&2; keep=1; trap - EXIT; exit 1; }

# The clean suite must pass; its times give the order and the limits.
start=$(date +%s)
(cd "$build" && ctest -j1 >"$scratch/clean.log" 2>&1) ||
    { echo "mutate: the clean tree fails its tests (see $scratch/clean.log)" >&2; keep=1; trap - EXIT; exit 1; }
mapfile -t tests < <(sed -n 's/^ *[0-9]*\/[0-9]* Test *#[0-9]*: \([^ ]*\) \.*.* \([0-9.]*\) sec$/\2 \1/p' \
    "$scratch/clean.log" | sort -n | awk '{ print $2 " " $1 }')
echo "mutate: clean suite passed in $(($(date +%s) - start)) s (${#tests[@]} tests); $count mutations"

# run_suite: the first test that fails (or times out), or nothing.
run_suite() {
    local entry name seconds limit
    for entry in "${tests[@]}"; do
        name="${entry% *}"
        seconds="${entry#* }"
        limit=$(awk -v s="$seconds" 'BEGIN { l = 10 * s + 20; printf "%d", l }')
        if ! (cd "$build" && ctest -R "^${name}\$" --timeout "$limit" >"$scratch/test.log" 2>&1); then
            grep -q "Timeout" "$scratch/test.log" && echo "$name (timeout ${limit} s)" || echo "$name"
            return
        fi
    done
}

# --- one mutation at a time ----------------------------------------------------
results=() caught_by=()
for ((i = 0; i < count; i++)); do
    selected "$i" || continue
    target="$tree/${files[i]}"
    export MF_MUTATION_LINE="${lines[i]}" MF_MUTATION_WITH="${withs[i]}"
    n=$(matches "$target")
    if [ "$n" != 1 ]; then
        results[i]=stale
        caught_by[i]="line found $n times"
    else
        cp -p "$target" "$scratch/original"
        plant "$target"
        if ! cmake --build "$build" -j "$jobs" >"$scratch/build.log" 2>&1; then
            results[i]=nobuild
            caught_by[i]="$(grep -m1 'error:' "$scratch/build.log" | cut -c1-80)"
        else
            by="$(run_suite)"
            if [ -n "$by" ]; then
                results[i]=caught
                caught_by[i]="$by"
            else
                results[i]=SURVIVED
                caught_by[i]="-"
            fi
        fi
        cp "$scratch/original" "$target"
        touch "$target" # newer than the mutant's object: rebuilt next time
    fi
    printf '%2d %-8s %-30s %s  [%s]\n' $((i + 1)) "${results[i]}" "${files[i]}" "${whys[i]}" "${caught_by[i]}"
done

# --- the table -----------------------------------------------------------------
caught=0 survived=0 stale=0 nobuild=0
echo
echo "| # | result | file | mutation | caught by |"
echo "|---|--------|------|----------|-----------|"
for ((i = 0; i < count; i++)); do
    [ -n "${results[i]:-}" ] || continue
    case "${results[i]}" in
    caught) caught=$((caught + 1)) ;;
    SURVIVED) survived=$((survived + 1)) ;;
    stale) stale=$((stale + 1)) ;;
    nobuild) nobuild=$((nobuild + 1)) ;;
    esac
    printf '| %d | %s | %s | %s | %s |\n' $((i + 1)) "${results[i]}" "${files[i]}" "${whys[i]}" "${caught_by[i]}"
done
tried=$((caught + survived))
percent=$(awk -v c="$caught" -v t="$tried" 'BEGIN { printf "%.1f", t ? 100 * c / t : 0 }')
echo
echo "mutate: $caught of $tried caught ($percent%), $survived survived, $stale stale, $nobuild nobuild, $(($(date +%s) - start)) s"
[ "$keep" = 1 ] && echo "mutate: scratch kept in $scratch"
[ "$stale" -eq 0 ] || echo "mutate: stale entries: re-point their file or line in $list" >&2
exit 0
