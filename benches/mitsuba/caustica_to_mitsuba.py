"""Build a Mitsuba 3 scene from a caustica TOML scene file (the subset
caustica renders: spheres, diffuse/mirror/glass, point lights, area lights
(emission), a uniform background, a pinhole or thin-lens camera).

Conventions matched (see README "Comparing with Mitsuba 3"):
- camera: perspective, fov_axis='y', look_at with the same up vector;
- film: hdrfilm, box reconstruction filter (Mitsuba's default is gaussian);
- point light: intensity = P / (4π) (caustica takes power in watts);
- directional light: `directional` with the same direction and irradiance;
- diffuse: Mitsuba's diffuse is one-sided, caustica's two-sided: identical
  for surfaces seen from outside, as in every scene compared here;
- mirror: conductor with material 'none' (reflectance 1) times the albedo;
- glass: dielectric int_ior = ior, ext_ior = exterior_ior (default 1), thindielectric
  when thin; caustica's 'schlick' and
  'none' Fresnel modes have no Mitsuba counterpart and are rejected; alpha > 0:
  roughdielectric (GGX, sample_visible);
- conductor: conductor / roughconductor with eta, k (absent: material 'none'), albedo as
  specular_reflectance;
- plastic: plastic / roughplastic, nonlinear = false, albedo as diffuse_reflectance,
  int_ior = ior (default 1.49), ext_ior = exterior_ior (default 1);
- environment: envmap with the same file, scale and rotation (x, then y, then z);
- path integrator, max_depth = max_bounces + 1 (-1 when unbounded), rr_depth 5;
- emission: an `area` emitter of that radiance on the shape (one-sided, as
  caustica's default; two-sided emitters are refused), MTL `Ke` too;
- thin lens: `thinlens` with aperture_radius = aperture, the same focus_distance;
- meshes: Mitsuba's obj/ply shapes with the same scale, rotate (x, then y,
  then z) and translate, face normals unless smooth, diffuse made two-sided.
"""
import math
import os
import sys
import tomllib


