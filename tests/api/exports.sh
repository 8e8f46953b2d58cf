#!/bin/bash
# exports.sh BUILD_DIR SOURCE_DIR: the shared libraries export exactly the
# functions that the public headers declare (every one marked MF_API), and
# the core library does not depend on giflib or stb.
set -euo pipefail
build=$1 source=$2
api="sh $source/scripts/add-mf-api.sh"
failed=0
fail() { echo "exports: $*" >&2; failed=1; }

$api --check "$source/include/midframe.h" "$source/include/midframe_tools.h" ||
    fail "a public declaration lacks MF_API (run: sh scripts/add-mf-api.sh include/midframe.h include/midframe_tools.h)"

# exported LIBRARY HEADER: compare the defined dynamic symbols with the declarations.
# Left out: the linker's own symbols and OpenMP's named critical sections
# (.gomp_critical_user_*, global by the OpenMP ABI).
exported() {
    local library=$1 header=$2
    [ -f "$library" ] || { fail "$library is missing"; return; }
    diff <($api --list "$header" | sort) \
         <(nm -D --defined-only "$library" | awk '{print $NF}' |
           grep -Ev '^(_init|_fini|_edata|_end|__bss_start|\.gomp_critical_user_.*)$' | sort) \
        > "$tmp/diff" ||
        fail "$(basename "$library") and $(basename "$header") differ ('<' declared, not exported; '>' exported, not declared):
$(grep '^[<>]' "$tmp/diff")"
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
exported "$build/libmidframe.so" "$source/include/midframe.h"
exported "$build/libmidframe_tools.so" "$source/include/midframe_tools.h"

# The core is the pipeline only: no giflib, no stb.
if readelf -d "$build/libmidframe.so" | grep -i 'NEEDED.*gif'; then
    fail "libmidframe.so needs giflib"
fi
if nm -D --undefined-only "$build/libmidframe.so" | grep -Ei ' (E?Gif|stbi)'; then
    fail "libmidframe.so uses giflib or stb"
fi
if grep -rlE '#include <(gif_lib|stb_[a-z_]+)\.h>' "$source/src" | grep -v '^'"$source"'/src/tools/'; then
    fail "a core source includes giflib or stb"
fi
# The soname carries the version of CMakeLists.txt's project().
version=$(sed -n 's/^project(midframe VERSION \([0-9.]*\).*/\1/p' "$source/CMakeLists.txt")
case $version in
    0.*) soversion=${version%.*} ;;
    *) soversion=${version%%.*} ;;
esac
for name in midframe midframe_tools; do
    readelf -d "$build/lib$name.so" | grep -q "SONAME.*\[lib$name\.so\.$soversion\]" ||
        fail "lib$name.so has no soname lib$name.so.$soversion"
done
[ $failed -eq 0 ] && echo "exports: ok ($($api --list "$source/include/midframe.h" | wc -l) + $($api --list "$source/include/midframe_tools.h" | wc -l) functions)"
exit $failed
