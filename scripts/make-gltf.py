#!/usr/bin/env python3
"""Writes scenes/gltf/shelf.gltf (CC0, made here): a glTF 2.0 scene in one
file (its buffer a base64 data URI) for caustica's glTF import: a floor, a
brass cube, a glass sphere (an icosphere), a plastic cube placed twice by
two nodes sharing one mesh, an emissive panel, a point light
(KHR_lights_punctual) and a camera.

    python3 scripts/make-gltf.py
"""
import base64
import json
import math
import pathlib
import struct

blob = bytearray()
views, accessors, meshes = [], [], []


def add(data, fmt, count, kind, target=None, minmax=None):
    while len(blob) % 4:
        blob.append(0)
    offset = len(blob)
    blob.extend(struct.pack("<" + fmt * (len(data)), *data))
    views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob) - offset})
    a = {"bufferView": len(views) - 1, "componentType": 5126 if fmt == "f" else 5125, "count": count, "type": kind}
    if minmax:
        a["min"], a["max"] = minmax
    accessors.append(a)
    return len(accessors) - 1


def mesh(positions, normals, indices, material):
    flat = [c for p in positions for c in p]
    lo = [min(p[i] for p in positions) for i in range(3)]
    hi = [max(p[i] for p in positions) for i in range(3)]
    prim = {
        "attributes": {
            "POSITION": add(flat, "f", len(positions), "VEC3", minmax=(lo, hi)),
            "NORMAL": add([c for n in normals for c in n], "f", len(normals), "VEC3"),
        },
        "indices": add(indices, "I", len(indices), "SCALAR"),
        "material": material,
    }
    meshes.append({"primitives": [prim]})
    return len(meshes) - 1


def cube():
    p, n, i = [], [], []
    for axis in range(3):
        for sign in (-1, 1):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            base = len(p)
            corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            if sign < 0:
                corners.reverse()
            for a, b in corners:
                q = [0.0, 0.0, 0.0]
                q[axis], q[u], q[v] = sign, a, b
                p.append(q)
                m = [0.0, 0.0, 0.0]
                m[axis] = sign
                n.append(m)
            i += [base, base + 1, base + 2, base, base + 2, base + 3]
    return p, n, i


def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [tuple(c / math.sqrt(sum(x * x for x in v)) for c in v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
             (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
             (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        cache, out = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = [(x + y) / 2 for x, y in zip(verts[a], verts[b])]
                l = math.sqrt(sum(x * x for x in m))
                verts.append(tuple(x / l for x in m))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    return [list(v) for v in verts], [list(v) for v in verts], [i for f in faces for i in f]


materials = [
    {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.65, 1], "metallicFactor": 0, "roughnessFactor": 1}},
    {"name": "brass", "pbrMetallicRoughness": {"baseColorFactor": [0.91, 0.67, 0.3, 1], "metallicFactor": 1, "roughnessFactor": 0.35}},
    {"name": "glass", "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0},
     "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1}, "KHR_materials_ior": {"ior": 1.5}}},
    {"name": "red plastic", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.1, 0.08, 1], "metallicFactor": 0, "roughnessFactor": 0.3}},
    {"name": "panel", "emissiveFactor": [1, 0.9, 0.8], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 6}},
     "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0}},
]
quad = ([[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], [[0, 1, 0]] * 4, [0, 1, 2, 0, 2, 3])
floor = mesh(*quad, 0)
brass = mesh(*cube(), 1)
glass = mesh(*icosphere(3), 2)
plastic = mesh(*cube(), 3)
panel = mesh(*quad, 4)
s = math.sqrt(0.5)
nodes = [
    {"name": "floor", "mesh": floor, "scale": [6, 1, 6]},
    {"name": "brass cube", "mesh": brass, "translation": [-1.4, 0.5, 0], "scale": [0.5, 0.5, 0.5], "rotation": [0, 0.38268, 0, 0.92388]},
    {"name": "glass sphere", "mesh": glass, "translation": [0, 0.6, 0.6], "scale": [0.6, 0.6, 0.6]},
    {"name": "shelf", "translation": [1.4, 0, -0.2], "children": [5, 6]},
    {"name": "lamp", "mesh": panel, "translation": [0, 3, 0], "rotation": [1, 0, 0, 0], "scale": [0.8, 1, 0.8]},
    {"name": "red cube low", "mesh": plastic, "translation": [0, 0.3, 0], "scale": [0.3, 0.3, 0.3]},
    {"name": "red cube high", "mesh": plastic, "translation": [0, 0.9, 0], "scale": [0.3, 0.3, 0.3], "rotation": [0, s, 0, s]},
    {"name": "camera", "camera": 0, "translation": [0, 1.6, 5.5], "rotation": [-0.0998, 0, 0, 0.995]},
    {"name": "fill light", "translation": [-3, 4, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
]
doc = {
    "asset": {"version": "2.0", "generator": "caustica scripts/make-gltf.py", "copyright": "CC0"},
    "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior"],
    "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1, 0.95, 0.9], "intensity": 8}]}},
    "scene": 0,
    "scenes": [{"nodes": [0, 1, 2, 3, 4, 7, 8]}],
    "nodes": nodes,
    "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "aspectRatio": 1.5, "znear": 0.05}}],
    "materials": materials,
    "meshes": meshes,
    "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    "bufferViews": views,
    "accessors": accessors,
}
out = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "gltf" / "shelf.gltf"
out.write_text(json.dumps(doc, indent=1) + "\n")
print(out, len(blob), "bytes of buffer")