def load(path, width=None, height=None, spp=None, max_bounces=None):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    cam = s["camera"]
    film = s.get("film", {})
    render = s.get("render", {})
    w = width or film.get("width", 512)
    h = height or film.get("height", 512)
    max_bounces = render.get("max_bounces") if max_bounces is None else max_bounces
    if not render.get("indirect", True) or not render.get("shadows", True):
        raise SystemExit(f"{path}: indirect/shadows switches have no Mitsuba equivalent")
    if render.get("filter", "box") != "box":
        raise SystemExit(f"{path}: only the box filter is compared")

    import mitsuba as mi

    T = mi.ScalarTransform4f
    sensor_type = "perspective"
    lens = {}
    if cam.get("aperture", 0) > 0:
        sensor_type = "thinlens"
        d = [cam["look_at"][k] - cam["position"][k] for k in range(3)]
        lens = {
            "aperture_radius": float(cam["aperture"]),
            "focus_distance": float(cam.get("focus_distance", math.sqrt(sum(c * c for c in d)))),
        }
    scene = {
        "type": "scene",
        "integrator": {
            "type": "path",
            "max_depth": -1 if max_bounces is None else max_bounces + 1,
            "rr_depth": 5,
        },
        "sensor": {
            "type": sensor_type,
            **lens,
            "fov_axis": "y",
            "fov": float(cam.get("vfov", 60)),
            "to_world": T().look_at(
                origin=cam["position"], target=cam["look_at"], up=cam.get("up", [0, 1, 0])
            ),
            "film": {
                "type": "hdrfilm",
                "width": w,
                "height": h,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": spp or render.get("spp", 64)},
        },
    }
    if "crop" in film and not (width or height):
        # The window of the whole film (a size given here replaces the
        # film and drops the crop, as caustica's --width/--height do).
        x, y, cw, ch = film["crop"]
        scene["sensor"]["film"].update(crop_offset_x=x, crop_offset_y=y, crop_width=cw, crop_height=ch)
    bg = render.get("background", [0, 0, 0])
    env = s.get("environment")
    if env:
        rx, ry, rz = env.get("rotate", [0, 0, 0])
        scene["environment"] = {
            "type": "envmap",
            "filename": os.path.join(os.path.dirname(os.path.abspath(path)), env["file"]),
            "scale": float(env.get("scale", 1.0)),
            "to_world": T().rotate([0, 0, 1], rz) @ T().rotate([0, 1, 0], ry) @ T().rotate([1, 0, 0], rx),
        }
    elif any(c > 0 for c in bg):
        scene["background"] = {"type": "constant", "radiance": {"type": "rgb", "value": bg}}

    bsdfs, emitters = {}, {}
    one_sided = {m["name"] for m in s.get("material", []) if m.get("one_sided", False)}
    for m in s.get("material", []):
        if any(c > 0 for c in m.get("emission", [0, 0, 0])):
            if m.get("two_sided", False):
                raise SystemExit(f"{path}: two-sided emitters have no Mitsuba equivalent")
            emitters[m["name"]] = {"type": "area", "radiance": {"type": "rgb", "value": m["emission"]}}
        albedo = m.get("albedo", {"diffuse": [0.8] * 3, "plastic": [0.5] * 3}.get(m["type"], [1.0] * 3))
        if any(c != 1 for c in m.get("albedo_scale", [1, 1, 1])):
            raise SystemExit(f"{path}: material {m['name']}: a scaled texture (albedo_scale) has no Mitsuba bitmap equivalent")
        alpha = float(m.get("alpha", 0.0))
        # An albedo texture: Mitsuba's bitmap (sRGB, bilinear or nearest,
        # repeat) or checkerboard, as ours. caustica's uv_transform acts on
        # uvs with v up, Mitsuba's to_uv on v from the image's top: the map
        # conjugated by (u, v) -> (u, 1 - v), the importer's inverse.
        if isinstance(albedo, str):
            colour = {"type": "bitmap", "filename": os.path.join(os.path.dirname(os.path.abspath(path)), albedo)}
            if m.get("texture_filter", "bilinear") == "nearest":
                colour["filter_type"] = "nearest"
            colour["wrap_mode"] = m.get("texture_wrap", "repeat")
            colour["raw"] = bool(m.get("texture_linear", False))
        elif isinstance(albedo, dict):
            c0, c1 = albedo["checkerboard"]
            colour = {"type": "checkerboard", "color0": {"type": "rgb", "value": c0}, "color1": {"type": "rgb", "value": c1}}
        else:
            colour = {"type": "rgb", "value": albedo}
        if "uv_transform" in m:
            (a, b, c), (d, e, f) = m["uv_transform"]
            colour["to_uv"] = T([[a, -b, 0, b + c], [-d, e, 0, 1 - e - f], [0, 0, 1, 0], [0, 0, 0, 1]])
        rough = {"distribution": m.get("distribution", "ggx"), "alpha": alpha, "sample_visible": True} if alpha > 0 else {}
        if m["type"] == "diffuse":
            bsdfs[m["name"]] = {"type": "diffuse", "reflectance": colour}
        elif m["type"] == "mirror":
            bsdfs[m["name"]] = {
                "type": "conductor",
                "material": "none",
                "specular_reflectance": colour,
            }
        elif m["type"] == "glass":
            if m.get("fresnel", "exact") != "exact":
                raise SystemExit(f"{path}: Fresnel mode {m['fresnel']} has no Mitsuba equivalent")
            bsdfs[m["name"]] = {
                "type": "thindielectric" if m.get("thin", False) else "roughdielectric" if alpha > 0 else "dielectric",
                **rough,
                "int_ior": float(m.get("ior", 1.5)),
                "ext_ior": float(m.get("exterior_ior", 1.0)),
                "specular_reflectance": colour,
                "specular_transmittance": colour,
            }
        elif m["type"] == "conductor":
            if m.get("energy_compensation", False):
                raise SystemExit(f"{path}: energy_compensation has no Mitsuba equivalent")
            index = {"material": "none"}
            if "eta" in m or "k" in m:
                index = {
                    "eta": {"type": "rgb", "value": m.get("eta", [1.0] * 3)},
                    "k": {"type": "rgb", "value": m.get("k", [0.0] * 3)},
                }
            bsdfs[m["name"]] = {
                "type": "roughconductor" if alpha > 0 else "conductor",
                **rough,
                **index,
                "specular_reflectance": colour,
            }
        elif m["type"] == "plastic":
            bsdfs[m["name"]] = {
                "type": "roughplastic" if alpha > 0 else "plastic",
                **rough,
                "int_ior": float(m.get("ior", 1.49)),
                "ext_ior": float(m.get("exterior_ior", 1.0)),
                "nonlinear": False,
                "diffuse_reflectance": colour,
            }
    for i, sp in enumerate(s.get("sphere", [])):
        scene[f"sphere{i}"] = {
            "type": "sphere",
            "center": sp["center"],
            "radius": float(sp["radius"]),
            "bsdf": bsdfs[sp["material"]],
        }
        if sp["material"] in emitters:
            scene[f"sphere{i}"]["emitter"] = emitters[sp["material"]]
    base = os.path.dirname(os.path.abspath(path))
    meshes = []
    for i, m in enumerate(s.get("mesh", [])):
        if "material" in m:
            meshes.append(m)
            continue
        # Mitsuba's OBJ loader ignores MTL files: split the OBJ by usemtl
        # into one file per material, each with that material's Kd.
        for name, (obj, kd, ke) in split_by_material(os.path.join(base, m["file"])).items():
            bsdfs[f"mtl:{name}"] = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [min(c, 1.0) for c in kd]}}
            if ke and any(c > 0 for c in ke):
                emitters[f"mtl:{name}"] = {"type": "area", "radiance": {"type": "rgb", "value": ke}}
            meshes.append(dict(m, file=obj, material=f"mtl:{name}"))
    for i, m in enumerate(meshes):
        scale = m.get("scale", 1.0)
        scale = [scale] * 3 if isinstance(scale, (int, float)) else scale
        rx, ry, rz = m.get("rotate", [0, 0, 0])
        to_world = (
            T().translate(m.get("translate", [0, 0, 0]))
            @ T().rotate([0, 0, 1], rz)
            @ T().rotate([0, 1, 0], ry)
            @ T().rotate([1, 0, 0], rx)
            @ T().scale(scale)
        )
        filename = m["file"] if os.path.isabs(m["file"]) else os.path.join(base, m["file"])
        # Mitsuba flips an OBJ's v as it reads it and takes a PLY's as it
        # is (from the image's top); caustica counts both from the bottom
        # unless flip_v. A textured mesh whose reading would differ is refused.
        textured = isinstance(next((x.get("albedo") for x in s.get("material", []) if x["name"] == m.get("material")), None), (str, dict))
        if textured and filename.lower().endswith(".ply") != bool(m.get("flip_v", False)):
            raise SystemExit(f"{path}: mesh {i}: a textured mesh's v would read differently in Mitsuba (flip_v is {m.get('flip_v', False)})")
        scene[f"mesh{i}"] = {
            "type": "ply" if filename.lower().endswith(".ply") else "obj",
            "filename": filename,
            "to_world": to_world,
            "face_normals": not m.get("smooth", False),
            # caustica's diffuse shades both sides alike (OBJ winding is
            # mixed) unless it is one_sided, as Mitsuba's is.
            "bsdf": {"type": "twosided", "bsdf": bsdfs[m["material"]]}
            if bsdfs[m["material"]]["type"] == "diffuse" and m["material"] not in one_sided
            else bsdfs[m["material"]],
        }
        if m["material"] in emitters:
            scene[f"mesh{i}"]["emitter"] = emitters[m["material"]]
    for i, l in enumerate(s.get("light", [])):
        if l.get("type") == "directional":
            e = l["irradiance"]
            scene[f"light{i}"] = {
                "type": "directional",
                "direction": l["direction"],
                "irradiance": {"type": "rgb", "value": [e] * 3 if isinstance(e, (int, float)) else e},
            }
            continue
        if "intensity" in l:
            v = l["intensity"]
            intensity = [v] * 3 if isinstance(v, (int, float)) else v
        else:
            p = l["power"]
            p = [p] * 3 if isinstance(p, (int, float)) else p
            intensity = [c / (4 * math.pi) for c in p]
        scene[f"light{i}"] = {
            "type": "point",
            "position": l["position"],
            "intensity": {"type": "rgb", "value": intensity},
        }
        if l.get("type") == "spot":
            if l.get("falloff", "angle") != "angle":
                raise SystemExit(f"{path}: light {i}: Mitsuba's spot falls off linearly in angle only")
            cutoff = l.get("cutoff", 20.0)
            scene[f"light{i}"] = {
                "type": "spot",
                "to_world": T().look_at(origin=l["position"], target=l["look_at"], up=pick_up(l["position"], l["look_at"])),
                "intensity": {"type": "rgb", "value": intensity},
                "cutoff_angle": cutoff,
                "beam_width": l.get("beam_width", 0.75 * cutoff),
            }
    return scene


