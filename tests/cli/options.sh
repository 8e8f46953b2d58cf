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

for command in run track voxelize; do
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

# The drift this test was written for: --step 40 and --cap 0.1 the same in both.
[ "$(parse_code run step 40)" = 2 ] || fail "run accepts --step 40"
[ "$(parse_code track step 40)" = 2 ] || fail "track accepts --step 40"
[ "$(parse_code track cap 0.1)" = 2 ] || fail "track accepts --cap 0.1"

# voxelize keeps its short letters for the grid options.
expect 2 "voxelize -r" "$cli" voxelize -q -r 64 "$tmp/no.ply" -o "$tmp/vox"
expect 1 "voxelize -r out of range" "$cli" voxelize -q -r 1 "$tmp/no.ply" -o "$tmp/vox"
says err "--resolution expects" "voxelize -r names --resolution"
expect 1 "--resolution with --voxel-size" "$cli" run -q --rig r.json --resolution 64 --voxel-size 0.1 a.ply -o "$tmp/out"
says err "give --resolution or --voxel-size, not both" "run refuses both"

if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)" >&2
    exit 1
fi
echo "options: shared help lines and ranges agree"
