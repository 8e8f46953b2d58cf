#!/bin/sh
# Names the tests of the last ctest run that were skipped (a cmocka test that
# called MF_TEST_SKIP_UNLESS, a CLI block that printed "skipped: ..."), with
# their count, so that "100% tests passed" never hides a skip. Figures only:
# the exit status is always 0 (CI turns skips into failures with
# MF_REQUIRE_SHARED_DATA=1 instead).
# usage: scripts/skipped-tests.sh [BUILD_DIR]   (default build)
log="${1:-build}/Testing/Temporary/LastTest.log"
[ -r "$log" ] || exit 0
awk '
    /^[0-9]+\/[0-9]+ Test: / { program = $3; cmocka = 0; next }
    /^\[  SKIPPED \] [0-9]+ test\(s\), listed below:/ { cmocka = 1; next }
    cmocka && /^\[  SKIPPED \] / { skipped[++n] = program ": " $4; next }
    /^<end of output>/ { cmocka = 0; next }
    /^skipped: / && program ~ /^cli_/ { sub(/^skipped: /, ""); skipped[++n] = program ": " $0 }
    END {
        if (n == 0) exit
        printf "%d test(s) SKIPPED (their data is missing; MF_REQUIRE_SHARED_DATA=1 makes this fail):\n", n
        for (i = 1; i <= n; i++) printf "  %s\n", skipped[i]
    }' "$log"
