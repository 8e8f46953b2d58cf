#!/usr/bin/env bash
# The shared options (cli/options.c) are the same option in every command
# that has them: the grid/volume options in run, track and voxelize, the
# tracking options in run and track. Each prints the same help line (with the
# library's default) and accepts or refuses the same values.
# usage: options.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

grid_options="resolution voxel-size margin distance max-memory"
track_options="cost reverse-weight cap sample search step range max-iterations voxels passes recover
    recover-range recover-step refit poor-fit reanchor predict threads"

for command in run track voxelize rig; do
    "$cli" "$command" --help >"$tmp/help-$command" || fail "$command --help failed"
done

# help_of COMMAND OPTION: the option's help lines (its line and the indented
# lines after it) in COMMAND's help.
help_of() {
    awk -v name="--$2" '
        printing && /^                          [^ ]/ { print; next }
        { printing = 0 }
        /^  (-., |    )--/ && ($1 == name || $2 == name) { print; printing = 1 }' "$tmp/help-$1"
}

# same_help OPTION COMMAND...: the option's help is there and identical in each.
same_help() {
    local option="$1" first="$2"
    shift 2
    help_of "$first" "$option" >"$tmp/want"
    [ -s "$tmp/want" ] || fail "$first --help does not list --$option"
    for command in "$@"; do
        help_of "$command" "$option" >"$tmp/got"
        if ! cmp -s "$tmp/want" "$tmp/got"; then
            fail "--$option: the help of $command differs from $first's"
            diff "$tmp/want" "$tmp/got" | sed 's/^/  /' >&2
        fi
    done
}

for option in $grid_options; do
    same_help "$option" run track voxelize
done
for option in $track_options; do
    same_help "$option" run track
done
for option in up facing; do # the automatic rig's (cli_autorig_options)
    same_help "$option" run track rig
done

# Defaults come from the library, so the help shows real values.
help_of run step >"$tmp/step"
grep -q "default 2$" "$tmp/step" || fail "--step shows its default (2)"
help_of track resolution >"$tmp/resolution"
grep -q "default 128$" "$tmp/resolution" || fail "--resolution shows its default (128)"

# parse_code COMMAND OPTION VALUE: 1 when the value is refused as a usage
# error, else the later failure (a missing rig or input: 2).
parse_code() {
    local command="$1" option="$2" value="$3"
    case "$command" in
    run) "$cli" run -q --rig "$tmp/no-rig.json" "--$option" "$value" "$tmp/no.ply" -o "$tmp/out" ;;
    track) "$cli" track -q --rig "$tmp/no-rig.json" "--$option" "$value" "$tmp/no.ply" -o "$tmp/m.json" ;;
    voxelize) "$cli" voxelize -q "--$option" "$value" "$tmp/no.ply" -o "$tmp/vox" ;;
    esac >/dev/null 2>&1
    echo $?
}

# same_range OPTION VALUES COMMAND...: each value is accepted or refused alike.
same_range() {
    local option="$1" values="$2" first="$3"
    shift 3
    for value in $values; do
        want=$(parse_code "$first" "$option" "$value")
        for command in "$@"; do
            got=$(parse_code "$command" "$option" "$value")
            [ "$got" = "$want" ] || fail "--$option $value: $first exits $want, $command $got"
        done
    done
}

# Around every bound the tables have had (and the old drifts: 30/45, 0.5, 1000/1e6).
numbers="-1 0 0.005 0.4 1 2 40 46 181 1001 4097 65537 1e7 x"
for option in resolution voxel-size margin max-memory; do
    same_range "$option" "$numbers" run track voxelize
done
same_range distance "l1 euclidean L1 manhattan" run track voxelize
for option in reverse-weight cap step range max-iterations passes recover-range recover-step threads; do
    same_range "$option" "$numbers" run track
done
same_range recover "$numbers off never" run track
same_range refit "$numbers off never" run track
same_range poor-fit "$numbers off never" run track
same_range cost "two-sided one-sided both" run track
same_range sample "nearest trilinear cubic" run track
same_range search "gradient full random" run track
same_range voxels "surface all some" run track

