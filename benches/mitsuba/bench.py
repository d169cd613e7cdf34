"""Samples per second of Mitsuba 3 on a caustica scene, for the peer column
of BENCHMARKS.md. Renders once to warm up (JIT compilation for llvm_ad_rgb,
scene building), then times `repeat` renders and reports median and best.

    python3 benches/mitsuba/bench.py scenes/fig7.toml --variant scalar_rgb --spp 32
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from caustica_to_mitsuba import load  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("--variant", default="scalar_rgb")
ap.add_argument("--spp", type=int, default=32)
ap.add_argument("--width", type=int, default=512)
ap.add_argument("--height", type=int, default=512)
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--max-bounces", type=int)
a = ap.parse_args()

import mitsuba as mi  # noqa: E402

mi.set_variant(a.variant)
scene = mi.load_dict(load(a.scene, a.width, a.height, a.spp, a.max_bounces))
img = mi.render(scene, seed=0)
if hasattr(img, "numpy"):
    img.numpy()  # force evaluation of a JIT variant
rates = []
for i in range(a.repeat):
    start = time.perf_counter()
    img = mi.render(scene, seed=i + 1)
    if hasattr(img, "numpy"):
        img.numpy()
    rates.append(a.width * a.height * a.spp / (time.perf_counter() - start))
print(
    f"{a.scene}: {a.width}x{a.height} {a.spp} spp, max_bounces {a.max_bounces}, Mitsuba {mi.__version__} {a.variant}: "
    f"median {statistics.median(rates) / 1e6:.3f} Msamples/s, best {max(rates) / 1e6:.3f} Msamples/s over {a.repeat} runs"
)
