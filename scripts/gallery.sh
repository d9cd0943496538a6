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
lw render -o "$out/render-glossy.png" --size $size --env tests/data/courtyard_small.hdr --material glossy --alpha 0.3 --compare --background white
lw render -o "$out/render-exaggerated.png" --size $size --material diffuse --alpha 0.3 --gamma 0.6 --compare --background white
lw render -o "$out/cartoon.png" --size $size --material diffuse --alpha 0.3 --gamma 0.5 --quantize --lines --background white
lw lines tests/data/fandisk.obj -o "$out/fandisk-lines.png" --size $size --azimuth 40 --elevation 25 --background white
lw lines tests/data/fandisk.obj -o "$out/fandisk-lines.svg" --size $size --azimuth 40 --elevation 25
lw curvature --normals tests/data/normalmaps/check_normal_sphere.exr -o "$out/normals-sphere.png" --supersample 1 --background white
lw curvature --normals tests/data/normalmaps/tile_0000.webp -o "$out/normals-tile.png" --supersample 1
lw render --normals tests/data/normalmaps/tile_0000.webp -o "$out/normals-tile-render.png" --supersample 1 --env tests/data/courtyard_small.hdr --material glossy --compare
for style in cartoon exaggerated glossy diffuse curvature ink chrome hatch technical occlusion directions; do
  lw render --style "$style" -o "$out/style-$style.png" --size 320x240 --background white
done
# Ambient occlusion (Figure 9, diffuse): plain | warped, as --compare lays them out.
lw render tests/data/cow.obj --style occlusion --compare -o "$out/occlusion-cow.png" --size $size --azimuth 60 --elevation 10 --background white
lw render tests/data/fandisk.obj --style occlusion --compare -o "$out/occlusion-fandisk.png" --size $size --azimuth 40 --elevation 25 --background white
# Path tracing (Section 6.1): unwarped | warped with shadows and a bounce; glass, real time | traced.
lw render tests/data/fandisk.obj --env sky --material glossy --alpha 0.6 --trace --spp 256 --compare -o "$out/trace-fandisk.png" --size $size --azimuth 40 --elevation 25 --background white
glass=(tests/data/bunny.obj --material glass --env tests/data/courtyard_small.hdr --alpha 0.3 --size 360x360 --background white)
lw render "${glass[@]}" -o "$out/.glass-real-time.png"
lw render "${glass[@]}" --trace --spp 256 -o "$out/.glass-traced.png"
convert "$out/.glass-real-time.png" "$out/.glass-traced.png" +append "$out/trace-glass.png"
rm "$out/.glass-real-time.png" "$out/.glass-traced.png"
# Curvature quantities with their legends; hatching; directions with strokes over them.
for q in mean gaussian max min shape-index curvedness directions; do
  lw curvature -o "$out/quantity-$q.png" --size 400x300 --quantity "$q" --legend --background white
done
lw curvature --map blue-orange --quantity shape-index --legend -o "$out/quantity-shape-index-blue-orange.png" --size 400x300 --background white
lw curvature --style hatch -o "$out/hatch-bunny.png" --size 480x360
lw curvature tests/data/fandisk.obj --style hatch -o "$out/hatch-fandisk.png" --size 480x360 --azimuth 40 --elevation 25
lw curvature --quantity directions --hatch u --hatch-spacing 8 -o "$out/directions-strokes.png" --size 480x360 --background white
lw curvature tests/data/fandisk.obj --style directions -o "$out/directions-lic-fandisk.png" --size $size --azimuth 40 --elevation 25
lw curvature --style directions -o "$out/directions-lic-bunny.png" --size $size
# Hard surfaces as exporters split them: a flat-shaded L bracket (PLY, one normal per face)
# in every preset, and a glTF box with its node transform.
for style in cartoon exaggerated glossy diffuse curvature ink chrome; do
  lw render tests/data/hard/bracket_flat.ply --style "$style" -o "$out/hard-$style.png" --size 320x240 --azimuth 35 --elevation 25 --background white
done
# Line drawings: the outline, the descriptor's ridges and valleys, the ink preset, and
# suggestive contours with everything else.
lw lines -o "$out/lines-outline.png" --size $size --background white
lw lines --lines=ridges,valleys --scale 0.012 -o "$out/lines-ridges-valleys.png" --size $size --background white
lw lines --style ink -o "$out/lines-ink.png" --size $size
lw lines --lines=silhouettes,creases,ridges,valleys,suggestive --scale 0.012 -o "$out/lines-suggestive.png" --size $size --background white
# The viewer with its panel, under a virtual X server (apt-get install xvfb).
xvfb-run -a -s "-screen 0 1280x800x24" target/release/lightwarp view tests/data/fandisk.obj --style exaggerated \
  --size 640x560 --azimuth 40 --screenshot "$out/viewer.png"
echo "gallery written to $out"
