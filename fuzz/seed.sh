#!/bin/sh
# Fills fuzz/corpus/TARGET with the repository's fixtures, the seeds of every target.
set -e
cd "$(dirname "$0")"
d=../tests/data
mkdir -p corpus/mesh corpus/environment corpus/normal_image corpus/style
cp $d/bunny.obj $d/hard/*.obj $d/hard/*.ply $d/hard/*.off $d/hard/*.gltf $d/formats/* corpus/mesh/
cp $d/courtyard_small.hdr $d/studio_dwab.exr $d/fuzz/*.exr corpus/environment/
cp $d/normalmaps/* corpus/normal_image/
cp ../styles/*.toml corpus/style/
