#!/usr/bin/env python3
"""Four different 871k-triangle meshes for the four-dragon scene
(scenes/four-dragons.toml, issue 12): the Stanford dragon
(scenes/meshes/dragon-871k.obj, fetched as README.md says) with every
vertex moved by its own seeded noise, up to 0.01% of the dragon's size (a tenth of an edge), so no
two files, and no two meshes, are alike (none can be instanced or
deduplicated). Writes scenes/meshes/dragon-871k-{1,2,3,4}.obj.

    python3 scripts/make-dragons.py
"""
import pathlib

import numpy as np

meshes = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "meshes"
source = meshes / "dragon-871k.obj"
lines = source.read_text().splitlines()
vertices = np.array([[float(x) for x in l.split()[1:4]] for l in lines if l.startswith("v ")])
faces = [l for l in lines if l.startswith("f ")]
size = float(np.linalg.norm(vertices.max(0) - vertices.min(0)))
for k in range(1, 5):
    rng = np.random.default_rng(k)
    moved = vertices + rng.uniform(-1.0, 1.0, vertices.shape) * (0.0001 * size)
    out = meshes / f"dragon-871k-{k}.obj"
    with out.open("w") as f:
        f.write(f"# {source.name} with each vertex moved by seeded noise (seed {k}, up to 0.01% of its size): scripts/make-dragons.py\n")
        np.savetxt(f, moved, fmt="v %.7g %.7g %.7g")
        f.write("\n".join(faces))
        f.write("\n")
    print(out, len(moved), "vertices", len(faces), "faces")
