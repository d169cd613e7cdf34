"""Load time of a large Mitsuba scene (issue 14): writes the 871k dragon as
a binary PLY (scenes/meshes/dragon-871k.ply, not committed) and
scenes/mitsuba/dragon.xml placing it in a small room, then times Mitsuba 3
loading it (`mi.load_file`, scalar_rgb and llvm_ad_rgb: parsing, the PLY,
its acceleration structure) against caustica (`caustica convert`: XML and
PLY read and checked; `caustica bench-rays --rays 1 --repeat 1`: the same
plus the BVH build), each as whole processes, best of three. Run from the
repository root after fetching the dragon (README):

    python3 benches/mitsuba/dragon_xml.py
"""
import os
import pathlib
import struct
import subprocess
import sys
import time

import numpy as np

root = pathlib.Path(__file__).resolve().parent.parent.parent
obj = root / "scenes/meshes/dragon-871k.obj"
ply = root / "scenes/meshes/dragon-871k.ply"
xml = root / "scenes/mitsuba/dragon.xml"
if not ply.exists():
    lines = obj.read_text().splitlines()
    v = np.array([[float(x) for x in l.split()[1:4]] for l in lines if l.startswith("v ")], dtype="<f4")
    f = np.array([[int(x.split("/")[0]) - 1 for x in l.split()[1:4]] for l in lines if l.startswith("f ")], dtype="<i4")
    with ply.open("wb") as out:
        out.write(
            f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n".encode()
        )
        out.write(v.tobytes())
        rows = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
        rows["n"], rows["i"] = 3, f
        out.write(rows.tobytes())
xml.write_text(f"""<scene version="3.0.0">
    <!-- The 871k Stanford dragon as a binary PLY (benches/mitsuba/dragon_xml.py; the mesh is not committed). -->
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.15, 0.6" target="0, 0.1, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/></film>
    </sensor>
    <bsdf type="diffuse" id="jade"><rgb name="reflectance" value="0.35, 0.7, 0.45"/></bsdf>
    <shape type="ply"><string name="filename" value="../meshes/dragon-871k.ply"/><ref id="jade"/></shape>
    <emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>
</scene>
""")


def best(cmd, n=3):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=root)
        times.append(time.perf_counter() - t)
    return min(times)


caustica = str(root / "target/release/caustica")
mitsuba = lambda variant: [sys.executable, "-c", f"import mitsuba as mi; mi.set_variant('{variant}'); mi.load_file('{xml}')"]
rows = [
    ("caustica convert (XML + PLY read, checked)", [caustica, "convert", str(xml), "-o", "/tmp/dragon-converted.toml"]),
    ("caustica bench-rays --rays 1 (+ BVH build, device)", [caustica, "bench-rays", str(xml), "--rays", "1", "--repeat", "1"]),
    ("Mitsuba 3 mi.load_file, scalar_rgb", mitsuba("scalar_rgb")),
    ("Mitsuba 3 mi.load_file, llvm_ad_rgb", mitsuba("llvm_ad_rgb")),
    ("python3 -c 'import mitsuba' (interpreter + module)", [sys.executable, "-c", "import mitsuba as mi; mi.set_variant('scalar_rgb')"]),
]
for name, cmd in rows:
    print(f"| {name} | {best(cmd):.2f} s |")
