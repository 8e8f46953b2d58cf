#!/bin/sh
# The README's first command: replaced by the full pipeline as stages land.
set -eu
cli="$1"
"$cli" --version
"$cli" --help
