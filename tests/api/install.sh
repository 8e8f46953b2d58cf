#!/bin/bash
# install.sh BUILD_DIR CC [CFLAGS...]: installs the build into a temporary
# DESTDIR, then compiles, links and runs small C programs against the
# installed headers and libraries through pkg-config: the core shared, the
# core static, and the tools. Exit 77 (skipped) without pkg-config.
set -euo pipefail
build=$1 cc=$2
shift 2
cflags=("$@")
if ! command -v pkg-config >/dev/null; then
    echo "install: SKIPPED: pkg-config is missing (Debian: apt-get install pkg-config)"
    exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix=/opt/midframe-test
DESTDIR=$tmp/stage cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"
root=$tmp/stage$prefix
[ -x "$root/bin/midframe" ] || { echo "install: no bin/midframe" >&2; exit 1; }
for h in midframe.h midframe_tools.h midframe_export.h midframe_version.h; do
    [ -f "$root/include/$h" ] || { echo "install: no include/$h" >&2; exit 1; }
done
pc=$(find "$root" -name midframe.pc)
[ -n "$pc" ] || { echo "install: no midframe.pc" >&2; exit 1; }
export PKG_CONFIG_PATH=$(dirname "$pc")
libdir=$(pkg-config --variable=libdir midframe)
for lib in libmidframe.a libmidframe.so libmidframe_tools.a libmidframe_tools.so; do
    [ -e "$libdir/$lib" ] || { echo "install: no $lib in $libdir" >&2; exit 1; }
done
[ "$(pkg-config --modversion midframe)" = "$("$root/bin/midframe" --version | awk '{print $NF}')" ] ||
    { echo "install: midframe.pc's version is not the program's" >&2; exit 1; }

cat >"$tmp/core.c" <<'C'
#include <midframe.h>
#include <stdio.h>
#include <string.h>
int main(void)
{
    mf_mesh *mesh = NULL;
    mf_error err;
    if (strcmp(mf_version_string(), MF_VERSION_STRING) != 0 ||
        mf_mesh_create(3, 1, 0, &mesh, &err) != MF_OK)
        return 1;
    printf("midframe %s, %u vertices\n", mf_version_string(), mesh->vertex_count);
    mf_mesh_free(mesh);
    return 0;
}
C
cat >"$tmp/tools.c" <<'C'
#include <midframe_tools.h>
#include <stdio.h>
int main(void)
{
    mf_synth *synth = NULL;
    mf_synth_options options;
    mf_error err;
    if (mf_synth_create(NULL, &synth, &err) != MF_OK)
        return 1;
    mf_synth_get_options(synth, &options);
    printf("synth %s, %d frames (%s)\n", mf_synth_motion_name(options.motion), options.frames,
           mf_status_string(MF_OK));
    mf_synth_free(synth);
    return 0;
}
C
# build NAME SOURCE PACKAGE [static]: compile and link against the installed files, then run.
build_and_run() {
    local name=$1 source=$2 package=$3 libs
    if [ "${4:-}" = static ]; then
        libs=$(pkg-config --static --libs "$package")
        libs=${libs//-lmidframe_tools/-l:libmidframe_tools.a}
        libs=${libs//-lmidframe /-l:libmidframe.a }
    else
        libs=$(pkg-config --libs "$package")
    fi
    # shellcheck disable=SC2086
    "$cc" "${cflags[@]}" -std=c11 -Wall -Werror $(pkg-config --cflags "$package") "$source" $libs \
        -o "$tmp/$name"
    LD_LIBRARY_PATH=$libdir "$tmp/$name"
}
build_and_run core_shared "$tmp/core.c" midframe
readelf -d "$tmp/core_shared" | grep -q 'NEEDED.*libmidframe\.so' ||
    { echo "install: core_shared does not use libmidframe.so" >&2; exit 1; }
build_and_run core_static "$tmp/core.c" midframe static
if readelf -d "$tmp/core_static" | grep -q 'NEEDED.*libmidframe'; then
    echo "install: core_static uses a shared libmidframe" >&2; exit 1
fi
build_and_run tools_shared "$tmp/tools.c" midframe-tools
echo "install: ok (prefix $prefix under a temporary DESTDIR)"
