"""Checks examples/geometry/projection_step_by_step.cpp: usage:
projection_step_by_step_check.py PROJECTION_STEP_BY_STEP.

Every printed figure is recomputed in float64 numpy from the formulas of
docs/geometry.md (paper eq. 1 and 2, the descriptors' scaling) and compared
within the library's stated error bounds: the point's angles and range, its
pixel, the span's points (generated here as the example generates them, in
float32) and how many are seen, the rays of the pixel centres and their
reprojection, the CSRR and RTZ descriptors, and the reduced-FoV mask
character by character.
"""
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402

check = CHECKS.check
W, H, PHI_MIN, PHI_MAX = 2496, 512, -0.815, math.pi / 2
FLOAT_PX = 2e-3  # max_xyz_to_erp_error_px<float>
NUM = r"(-?[0-9.]+(?:e[-+]?[0-9]+)?)"


def pixel(x, y, z):
    theta, phi = np.arctan2(y, x), np.arctan2(z, np.hypot(x, y))
    return (theta + np.pi) / (2 * np.pi) * W, (PHI_MAX - phi) / (PHI_MAX - PHI_MIN) * H


def numbers(pattern, text, what):
    m = re.search(pattern, text)
    check(m is not None, f"{what} not printed")
    return [float(g) for g in m.groups()] if m else []


def close(got, want, tol, what):
    check(len(got) == len(want) and np.allclose(got, want, rtol=0, atol=tol), f"{what}: {got} vs {list(want)}")


def main():
    out = CHECKS.run().stdout
    print(out)
    x, y, z = 10.0, 2.0, -1.0
    close(numbers(rf"azimuth {NUM} rad, elevation {NUM} rad, range {NUM} m", out, "spherical"),
          [math.atan2(y, x), math.asin(z / math.sqrt(105)), math.sqrt(105)], 2e-9, "spherical")
    close(numbers(rf"pixel u {NUM}, v {NUM}, seen", out, "pixel"), pixel(x, y, z), 2e-6, "pixel")

    i = np.arange(1000, dtype=np.float32)
    xs = np.float32(20) * np.cos(np.float32(0.1) * i, dtype=np.float32)
    ys = np.float32(20) * np.sin(np.float32(0.1) * i, dtype=np.float32)
    zs = np.float32(-30) + np.float32(0.06) * i
    us, vs = pixel(xs.astype(np.float64), ys.astype(np.float64), zs.astype(np.float64))
    for k in (0, 1, 999):
        got = numbers(rf"point {k}: \({NUM}, {NUM}, {NUM}\) -> u {NUM}, v {NUM}", out, f"point {k}")
        close(got[:3], [xs[k], ys[k], zs[k]], 4e-6, f"point {k} coordinates")  # 2 float ulps at 20 m
        close(got[3:], [us[k], vs[k]], FLOAT_PX + 1e-4, f"point {k} pixel")
    seen = int(((vs >= 0) & (vs < H)).sum())
    check(0 < seen < 1000 and f"{seen} of 1000 seen" in out, f"numpy sees {seen} points")

    for u, v in ((1248.5, 100.5), (0.5, 300.5), (2000.5, 511.5)):
        theta = u / W * 2 * math.pi - math.pi
        phi = PHI_MAX - v / H * (PHI_MAX - PHI_MIN)
        ray = [math.cos(phi) * math.cos(theta), math.cos(phi) * math.sin(theta), math.sin(phi)]
        got = numbers(rf"pixel \({u:.1f}, {v:.1f}\): ray \({NUM}, {NUM}, {NUM}\), back at \({NUM}, {NUM}\)", out,
                      f"ray of ({u}, {v})")
        close(got[:3], ray, 2e-9, f"ray of ({u}, {v})")
        close(got[3:], [u, v], 2e-6, f"reprojection of ({u}, {v})")

    cx, cy, cz = -50 + 150.5 * 0.5, -50 + 120.5 * 0.5, -5 + 5.5 * 0.5
    rho = math.hypot(cx, cy)
    sin, cos, zs_ = cy / rho, cx / rho, (cz - (-1.0)) * 2 / 8
    close(numbers(r"CSRR \[x, y, sin, cos, z, rho\] = \[" + ", ".join([NUM] * 6) + r"\]", out, "CSRR"),
          [cx / 50, cy / 50, sin, cos, zs_, rho / 50], 2e-9, "CSRR")
    close(numbers(r"RTZ \[rho, z, sin, cos\] = \[" + ", ".join([NUM] * 4) + r"\]", out, "RTZ"),
          [rho / 50, zs_, sin, cos], 2e-9, "RTZ")

    w, h = 72, 24
    theta = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi
    phi = PHI_MAX - (np.arange(h) + 0.5) / h * (PHI_MAX - PHI_MIN)
    keep = (phi[:, None] <= PHI_MIN + math.radians(76.7)) & (np.abs(theta[None, :]) <= math.radians(90))
    art = ["   " + "".join("#" if k else "." for k in row) for row in keep]
    check("\n".join(art) in out, "the mask differs from numpy's")
    check(f"{int(keep.sum())} of {w * h} pixels kept" in out, f"numpy keeps {int(keep.sum())} pixels")
    CHECKS.finish()


if __name__ == "__main__":
    main()