def pick_up(origin, target):
    """An up vector not parallel to the spot's axis (its roll is moot)."""
    d = [t - o for t, o in zip(target, origin)]
    return [1, 0, 0] if abs(d[1]) > 0.9 * math.sqrt(sum(x * x for x in d)) else [0, 1, 0]


def split_by_material(obj_path):
    """Splits a plain OBJ (v/vt/vn/f lines) by usemtl: {name: (path, Kd, Ke)}."""
    import tempfile

    folder = os.path.dirname(obj_path)
    kd, ke, current_mtl = {}, {}, None
    verts, groups, current = [], {}, None
    for line in open(obj_path):
        w = line.split()
        if not w:
            continue
        if w[0] == "mtllib":
            for l in open(os.path.join(folder, w[1])):
                x = l.split()
                if x and x[0] == "newmtl":
                    current_mtl = x[1]
                elif x and x[0] == "Kd":
                    kd[current_mtl] = [float(c) for c in x[1:4]]
                elif x and x[0] == "Ke":
                    ke[current_mtl] = [float(c) for c in x[1:4]]
        elif w[0] in ("v", "vt", "vn"):
            verts.append(line)
        elif w[0] == "usemtl":
            current = w[1]
        elif w[0] == "f":
            groups.setdefault(current, []).append(line)
    out = {}
    tmp = tempfile.mkdtemp(prefix="caustica-mtl-")
    for name, faces in groups.items():
        p = os.path.join(tmp, f"{name}.obj")
        with open(p, "w") as f:
            f.writelines(verts + faces)
        out[name] = (p, kd.get(name, [0.8] * 3), ke.get(name))
    return out


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="render a caustica scene with Mitsuba 3 to EXR")
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--spp", type=int)
    ap.add_argument("--variant", default="scalar_rgb")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-bounces", type=int)
    a = ap.parse_args()
    import mitsuba as mi

    mi.set_variant(a.variant)
    scene = mi.load_dict(load(a.scene, a.width, a.height, a.spp, a.max_bounces))
    img = mi.render(scene, seed=a.seed)
    mi.Bitmap(img).write(a.output)
    print(f"wrote {a.output}", file=sys.stderr)
