#!/bin/sh
# Time and peak memory of print-size frames (issue 12): `curvature` (supersample 1) and
# `render --style cartoon` at 1080p, 4K and 8K with the default feature scale, and at
# 8192² and 16384² with 10 diffusion iterations (at the default scale a 16384-pixel-tall
# frame runs 13 422 of them: hours here). Frames too large for one pass run in tiles.
# Usage: scripts/bench_tiles.sh [lightwarp binary]   (GNU time: apt-get install time)
set -e
bin=${1:-target/release/lightwarp}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run() {
    size=$1; shift
    /usr/bin/time -f "%e %M" -o "$out/time" "$bin" "$@" --size "$size" -o "$out/frame.png" -v 2>"$out/log" >/dev/null
    read -r secs kb < "$out/time"
    tiles=$(grep -c "analysis:" "$out/log" || true)
    px=$(echo "$size" | awk -Fx '{print $1 * $2}')
    echo "$* --size $size: $secs s, peak RSS $((kb / 1024)) MiB, $tiles tile(s), $(awk -v s="$secs" -v p="$px" 'BEGIN {printf "%.0f", s * 1e9 / p}') ns/pixel"
}
for size in 1920x1080 3840x2160 7680x4320; do
    run "$size" curvature --supersample 1
    run "$size" render --style cartoon
done
for size in 8192x8192 16384x16384; do
    run "$size" curvature --supersample 1 --iterations 10
    run "$size" render --style cartoon --iterations 10
done
