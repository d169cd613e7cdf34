"""Writes Mitsuba 3's `mi.cornell_box()` as a Mitsuba XML scene
(scenes/mitsuba/cornell-box.xml): the same dictionary, plugin by plugin
(Mitsuba 3.9 has no XML writer), then loads the file back in Mitsuba to
check it parses. Run from the repository root:

    pip install mitsuba && python3 benches/mitsuba/cornell_box_xml.py
"""
import mitsuba as mi

mi.set_variant("scalar_rgb")
d = mi.cornell_box()


def matrix(t):
    a = t.matrix
    return " ".join(f"{float(a[r][c]):.9g}" for r in range(4) for c in range(4))


s = d["sensor"]
out = [
    '<?xml version="1.0"?>',
    f"<!-- Mitsuba 3's mi.cornell_box() (mitsuba {mi.__version__}) written as XML by benches/mitsuba/cornell_box_xml.py: the same dictionary, plugin by plugin. -->",
    '<scene version="3.0.0">',
    '    <sensor type="perspective">',
    f'        <float name="fov" value="{s["fov"]}"/>',
    f'        <string name="fov_axis" value="{s["fov_axis"]}"/>',
    f'        <float name="near_clip" value="{s["near_clip"]}"/>',
    f'        <float name="far_clip" value="{s["far_clip"]}"/>',
    f'        <transform name="to_world"><matrix value="{matrix(s["to_world"])}"/></transform>',
    f'        <sampler type="independent"><integer name="sample_count" value="{s["sampler"]["sample_count"]}"/></sampler>',
    f'        <film type="hdrfilm"><integer name="width" value="{s["film"]["width"]}"/><integer name="height" value="{s["film"]["height"]}"/><rfilter type="gaussian"/></film>',
    "    </sensor>",
    f'    <integrator type="path"><integer name="max_depth" value="{d["integrator"]["max_depth"]}"/></integrator>',
]
for name in ["white", "green", "red"]:
    v = d[name]["reflectance"]["value"]
    out.append(f'    <bsdf type="diffuse" id="{name}"><rgb name="reflectance" value="{v[0]}, {v[1]}, {v[2]}"/></bsdf>')
for name in ["light", "floor", "ceiling", "back", "green-wall", "red-wall", "small-box", "large-box"]:
    sh = d[name]
    out.append(f'    <shape type="{sh["type"]}" id="{name}">')
    out.append(f'        <transform name="to_world"><matrix value="{matrix(sh["to_world"])}"/></transform>')
    out.append(f'        <ref id="{sh["bsdf"]["id"]}"/>')
    if "emitter" in sh:
        v = sh["emitter"]["radiance"]["value"]
        out.append(f'        <emitter type="area"><rgb name="radiance" value="{v[0]}, {v[1]}, {v[2]}"/></emitter>')
    out.append("    </shape>")
out.append("</scene>")
path = "scenes/mitsuba/cornell-box.xml"
with open(path, "w") as f:
    f.write("\n".join(out) + "\n")
scene = mi.load_file(path)
print(path, "read back by Mitsuba:", len(scene.emitters()), "emitter")
