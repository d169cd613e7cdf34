"""Writes Mitsuba 3's `mi.cornell_box()` as OBJ + MTL for caustica: the room
with its light (scenes/meshes/cornell-mitsuba-room.obj) and the two boxes
(cornell-mitsuba-boxes.obj), one MTL (cornell-mitsuba.mtl). Every rectangle and cube through
its own to_world, corners counter-clockwise seen from the side its normal
points to (caustica's front), materials with Mitsuba's reflectances (Kd) and
the light's radiance (Ke). Run from the repository root:

    pip install mitsuba && python3 benches/mitsuba/export_cornell.py
"""
import os

import mitsuba as mi

mi.set_variant("scalar_rgb")
scene = mi.cornell_box()
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = os.path.join(ROOT, "scenes", "meshes", "cornell-mitsuba")

# Mitsuba's rectangle: z = 0, x and y in [-1, 1], normal +z.
RECT = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]


def cube_faces():
    """The unit cube [-1, 1]^3 as six outward rectangles."""
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            corners = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0, 0, 0]
                p[axis] = sign
                p[u] = a
                p[v] = b
                corners.append(tuple(p))
            # (u, v, axis) is right-handed: counter-clockwise about +axis;
            # flip for the -axis face.
            faces.append(corners if sign > 0 else corners[::-1])
    return faces


def bsdf_name(shape):
    return shape["bsdf"]["id"]


mtl = []
for part, names in (("room", ["floor", "ceiling", "back", "green-wall", "red-wall", "light"]), ("boxes", ["small-box", "large-box"])):
    lines = ["# Mitsuba 3's cornell_box(), written by benches/mitsuba/export_cornell.py", "mtllib cornell-mitsuba.mtl"]
    count = 0
    for name in names:
        shape = scene[name]
        m = shape["to_world"]
        faces = [RECT] if shape["type"] == "rectangle" else cube_faces()
        material = "light" if "emitter" in shape else bsdf_name(shape)
        lines.append(f"o {name}")
        lines.append(f"usemtl {material}")
        for face in faces:
            for p in face:
                q = m @ mi.ScalarPoint3f(*p)
                lines.append(f"v {q[0]:.9g} {q[1]:.9g} {q[2]:.9g}")
            lines.append(f"f {count + 1} {count + 2} {count + 3} {count + 4}")
            count += 4
    open(f"{out}-{part}.obj", "w").write("\n".join(lines) + "\n")
    print(f"wrote {out}-{part}.obj ({count} vertices)")
for name in ["white", "red", "green"]:
    r = scene[name]["reflectance"]["value"]
    mtl += [f"newmtl {name}", f"Kd {r[0]:.9g} {r[1]:.9g} {r[2]:.9g}", ""]
e = scene["light"]["emitter"]["radiance"]["value"]
w = scene["white"]["reflectance"]["value"]
mtl += ["newmtl light", f"Kd {w[0]:.9g} {w[1]:.9g} {w[2]:.9g}", f"Ke {e[0]:.9g} {e[1]:.9g} {e[2]:.9g}", ""]
open(out + ".mtl", "w").write("# Mitsuba 3's cornell_box() materials (diffuse reflectance, area light radiance)\n" + "\n".join(mtl))
print(f"wrote {out}.mtl")
