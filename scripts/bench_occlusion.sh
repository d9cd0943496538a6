#!/usr/bin/env bash
# Ambient occlusion, 32 rays a pixel at 800x600, whole process: lightwarp against Blender's
# Cycles (apt-get install blender) on the same mesh and view; BENCHMARKS.md records it.
# The mesh: tests/data/fandisk.obj with every edge split in three (116,514 triangles).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
dir=$(mktemp -d)
mesh=$dir/fandisk116k.obj
blender -b --factory-startup -P scripts/blender_ao.py -- mesh tests/data/fandisk.obj "$mesh" 2>&1 | grep BENCH
wall() { /usr/bin/time -f "%e s wall, %M KB" "$@" 2>&1 >/dev/null | tail -1; }
for i in 1 2 3; do
  echo "blender:  $(wall blender -b --factory-startup -P scripts/blender_ao.py -- render "$mesh" "$dir/blender.png")"
  for ss in 2 1; do
    for ao in warped plain; do
      echo "lightwarp --ao $ao --supersample $ss: $(wall target/release/lightwarp render "$mesh" --subdivide 0 \
        --style occlusion --ao "$ao" --supersample $ss -o "$dir/lightwarp.png")"
    done
  done
done
echo "pictures in $dir"
