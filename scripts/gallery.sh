#!/usr/bin/env bash
# Regenerates the README gallery (docs/gallery/*.png) from committed data.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
lw() { target/release/lightwarp "$@" 2> >(grep -v XDG_RUNTIME_DIR >&2); }
out=docs/gallery
mkdir -p "$out"
size=480x360
lw curvature -o "$out/bunny.png" --size $size --background white
lw curvature tests/data/fandisk.obj -o "$out/fandisk.png" --size $size --azimuth 40 --elevation 25 --background white
lw curvature -o "$out/bunny-coarse.png" --size $size --scale 0.02 --background white
lw curvature -o "$out/bunny-focus.png" --size $size --scale 0.02 --focus 0.3,0.35 --focus-radius 0.2 --background white
echo "gallery written to $out"
