#!/usr/bin/env python3
"""Writes tests/data/hard/: small hard-surface models the way exporters split them, for the
welding, crease and corner tests (tests/hard_surface.rs). Written by this script from
scratch (no other program's files). Run from the repository root; the output is committed.

- cube_flat.obj     unit cube, one `vn` per face and `s off` (Blender's flat-shaded export)
- cube_welded.obj   the same cube with 8 shared vertices and no normals
- cone_flat.obj     16-sided cone with its base, flat-shaded (one `vn` per face)
- square.obj        an open unit square (two triangles)
- bracket_flat.ply  an L-shaped bracket, binary PLY, vertices split per face with normals
- bracket_soup.off  the same bracket as a triangle soup (every triangle its own vertices)
- box.gltf          a box as glTF exporters write it (24 vertices, per-face normals, a node
                    matrix), with parts lightwarp does not read: a camera without `type`, an
                    animation, a skin, textures and an unknown material extension
- triangle.gltf     one triangle, no normals
"""
import base64
import json
import math
import struct

OUT = "tests/data/hard/"
CUBE_V = [(x - 0.5, y - 0.5, z - 0.5) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
# Counter-clockwise from outside; each with its outward normal.
CUBE_Q = [((0, 2, 3, 1), (0, 0, -1)), ((4, 5, 7, 6), (0, 0, 1)), ((0, 1, 5, 4), (0, -1, 0)),
          ((2, 6, 7, 3), (0, 1, 0)), ((0, 4, 6, 2), (-1, 0, 0)), ((1, 3, 7, 5), (1, 0, 0))]


def fmt(v):
    return " ".join("%.6f" % c for c in v)


def write_obj_flat(name, verts, polys, header):
    lines = [header, "s off"] + ["v " + fmt(v) for v in verts]
    lines += ["vn " + fmt(n) for _, n in polys]
    for k, (p, _) in enumerate(polys):
        lines.append("f " + " ".join("%d//%d" % (i + 1, k + 1) for i in p))
    open(OUT + name, "w").write("\n".join(lines) + "\n")


def normal(verts, p):
    a, b, c = (verts[i] for i in p[:3])
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    r = math.sqrt(sum(x * x for x in n))
    return tuple(x / r for x in n)


def cube():
    write_obj_flat("cube_flat.obj", CUBE_V, CUBE_Q, "# unit cube, flat-shaded, one normal per face")
    lines = ["# unit cube, shared vertices"] + ["v " + fmt(v) for v in CUBE_V]
    lines += ["f " + " ".join(str(i + 1) for i in q) for q, _ in CUBE_Q]
    open(OUT + "cube_welded.obj", "w").write("\n".join(lines) + "\n")


def cone():
    n = 16
    verts = [(0.0, 1.0, 0.0)] + [(0.5 * math.cos(2 * math.pi * k / n), 0.0, -0.5 * math.sin(2 * math.pi * k / n))
                                 for k in range(n)]
    sides = [(0, 1 + k, 1 + (k + 1) % n) for k in range(n)]
    base = tuple(1 + (n - k) % n for k in range(n))
    polys = [(p, normal(verts, p)) for p in sides] + [(base, normal(verts, base))]
    write_obj_flat("cone_flat.obj", verts, polys, "# 16-sided cone with its base, flat-shaded")


def square():
    open(OUT + "square.obj", "w").write("# open unit square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")


def bracket_polys():
    """An L profile in x-y extruded along z: flat faces, one concave edge."""
    prof = [(0, 0), (1.0, 0), (1.0, 0.25), (0.25, 0.25), (0.25, 1.0), (0, 1.0)]
    n = len(prof)
    verts = [(x, y, 0.0) for x, y in prof] + [(x, y, 0.6) for x, y in prof]
    tris = []
    # Caps: the profile fanned from its concave corner (index 3), so every triangle is inside.
    cap = [3, 4, 5, 0, 1, 2]
    for i in range(1, n - 1):
        tris.append((cap[0], cap[i + 1], cap[i]))              # z = 0, facing -z
        tris.append((n + cap[0], n + cap[i], n + cap[i + 1]))  # z = 0.6, facing +z
    for i in range(n):
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i)]
    return verts, tris


