"""Prints the RGB complex index (eta, k) Mitsuba 3's RGB variants give each
of its named conductors (`<string name="material" value="Au"/>`), as the
rows of CONDUCTORS in src/scene/mitsuba.rs. Mitsuba computes them from its
spectral tables (data/ior/*.spd) when it loads the scene; this asks it.

    pip install mitsuba && python3 benches/mitsuba/conductors.py
"""
import os

import mitsuba as mi

mi.set_variant("scalar_rgb")
folder = os.path.join(os.path.dirname(mi.__file__), "data", "ior")
names = sorted({f[: -len(".eta.spd")] for f in os.listdir(folder) if f.endswith(".eta.spd")})


def rgb(v):
    return "[" + ", ".join(f"{x:.6}" if x != 0 else "0.0" for x in v) + "]"


for name in names:
    params = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
    print(f'    ("{name}", {rgb(params["eta.value"])}, {rgb(params["k.value"])}),')
