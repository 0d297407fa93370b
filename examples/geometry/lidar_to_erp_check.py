"""Checks examples/geometry/lidar_to_erp.cpp: usage: lidar_to_erp_check.py LIDAR_TO_ERP.

The sweep's rays (sim/lidar.hpp's default pattern: 128 beams over
[-25, 15] degrees, 1800 columns from theta = -pi) all hit the toy scene, so the
pixels the example paints are the ERP pixels of the ray directions, computed
here in numpy from paper eq. 2. The PPM must be 2496 x 512, its painted
pixels must be those (up to the pixels whose u or v lies within 1e-9 of a
pixel edge, where float rounding decides), and the printed counts must be
the ray count and the number of rays inside the vertical field of view.
"""
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402

check = CHECKS.check
W, H, PHI_MIN, PHI_MAX = 2496, 512, -0.815, np.pi / 2


def main():
    theta = -np.pi + np.arange(1800) * np.radians(0.2)
    phi = np.radians(-25 + np.arange(128) * 40 / 127)
    u = np.broadcast_to((theta[:, None] + np.pi) / (2 * np.pi) * W, (1800, 128)).ravel()
    v = np.broadcast_to((PHI_MAX - phi[None, :]) / (PHI_MAX - PHI_MIN) * H, (1800, 128)).ravel()
    seen = (v >= 0) & (v < H)
    edge = (np.abs(u - np.round(u)) < 1e-9) | (np.abs(v - np.round(v)) < 1e-9)
    painted = np.zeros((H, W), dtype=bool)
    painted[v[seen].astype(int), u[seen].astype(int) % W] = True
    uncertain = np.zeros((H, W), dtype=bool)
    for du in (-1, 0):
        for dv in (-1, 0):
            uncertain[(v[edge] + dv).astype(int) % H, (u[edge] + du).astype(int) % W] = True

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "erp.ppm")
        r = CHECKS.run(path)
        print(r.stdout)
        check("projected 230400 LiDAR points (128 beams x 1800 columns) into a 2496 x 512 ERP image" in r.stdout,
              "ray count or image size")
        check(f"  {int(seen.sum())} points in the camera's field of view" in r.stdout, f"numpy sees {seen.sum()}")
        with open(path, "rb") as f:
            data = f.read()
        header = b"P6\n2496 512\n255\n"
        check(data.startswith(header) and len(data) == len(header) + W * H * 3, "not a 2496 x 512 binary PPM")
        image = np.frombuffer(data[len(header):], dtype=np.uint8).reshape(H, W, 3)
        ours = image.any(axis=2)
        wrong = (ours != painted) & ~uncertain
        check(not wrong.any(), f"{int(wrong.sum())} pixels painted differently from numpy's projection")
    CHECKS.finish()


if __name__ == "__main__":
    main()