def bracket():
    verts, tris = bracket_polys()
    # Split per face: each triangle its own three vertices with the face normal.
    rows = []
    for t in tris:
        nrm = normal(verts, t)
        rows += [verts[i] + nrm for i in t]
    head = ("ply\nformat binary_little_endian 1.0\ncomment L bracket, split per face\n"
            "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (len(rows), len(tris)))
    body = b"".join(struct.pack("<6f", *r) for r in rows)
    body += b"".join(struct.pack("<B3i", 3, 3 * k, 3 * k + 1, 3 * k + 2) for k in range(len(tris)))
    open(OUT + "bracket_flat.ply", "wb").write(head.encode() + body)
    soup = ["OFF", "%d %d 0" % (3 * len(tris), len(tris))]
    soup += [fmt(verts[i]) for t in tris for i in t]
    soup += ["3 %d %d %d" % (3 * k, 3 * k + 1, 3 * k + 2) for k in range(len(tris))]
    open(OUT + "bracket_soup.off", "w").write("\n".join(soup) + "\n")


def gltf(name, positions, normals, indices, extra):
    blob = b"".join(struct.pack("<3f", *p) for p in positions)
    nbytes = len(blob)
    blob += b"".join(struct.pack("<3f", *n) for n in normals)
    ibytes = len(blob)
    blob += b"".join(struct.pack("<H", i) for i in indices)
    blob += b"\0" * (-len(blob) % 4)
    lo = [min(p[i] for p in positions) for i in range(3)]
    hi = [max(p[i] for p in positions) for i in range(3)]
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": nbytes, "target": 34962}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3", "min": lo, "max": hi}]
    attrs = {"POSITION": 0}
    if normals:
        views.append({"buffer": 0, "byteOffset": nbytes, "byteLength": ibytes - nbytes, "target": 34962})
        accessors.append({"bufferView": 1, "componentType": 5126, "count": len(normals), "type": "VEC3"})
        attrs["NORMAL"] = 1
    views.append({"buffer": 0, "byteOffset": ibytes, "byteLength": 2 * len(indices), "target": 34963})
    accessors.append({"bufferView": len(views) - 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"})
    doc = {
        "asset": {"version": "2.0", "generator": "lightwarp make_hard_surface_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attrs, "indices": len(accessors) - 1}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
    }
    extra(doc)
    open(OUT + name, "w").write(json.dumps(doc, indent=1) + "\n")


def box():
    positions, normals, indices = [], [], []
    for quad, n in CUBE_Q:
        base = len(positions)
        positions += [CUBE_V[i] for i in quad]
        normals += [n] * 4
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]

    def deviations(doc):
        # A Y-up to Z-up style node matrix (a quarter turn about x), as converters write.
        doc["nodes"] = [{"children": [1], "matrix": [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1]},
                        {"mesh": 0, "camera": 0, "skin": 0}]
        doc["cameras"] = [{"perspective": {"yfov": 0.66, "znear": 0.01, "aspectRatio": 1.5}}]  # no "type"
        doc["skins"] = [{"joints": [0]}]
        doc["animations"] = [{"samplers": [{"input": 99, "output": 98}]}]  # no channels, bad accessors
        doc["textures"] = [{"source": 0}]
        doc["images"] = [{"uri": "no-such-texture.png"}]
        doc["materials"] = [{"name": "paint",
                             "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.1, 1.0], "metallicFactor": 0.0},
                             "normalTexture": {"index": 0},
                             "extensions": {"VENDOR_made_up": {"gloss": 2}}}]
        doc["meshes"][0]["primitives"][0]["material"] = 0
        doc["extensionsUsed"] = ["VENDOR_made_up"]
        doc["scenes"] = [{"nodes": [0]}]
    gltf("box.gltf", positions, normals, indices, deviations)


def triangle():
    gltf("triangle.gltf", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [0, 1, 2], lambda d: None)


if __name__ == "__main__":
    cube()
    cone()
    square()
    bracket()
    box()
    triangle()