# The drift this test was written for: --step 40 and --cap 0.1 the same in both
# (--step 40 needs a recovery step that is a multiple of it, or recovery and re-search off).
expect 2 "run accepts --step 40" "$cli" run -q --rig "$tmp/no-rig.json" --step 40 --recover-step 80 "$tmp/no.ply" -o "$tmp/out"
expect 2 "track accepts --step 40" "$cli" track -q --rig "$tmp/no-rig.json" --step 40 --recover off --refit off "$tmp/no.ply" -o "$tmp/m.json"
[ "$(parse_code track cap 0.1)" = 2 ] || fail "track accepts --cap 0.1"

# voxelize keeps its short letters for the grid options.
expect 2 "voxelize -r" "$cli" voxelize -q -r 64 "$tmp/no.ply" -o "$tmp/vox"
expect 1 "voxelize -r out of range" "$cli" voxelize -q -r 1 "$tmp/no.ply" -o "$tmp/vox"
says err "--resolution expects" "voxelize -r names --resolution"
expect 1 "--resolution with --voxel-size" "$cli" run -q --rig r.json --resolution 64 --voxel-size 0.1 a.ply -o "$tmp/out"
says err "give --resolution or --voxel-size, not both" "run refuses both"


# ---------------------------------------------------------------- every range
# For every numeric option of every command, the range its own error message
# states: both ends are accepted at parse time (with the companions a
# combined check needs), one step outside either end exits 1 naming the option.

# probe COMMAND ARGS...: the exit code with inputs that fail only after the
# options are parsed (a missing rig, frame or folder: 2; synth's folder: 3).
probe() {
    local command="$1"
    shift
    case "$command" in
    run) "$cli" run -q --rig "$tmp/no-rig.json" "$@" "$tmp/no.ply" -o "$tmp/out" ;;
    track) "$cli" track -q --rig "$tmp/no-rig.json" "$@" "$tmp/no.ply" -o "$tmp/m.json" ;;
    voxelize) "$cli" voxelize -q "$@" "$tmp/no.ply" -o "$tmp/vox" ;;
    rig) "$cli" rig -q "$@" "$tmp/no.ply" -o "$tmp/r.json" ;;
    synth) "$cli" synth -q "$@" -o "$tmp/a-file/x" ;;
    render) "$cli" render -q "$@" "$tmp/no.ply" -o "$tmp/x.png" ;;
    eval) "$cli" eval -q -k 1 "$@" -r "$tmp/no-dir" "$tmp/no.ply" ;;
    esac >"$tmp/probe-out" 2>"$tmp/probe-err"
    echo $?
}
: >"$tmp/a-file"

# companions COMMAND OPTION: what a combined check needs for OPTION's ends.
companions() {
    case "$1" in run | track | voxelize) ;; *) return ;; esac
    case "$2" in
    resolution) echo "--margin 0" ;;
    margin) echo "--resolution 65536" ;;
    step) echo "--recover off --refit off --range 10" ;;
    recover-step) echo "--step 0.02 --range 10 --recover-range 1" ;;
    max-candidates) echo "--recover off --refit off" ;;
    fps-out) echo "--fps-in 8" ;;
    esac
}

for command in run track voxelize rig synth render eval; do
    "$cli" "$command" --help >"$tmp/help-$command" 2>&1
    options=$(grep -oE '^  (-., |    )--[a-z-]+ [A-Z]' "$tmp/help-$command" | grep -oE -- '--[a-z-]+' | sed 's/^--//')
    for option in $options; do
        probe "$command" "--$option" x >/dev/null
        range=$(sed -nE "s/.*--$option expects (an integer|a number) from ([^ ]+) to ([^,]+), not 'x'.*/\1 \2 \3/p" \
            "$tmp/probe-err" | sed 's/^an integer/int/; s/^a number/real/')
        [ -n "$range" ] || continue # not numeric (a file, a choice, WxH)
        read -r kind low high <<<"$range"
        # shellcheck disable=SC2046
        for value in "$low" "$high"; do
            code=$(probe "$command" $(companions "$command" "$option") "--$option" "$value")
            [ "$code" != 1 ] || { fail "$command --$option $value (its stated range $low to $high) is refused"; sed 's/^/  /' "$tmp/probe-err" >&2; }
        done
        if [ "$kind" = int ]; then
            outside="$(awk -v v="$low" 'BEGIN { printf "%.0f", v - 1 }') $(awk -v v="$high" 'BEGIN { printf "%.0f", v + 1 }')"
        else
            outside="$(awk -v v="$low" 'BEGIN { print (v > 0 ? v / 2 : v - 1) }') $(awk -v v="$high" 'BEGIN { print (v > 0 ? v * 2 : v + 1) }')"
        fi
        for value in $outside; do
            code=$(probe "$command" "--$option" "$value")
            [ "$code" = 1 ] || fail "$command --$option $value (outside $low to $high) exits $code, not 1"
            grep -qF -- "--$option" "$tmp/probe-err" || fail "$command --$option $value: the error does not name --$option"
        done
    done
