#!/usr/bin/env python3
"""Writes scenes/env/sky.exr: a procedural 128x64 equirectangular sky for the
material scenes (CC0, made here): a blue gradient above the horizon, a warm
grey ground below it, and a small bright sun (about 3 degrees across,
radiance ~ 2000x the sky) at elevation 35 degrees, azimuth 60 degrees, so
environment importance sampling has a hard case. Directions follow
caustica's and Mitsuba's envmap mapping: +y up, column i at
u = (i + 1/2)/W with phi = 2 pi u, direction (sin phi sin theta, cos theta,
-cos phi sin theta), row j at theta = pi j / (H - 1).

Usage: python3 scripts/make-sky.py  (needs numpy and mitsuba for the EXR
writer)."""
import math
import os

import numpy as np

W, H = 128, 64
SUN_ELEVATION, SUN_AZIMUTH, SUN_RADIUS = 35.0, 60.0, 1.5


def main():
    img = np.zeros((H, W, 3), dtype=np.float32)
    sun_t = math.radians(90 - SUN_ELEVATION)
    sun_p = math.radians(SUN_AZIMUTH)
    sun = np.array([math.sin(sun_p) * math.sin(sun_t), math.cos(sun_t), -math.cos(sun_p) * math.sin(sun_t)])
    for j in range(H):
        theta = math.pi * j / (H - 1)
        for i in range(W):
            phi = 2 * math.pi * (i + 0.5) / W
            d = np.array([math.sin(phi) * math.sin(theta), math.cos(theta), -math.cos(phi) * math.sin(theta)])
            up = d[1]
            if up >= 0:
                t = up ** 0.5
                c = (1 - t) * np.array([0.9, 0.95, 1.0]) + t * np.array([0.25, 0.45, 0.95])
            else:
                c = np.array([0.35, 0.3, 0.25]) * (0.6 + 0.4 * math.exp(8 * up))
            if math.degrees(math.acos(max(-1.0, min(1.0, float(d @ sun))))) < SUN_RADIUS:
                c = np.array([2000.0, 1800.0, 1500.0])
            img[j, i] = c
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes", "env", "sky.exr")
    mi.Bitmap(img).write(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
