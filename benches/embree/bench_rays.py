#!/usr/bin/env python3
"""Embree 4 (embreex) on exactly the rays and triangles caustica traced.

Reads what `caustica bench-rays SCENE --write DIR` wrote: triangles.f32
(9 f32 per triangle), <set>.rays (origin, t_max, direction, pad: 8 x 4
bytes per ray) and caustica.csv. Runs closest hit (rtcIntersect) and any hit
(rtcOccluded) with one process per core, each on its share of the rays and
with its own copy of the scene (Embree's ray queries are single-threaded per
call), checks that the hit counts equal caustica's, and prints both rates
and their ratio.

    pip install embreex numpy
    python3 benches/embree/bench_rays.py DIR [--procs 2] [--repeat 5]
"""
import argparse
import csv
import multiprocessing as mp
import os
import sys
import time

import numpy as np


def load(d):
    tris = np.fromfile(os.path.join(d, "triangles.f32"), dtype="<f4").reshape(-1, 3, 3)
    sets = {}
    for name in ("primary", "random"):
        r = np.fromfile(os.path.join(d, f"{name}.rays"), dtype="<f4").reshape(-1, 8)
        sets[name] = (np.ascontiguousarray(r[:, 0:3]), np.ascontiguousarray(r[:, 4:7]))
    with open(os.path.join(d, "caustica.csv")) as f:
        ours = {(row["set"], row["query"]): row for row in csv.DictReader(f)}
    return tris, sets, ours


def build(tris, timings=None):
    from embreex import mesh_construction, rtcore_scene

    start = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, tris)
    copied = time.perf_counter()
    # The BVH is built on the first query (rtcCommitScene); one ray forces it.
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
    if timings is not None:
        timings.extend([copied - start, time.perf_counter() - copied])
    return scene


def worker(args):
    tris, origins, dirs, query, repeat, barrier = args
    scene = build(tris)
    times, hits = [], 0
    for _ in range(repeat + 1):  # the first run warms up
        barrier.wait()
        start = time.perf_counter()
        res = scene.run(origins, dirs, query=query)
        times.append(time.perf_counter() - start)
        hits = int(np.count_nonzero(res != -1)) if query == "INTERSECT" else int(np.count_nonzero(res == 0))
    return times[1:], hits


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--procs", type=int, default=os.cpu_count())
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    tris, sets, ours = load(a.dir)
    timings = []
    build(tris, timings)
    print(
        f"embree: {len(tris)} triangles, BVH build {timings[1]:.3f} s (one process, Embree's own threads; "
        f"embreex's copy of the triangles before it {timings[0]:.3f} s)"
    )
    ok = True
    for name, (o, d) in sets.items():
        for query, label in (("INTERSECT", "closest"), ("OCCLUDED", "any")):
            parts = np.array_split(np.arange(len(o)), a.procs)
            with mp.Manager() as m:
                barrier = m.Barrier(a.procs)
                with mp.Pool(a.procs) as pool:
                    out = pool.map(worker, [(tris, o[p], d[p], query, a.repeat, barrier) for p in parts])
            # Wall time of a repetition: the slowest process's.
            walls = sorted(max(t[i] for t, _ in out) for i in range(a.repeat))
            hits = sum(h for _, h in out)
            median = len(o) / walls[len(walls) // 2] / 1e6
            best = len(o) / walls[0] / 1e6
            row = ours[(name, label)]
            c_median, c_hits = float(row["median_mrays"]), int(row["hits"])
            agree = "agree" if hits == c_hits else f"DIFFER (caustica {c_hits})"
            ok &= hits == c_hits
            print(
                f"{name} {label}: {len(o)} rays, {hits} hits ({agree}); embree median {median:.3f} Mrays/s, "
                f"best {best:.3f}; caustica median {c_median:.3f}; caustica / embree {c_median / median:.2f}"
            )
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
