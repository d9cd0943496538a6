#!/usr/bin/env python3
"""Writes tests/data/formats/: the committed bunny (tests/data/bunny.obj) re-saved by an
independent writer (trimesh, `pip install trimesh`) as PLY (binary and ASCII), OFF and
glTF/GLB, so the loaders are tested against files lightwarp did not write. Run from the
repository root; the output is committed, so this only needs rerunning to change it."""
import json
import numpy as np
import trimesh
from trimesh.exchange import gltf, off, ply

out = "tests/data/formats/"
bunny = trimesh.load("tests/data/bunny.obj", process=False, maintain_order=True, force="mesh")
bare = trimesh.Trimesh(bunny.vertices, bunny.faces, process=False)

# Geometry only: no normals, no colours (the G-buffer must match the OBJ's exactly).
open(out + "bunny_binary.ply", "wb").write(ply.export_ply(bare, encoding="binary", vertex_normal=False))
open(out + "bunny_ascii.ply", "wb").write(ply.export_ply(bare, encoding="ascii", vertex_normal=False))
open(out + "bunny.off", "w").write(off.export_off(bare, digits=9))
scene = trimesh.Scene(bare)
open(out + "bunny.glb", "wb").write(gltf.export_glb(scene, include_normals=False))
files = gltf.export_gltf(scene, include_normals=False, embed_buffers=True)
open(out + "bunny.gltf", "wb").write(files["model.gltf"])

# Normals and colours: per-vertex RGB from the position, normals of trimesh's own.
lo, hi = bare.bounds
rgb = (bare.vertices - lo) / (hi - lo)
colored = trimesh.Trimesh(bare.vertices, bare.faces, vertex_colors=np.round(rgb * 255).astype(np.uint8),
                          process=False)
colored.vertex_normals  # computes and caches them, so the writer includes them
open(out + "bunny_normals_colors.ply", "wb").write(ply.export_ply(colored, encoding="binary", vertex_normal=True))

# Two nodes with transforms, one with a base colour factor.
two = trimesh.Scene()
m1 = bare.copy()
m1.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
    baseColorFactor=[230, 51, 25, 255]))
two.add_geometry(m1, node_name="left", transform=trimesh.transformations.translation_matrix([-6.0, 0, 0]))
turn = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]) @ np.diag([0.5, 0.5, 0.5, 1.0])
turn[:3, 3] = [6.0, 1.0, 0]
two.add_geometry(bare.copy(), node_name="right", transform=turn)
open(out + "two_bunnies.glb", "wb").write(gltf.export_glb(two, include_normals=False))