done

# The ends are usable, not only parsed: a real track of two small frames runs at each.
"$cli" synth -q -n 2 --resolution 40 -o "$tmp/s" || fail "synth"
for args in "--step 44.9 --recover off --refit off" "--step 0.01 --range 10 --recover off --refit off" "--range 180" "--recover-range 180" \
    "--recover-step 90" "--margin 0" "--max-candidates 1 --recover off --refit off" "--passes 100 --max-iterations 1"; do
    # shellcheck disable=SC2086
    expect 0 "track $args" "$cli" track -q --rig "$tmp/s/rig.json" $args "$tmp/s/frame_0000.ply" "$tmp/s/frame_0001.ply" \
        -o "$tmp/m.json"
done

# Combined problems are usage errors (exit 1) naming the options, found before any file is read.
refused() { # refused WHAT TEXT... -- ARGS...: exit 1, stderr holds each TEXT
    local what="$1" texts=()
    shift
    while [ "$1" != -- ]; do texts+=("$1"); shift; done
    shift
    expect 1 "$what" "$@"
    for text in "${texts[@]}"; do says err "$text" "$what"; done
}
refused "--resolution 8 inside the margin" --resolution --margin -- \
    "$cli" run -q --rig "$tmp/no-rig.json" --resolution 8 "$tmp/no.ply" -o "$tmp/out"
refused "track --resolution 16 --margin 8" --resolution --margin -- \
    "$cli" track -q --rig "$tmp/no-rig.json" --resolution 16 "$tmp/no.ply" -o "$tmp/m.json"
refused "voxelize -r 10 -m 5" --resolution --margin -- "$cli" voxelize -q -r 10 -m 5 "$tmp/no.ply" -o "$tmp/vox"
refused "--recover-step 3 with --step 2" "--recover-step 3" "--step 2" -- \
    "$cli" run -q --rig "$tmp/no-rig.json" --recover-step 3 "$tmp/no.ply" -o "$tmp/out"
refused "--step 44 with the default recovery step" "--recover-step 16" "--step 44" -- \
    "$cli" track -q --rig "$tmp/no-rig.json" --step 44 "$tmp/no.ply" -o "$tmp/m.json"
refused "--range 180 at --step 0.1: too many steps" --range --step -- \
    "$cli" track -q --rig "$tmp/no-rig.json" --range 180 --step 0.1 --recover off --refit off "$tmp/no.ply" -o "$tmp/m.json"
refused "--recover-range 180 at --recover-step 2: over 101 a side" --recover-range --recover-step -- \
    "$cli" run -q --rig "$tmp/no-rig.json" --recover-range 180 --recover-step 2 "$tmp/no.ply" -o "$tmp/out"
# ... and the recovery's settings do not matter with recovery and the torso re-search off.
expect 2 "--recover-step 3 with --recover off --refit off" "$cli" run -q --rig "$tmp/no-rig.json" --recover off --refit off --recover-step 3 \
    "$tmp/no.ply" -o "$tmp/out"

# A repeated option takes its last value, and every command's help says so.
for command in info convert track run eval render synth voxelize rig; do
    "$cli" "$command" --help >"$tmp/help" 2>&1
    grep -qF "An option given more than once takes its last value" "$tmp/help" ||
        fail "$command --help does not say that a repeated option takes its last value"
done

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "options: shared help lines and ranges agree"
