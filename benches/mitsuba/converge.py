"""Error against wall time, caustica beside Mitsuba 3, measured in one run.

For each scene: Mitsuba 3 (llvm_ad_rgb) renders a reference as two
independent halves (different seeds); their difference estimates the
reference's own noise, which is subtracted from every measured relMSE
(E[relMSE(x, ref)] = relMSE(x) + relMSE(ref) for independent noise). Then
caustica (`caustica converge`, progressive) and each Mitsuba variant
(--variants, default scalar_rgb and llvm_ad_rgb; independent renders at 1, 2,
4, ... spp, each timed) record relMSE against that reference for --time
seconds each. Writes one combined log-log plot and prints markdown tables:
time to reach relMSE 1e-2 and 1e-3 per renderer and their ratio, render
only and as whole processes (each renderer's start-up, measured as a
process that loads the scene and renders 1 spp, added to its render time),
and the bias check (caustica's last relMSE against the reference-noise
level).

    python3 benches/mitsuba/converge.py --size 256 --time 20 --ref-spp 4096
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from caustica_to_mitsuba import load  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# fig6 is the seed's Whitted-style figure (direct light at diffuse surfaces
# only), which Mitsuba cannot express: it is compared with indirect light on.
SCENES = ["fig7", "fig6", "cornell-box", "fig10", "dragon", "cornell-area", "cornell-caustic"]

ap = argparse.ArgumentParser()
ap.add_argument("--scenes", nargs="*", default=SCENES)
ap.add_argument("--size", type=int, default=256)
ap.add_argument("--time", type=float, default=20.0)
ap.add_argument("--ref-spp", type=int, default=4096)
ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
ap.add_argument("--variants", nargs="*", default=["scalar_rgb", "llvm_ad_rgb"])
# Also caustica with adaptive sampling (`--adaptive`, src/adaptive.rs), as a
# renderer of its own in the tables; caustica's own rows stay uniform.
ap.add_argument("--adaptive", action="store_true")
# Another caustica binary (say, an earlier commit's build) in place of
# target/release/caustica.
ap.add_argument("--caustica", default=os.path.join(ROOT, "target", "release", "caustica"))
a = ap.parse_args()

import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402


def rel_mse(x, r):
    eps = max(1e-2 * r.mean() ** 2, np.finfo(np.float64).tiny)
    return float(((x - r) ** 2 / (r**2 + eps)).mean())


def render(scene, spp, seed):
    start = time.perf_counter()
    img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)[:, :, :3]
    return img, time.perf_counter() - start


def time_to(points, target):
    """Log-log interpolated time at which the error first falls to target."""
    for (t0, e0), (t1, e1) in zip(points, points[1:]):
        if e0 > target >= e1 and e1 > 0 and e0 > 0:
            f = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return points[0][0] if points and points[0][1] <= target else None


caustica = a.caustica
rows, curves, adaptive_rows = [], {}, {}
tmp = tempfile.mkdtemp(prefix="caustica-converge-")
for name in a.scenes:
    path = os.path.join(ROOT, "scenes", f"{name}.toml")
    if name == "fig6":
        text = open(path).read().replace("indirect = false", "indirect = true")
        path = os.path.join(ROOT, "scenes", "fig6-indirect.tmp.toml")
        open(path, "w").write(text)
    mi.set_variant("llvm_ad_rgb")
    scene = mi.load_dict(load(path, a.size, a.size, 1))
    render(scene, 1, 0)  # JIT warm-up
    half = a.ref_spp // 2
    r1, _ = render(scene, half, 1_000_001)
    r2, _ = render(scene, half, 2_000_002)
    ref = 0.5 * (r1 + r2)
    # Reference noise: the half-stream estimate of its own relMSE.
    eps = 1e-2 * ref.mean() ** 2
    ref_noise = float((0.25 * (r1 - r2) ** 2 / (np.maximum(r1 * r2, 0) + eps)).mean())
    ref_path = os.path.join(tmp, f"{name}-ref.exr")
    mi.Bitmap(ref.astype(np.float32)).write(ref_path)

    # Start-up of a whole process: load, build, compile, render 1 spp.
    start = time.perf_counter()
    subprocess.run(
        [caustica, "render", path, "--width", str(a.size), "--height", str(a.size), "--spp", "1",
         "-o", os.path.join(tmp, "startup.exr")],
        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    startup = {"caustica": time.perf_counter() - start}
    if a.adaptive:
        # Its own kernel: its own start-up, which also leaves its compiled
        # shader in Mesa's disk cache, as the line above does for the
        # uniform one, so neither series' render time holds the JIT (as
        # Mitsuba's warm-up render keeps it out of its own).
        start = time.perf_counter()
        subprocess.run(
            [caustica, "render", path, "--width", str(a.size), "--height", str(a.size), "--spp", "1",
             "--adaptive", "-o", os.path.join(tmp, "startup.exr")],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        startup["caustica --adaptive"] = time.perf_counter() - start
    for variant in a.variants:
        code = (
            "import sys, mitsuba as mi; sys.path.insert(0, %r); from caustica_to_mitsuba import load; "
            "mi.set_variant(%r); mi.render(mi.load_dict(load(%r, %d, %d, 1)), spp=1)"
            % (os.path.dirname(os.path.abspath(__file__)), variant, path, a.size, a.size)
        )
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        startup[variant] = time.perf_counter() - start

    def caustica_points(extra):
        csv_path = os.path.join(tmp, f"{name}-caustica.csv")
        subprocess.run(
            [caustica, "converge", path, "--width", str(a.size), "--height", str(a.size),
             "--reference", ref_path, "--time", str(a.time), "--csv", csv_path] + extra,
            check=True, stderr=subprocess.DEVNULL,
        )
        points = []
        for row in csv.DictReader(open(csv_path)):
            est = float(row["est_relmse"]) if row["est_relmse"] else float("nan")
            points.append((float(row["wall_s"]), max(float(row["true_relmse"]) - ref_noise, 1e-12), int(row["spp"]), est))
        return points

    c_points = caustica_points([])
    a_points = caustica_points(["--adaptive"]) if a.adaptive else None
    m_curves = {}
    for variant in a.variants:
        mi.set_variant(variant)
        v_scene = mi.load_dict(load(path, a.size, a.size, 1))
        render(v_scene, 1, 0)  # warm-up (JIT for llvm)
        m_points, spp, spent = [], 1, 0.0
        while spent < a.time:
            img, took = render(v_scene, spp, spp)
            spent += took
            m_points.append((took, max(rel_mse(img, ref) - ref_noise, 1e-12), spp))
            spp *= 2
        m_curves[variant] = m_points
    curves[name] = (c_points, m_curves, a_points)
    tc = [time_to([(p[0], p[1]) for p in c_points], x) for x in (1e-2, 1e-3)]
    if a_points:
        # Adaptive sampling, shown as one more renderer beside Mitsuba's
        # (ratios: its time over caustica's uniform one's).
        m_curves_t = [time_to([(p[0], p[1]) for p in a_points], x) for x in (1e-2, 1e-3)]
        adaptive_rows[name] = (m_curves_t, a_points[-1])
    tm = {v: [time_to([(t, e) for t, e, _ in p], x) for x in (1e-2, 1e-3)] for v, p in m_curves.items()}
    rows.append((name, tc, tm, c_points[-1], ref_noise, startup))
    if name == "fig6":
        os.remove(path)

fmt = lambda t: "not reached" if t is None else f"{t:.2f} s"  # noqa: E731
ratio = lambda c, m: "" if c is None or m is None else f"{m / c:.2f}"  # noqa: E731
plus = lambda t, s: None if t is None else t + s  # noqa: E731
for whole in (False, True):
    for target, k in ((1e-2, 0), (1e-3, 1)):
        head = " | ".join(f"Mitsuba {v} | {v} / caustica" for v in a.variants)
        what = "whole process" if whole else "render only"
        print(f"| scene ({a.size}x{a.size}), {what}, time to relMSE {target:g} | caustica | {head} |")
        print("|---|---|" + "---|---|" * len(a.variants))
        for name, tc, tm, _, _, st in rows:
            c = plus(tc[k], st["caustica"]) if whole else tc[k]
            ms = {v: (plus(tm[v][k], st[v]) if whole else tm[v][k]) for v in a.variants}
            cells = " | ".join(f"{fmt(ms[v])} | {ratio(c, ms[v])}" for v in a.variants)
            print(f"| {name} | {fmt(c)} | {cells} |")
        print()
        if adaptive_rows:
            # caustica --adaptive against the same Mitsuba times.
            print(f"| scene ({a.size}x{a.size}), {what}, time to relMSE {target:g} | caustica --adaptive | " + " | ".join(f"{v} / caustica --adaptive" for v in a.variants) + " | uniform / adaptive |")
            print("|---|---|" + "---|" * len(a.variants) + "---|")
            for name, tc, tm, _, _, st in rows:
                t = adaptive_rows[name][0][k]
                c = plus(t, st["caustica --adaptive"]) if whole else t
                u = plus(tc[k], st["caustica"]) if whole else tc[k]
                ms = {v: (plus(tm[v][k], st[v]) if whole else tm[v][k]) for v in a.variants}
                print(f"| {name} | {fmt(c)} | " + " | ".join(ratio(c, ms[v]) for v in a.variants) + f" | {ratio(c, u)} |")
            print()
starters = ["caustica"] + (["caustica --adaptive"] if a.adaptive else []) + a.variants
print("| scene | start-up: " + " | ".join(starters) + " |")
print("|---|" + "---|" * len(starters))
for name, _, _, _, _, st in rows:
    print(f"| {name} | " + " | ".join(f"{st[v]:.2f} s" for v in starters) + " |")
print()
# Bias check: at caustica's last checkpoint, its relMSE against Mitsuba's
# reference (reference noise taken out) should equal its own noise, which
# the half-stream estimate measures; a ratio well above 1 means bias.
print("| scene | caustica's last checkpoint | relMSE vs Mitsuba reference (its noise subtracted) | caustica's own estimated relMSE | ratio | reference noise |")
print("|---|---|---|---|---|---|")
for name, _, _, last, noise, _ in rows:
    print(f"| {name} | {last[2]} spp, {last[0]:.1f} s | {last[1]:.2e} | {last[3]:.2e} | {last[1] / last[3]:.2f} | {noise:.2e} |")
    if name in adaptive_rows:
        last = adaptive_rows[name][1]
        print(f"| {name}, adaptive | {last[2]} spp, {last[0]:.1f} s | {last[1]:.2e} | {last[3]:.2e} | {last[1] / last[3]:.2f} | {noise:.2e} |")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(4.2 * len(curves), 4), squeeze=False)
    for ax, (name, (c, m, ad)) in zip(axes[0], curves.items()):
        ax.loglog([p[0] for p in c], [p[1] for p in c], "o-", label="caustica (lavapipe)")
        everything = list(c)
        if ad:
            ax.loglog([p[0] for p in ad], [p[1] for p in ad], "^-", label="caustica --adaptive")
            everything += ad
        for v, m in m.items():
            ax.loglog([p[0] for p in m], [p[1] for p in m], "s-", label=f"Mitsuba 3 {v}")
            everything += m
        t_ref, e_ref = c[-1][0], c[-1][1]
        ts = [min(p[0] for p in everything), max(p[0] for p in everything)]
        ax.loglog(ts, [e_ref * t_ref / t for t in ts], "k--", lw=0.8, label="slope -1")
        ax.set_title(name)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relMSE")
        ax.grid(True, which="both", lw=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    out = os.path.join(a.out, "convergence-vs-mitsuba.png")
    fig.savefig(out, dpi=90)
    print(f"\nplot: {out}")
except ImportError:
    print("\n(matplotlib not installed: no plot)")
