#!/bin/sh
# Time and peak memory of print-size frames (issue 12): `curvature` (supersample 1) and
# `render --style cartoon` at 1080p, 4K, 8K, 8192², 15360x8640 and 16384², all at the default feature
# scale (past 64 steps the diffusion runs as a pyramid, so its cost per pixel stays flat).
# Frames too large for one pass run in tiles.
# Usage: scripts/bench_tiles.sh [lightwarp binary]   (GNU time: apt-get install time)
set -e
bin=${1:-target/release/lightwarp}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# measure SIZE ARGS…: one frame of SIZE pixels made by `lightwarp ARGS…`.
measure() {
    size=$1; shift
    /usr/bin/time -f "%e %M" -o "$out/time" "$bin" "$@" -o "$out/frame.png" -v 2>"$out/log" >/dev/null
    read -r secs kb < "$out/time"
    tiles=$(grep -c "analysis:" "$out/log" || true)
    px=$(echo "$size" | awk -Fx '{print $1 * $2}')
    echo "$* ($size): $secs s, peak RSS $((kb / 1024)) MiB, $tiles tile(s), $(awk -v s="$secs" -v p="$px" 'BEGIN {printf "%.0f", s * 1e9 / p}') ns/pixel"
}
run() {
    size=$1; shift
    measure "$size" "$@" --size "$size"
}
# 1440² as well: the square frames' reference (the bunny covers more of a square frame, and
# shading costs by the covered pixel), in one pass for both verbs; and 15360x8640, 16K at
# 16:9, beside the square 16384².
for size in 1920x1080 1440x1440 3840x2160 7680x4320 8192x8192 15360x8640 16384x16384; do
    run "$size" curvature --supersample 1
    run "$size" render --style cartoon
done
# A normal image of 8192² (the repository's DirectX webp scaled up; needs ImageMagick).
if command -v convert >/dev/null; then
    convert tests/data/normalmaps/tile_0000.webp -filter Triangle -resize 8192x8192 "$out/normals-8k.png"
    measure 8192x8192 curvature --normals "$out/normals-8k.png" --supersample 1
    measure 8192x8192 render --normals "$out/normals-8k.png" --supersample 1
fi
# GL (llvmpipe through EGL) at a size that runs in tiles.
run 7680x4320 curvature --supersample 1 --backend gl
run 7680x4320 render --style cartoon --backend gl
