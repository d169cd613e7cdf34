"""Is there a bias between caustica and Mitsuba 3 on a scene, above the noise?

Each renderer renders the scene as two independent halves (caustica
`render --seed 1` and `--seed 2`; Mitsuba llvm_ad_rgb seeds 1000001 and
2000002), each at --spp. Half the squared difference of a renderer's two
halves, over four, is the variance of their mean; the squared difference of
the two renderers' means is, without bias, the sum of the two variances in
expectation. Printed: that ratio over the image (plain, and with each
pixel weighted by 1 / (ref² + 0.01·mean(ref)²), as relMSE weighs it), over
an optional crop, and each channel's mean of caustica over Mitsuba's. A
ratio near 1 means nothing but noise separates the renderers (its spread
is some 5-15% with fireflies about); session 16 and 17 of BENCHMARKS.md
read their bias tables off this.

    python3 benches/mitsuba/bias.py scenes/fig10.toml --size 64 --spp 8192 --crop 16 46 16 48
    python3 benches/mitsuba/bias.py tests/reference/mitsuba-plugins.xml --spp 1024

A TOML scene goes to Mitsuba through caustica_to_mitsuba.load at
--size x --size (or --width x --height); an XML scene is Mitsuba's own file,
rendered at its own film by both (caustica reads it with its importer).
Needs target/release/caustica and, for llvm_ad_rgb, DRJIT_LIBLLVM_PATH.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("--spp", type=int, required=True, help="samples per pixel of each half")
ap.add_argument("--size", type=int, default=64)
ap.add_argument("--width", type=int)
ap.add_argument("--height", type=int)
ap.add_argument("--crop", type=int, nargs=4, metavar=("ROW0", "ROW1", "COL0", "COL1"))
ap.add_argument("--caustica", default=os.path.join(ROOT, "target", "release", "caustica"))
args = ap.parse_args()

import mitsuba as mi  # noqa: E402

mi.set_variant("llvm_ad_rgb")
xml = args.scene.lower().endswith(".xml")
width, height = args.width or args.size, args.height or args.size
if xml:
    scene = mi.load_file(args.scene, spp=args.spp)
else:
    from caustica_to_mitsuba import load  # noqa: E402

    scene = mi.load_dict(load(args.scene, width, height, args.spp))

out = tempfile.mkdtemp(prefix="caustica-bias-")
halves = {}
for k, seed in ((1, 1_000_001), (2, 2_000_002)):
    halves[f"m{k}"] = np.array(mi.render(scene, spp=args.spp, seed=seed)).astype(np.float64)[:, :, :3]
    path = os.path.join(out, f"c{k}.exr")
    size = [] if xml else ["--width", str(width), "--height", str(height)]
    subprocess.run(
        [args.caustica, "render", args.scene, "--spp", str(args.spp), "--seed", str(k), "-o", path, *size],
        check=True,
    )
    halves[f"c{k}"] = np.array(mi.Bitmap(path)).astype(np.float64)[:, :, :3]


def report(name, c1, c2, m1, m2):
    c, m = (c1 + c2) / 2, (m1 + m2) / 2
    noise = (c1 - c2) ** 2 / 4 + (m1 - m2) ** 2 / 4
    d2 = (c - m) ** 2
    weight = 1.0 / (m**2 + 1e-2 * m.mean() ** 2)
    print(
        f"{name}: difference / noise {d2.mean() / noise.mean():.3f} "
        f"(weighted by pixel {(d2 * weight).mean() / (noise * weight).mean():.3f}); "
        f"mean caustica / Mitsuba per channel {np.round(c.mean(axis=(0, 1)) / m.mean(axis=(0, 1)), 4)}"
    )


h = halves
report("image", h["c1"], h["c2"], h["m1"], h["m2"])
if args.crop:
    r0, r1, c0, c1 = args.crop
    report(f"crop rows {r0}-{r1 - 1}, columns {c0}-{c1 - 1}", *(h[k][r0:r1, c0:c1] for k in ("c1", "c2", "m1", "m2")))
