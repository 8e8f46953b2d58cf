#!/usr/bin/env bash
# `midframe render`: a contact sheet's size (cells, columns, caption strip),
# one PNG a frame at the requested size, a GIF with the originals beside the
# frames (size, frame count, delay), and the exit codes of usage errors (1),
# bad inputs (2) and unwritable outputs (3). With ../shared/data: a sheet of
# the walking figure in segment colours with its skeleton. (Moved here from
# tests/test_render.c; the pixels are checked there, on the library.)
# usage: render.sh /path/to/midframe /path/to/repo
set -u
cli="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
repo="${2:-.}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
failures=0
python=/usr/bin/python3
[ -x "$python" ] || python=python3

source "$(dirname "${BASH_SOURCE[0]}")/lib.bash"

# size_is FILE "W H": the image's size.
size_is() {
    local got
    got="$(image_size "$1")"
    [ "$got" = "$2" ] || fail "$(basename "$1"): size '$got', expected '$2'"
}

# Three boxes [-s, s] x [0, 2s] x [-s, s] for s = 0.5, 0.75, 1.
box_obj "$tmp/a.obj" closed -0.5 0 -0.5 0.5 1 0.5
box_obj "$tmp/b.obj" closed -0.75 0 -0.75 0.75 1.5 0.75
box_obj "$tmp/c.obj" closed -1 0 -1 1 2 1
a="$tmp/frame_000.ply" b="$tmp/frame_001.ply" c="$tmp/frame_002.ply"
expect 0 "box a" "$cli" convert "$tmp/a.obj" "$a"
expect 0 "box b" "$cli" convert "$tmp/b.obj" "$b"
expect 0 "box c" "$cli" convert "$tmp/c.obj" "$c"

# A sheet: 3 cells of 64x48 in 2 columns; the caption strip of a 64-pixel cell is 18 pixels.
expect 0 "a sheet" "$cli" render -q --size 64x48 --columns 2 --input-every 2 "$a" "$b" "$c" -o "$tmp/sheet.png"
size_is "$tmp/sheet.png" "128 $((2 * (48 + 18)))"

# One PNG a frame, exactly the requested size.
expect 0 "one PNG a frame" "$cli" render -q --size 40 --view side "$a" "$b" "$c" -o "$tmp/frames/"
for i in 0 1 2; do size_is "$tmp/frames/frame_00000$i.png" "40 40"; done
[ "$(ls -A "$tmp/frames" | wc -l)" -eq 3 ] || fail "render wrote $(ls -A "$tmp/frames" | wc -l) files, not 3"
# A shorter set into the same folder replaces the earlier one: no frame of it stays.
expect 0 "fewer frames into the same folder" "$cli" render -q --size 40 --view side "$a" "$b" -o "$tmp/frames/"
[ "$(cd "$tmp/frames" && echo *)" = "frame_000000.png frame_000001.png" ] ||
    fail "a shorter render left the earlier one's frames: $(cd "$tmp/frames" && echo *)"

# A GIF with the originals (frames 0 and 2) beside the three frames: 64x32,
# 3 images, the first delay 8 centiseconds (12.5 fps).
expect 0 "a GIF" "$cli" render -q --size 32 --fps 12.5 --no-captions --gif "$tmp/anim.gif" "$a" "$b" "$c" \
    --compare "$a" --compare "$c"
size_is "$tmp/anim.gif" "64 32"
gif="$("$python" - "$tmp/anim.gif" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
assert data[:6] in (b"GIF87a", b"GIF89a")
flags = data[10]
at = 13 + (3 * 2 ** ((flags & 7) + 1) if flags & 0x80 else 0)
images, delays = 0, []
def skip_blocks(at):
    while data[at]:
        at += data[at] + 1
    return at + 1
while data[at] != 0x3B:
    if data[at] == 0x21:
        if data[at + 1] == 0xF9:
            delays.append(data[at + 4] | data[at + 5] << 8)
        at = skip_blocks(at + 2)
    elif data[at] == 0x2C:
        images += 1
        local = data[at + 9]
        at += 10 + (3 * 2 ** ((local & 7) + 1) if local & 0x80 else 0)
        at = skip_blocks(at + 1)
    else:
        sys.exit("bad block 0x%02x at %d" % (data[at], at))
print(images, delays[0] if delays else -1)
PY
)"
[ "$gif" = "3 8" ] || fail "the GIF has '$gif' (images, first delay), expected '3 8'"

# Usage errors (1), bad inputs (2), unwritable outputs (3).
expect 1 "render without -o" "$cli" render -q "$a"
expect 1 "--color segments without labels" "$cli" render -q --color segments "$a" -o "$tmp/x.png"
expect 1 "--size 0x10" "$cli" render -q --size 0x10 "$a" -o "$tmp/x.png"
expect 1 "--view diagonal" "$cli" render -q --view diagonal "$a" -o "$tmp/x.png"
expect 2 "a missing input" "$cli" render -q "$tmp/none.ply" -o "$tmp/x.png"
expect 3 "into a missing folder" "$cli" render -q "$a" -o "$tmp/no/such/x.png"
expect 1 "over an input" "$cli" render -q "$a" -o "$a"
expect 0 "render --help" "$cli" render --help

# The walking figure in segment colours with its skeleton: 4 cells of 100x120 in one row.
if shared_cesiumman "$repo" "cesiumman sheet"; then
    expect 0 "CesiumMan sheet" "$cli" render -q --size 100x120 --color segments --labels "$data/labels.txt" \
        --skeleton "$data/joints.json" --input-every 3 "$data"/frames/frame_00{0,1,2,3}.ply -o "$tmp/cesium.png"
    read -r width height <<<"$(image_size "$tmp/cesium.png")"
    [ "$width" = 400 ] && [ "$height" -gt 120 ] || fail "the CesiumMan sheet is ${width}x$height, not 400 x (> 120)"
fi

finish render.sh
