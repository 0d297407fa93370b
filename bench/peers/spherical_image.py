"""Peer for bench/spherical_image/remap_bench.cpp: the same three operations on
a 5760 x 2880 RGB 8-bit panorama, bilinear:
  - numpy: the reference of tools/spherical_image_oracle.py (float64);
  - OpenCV: cv2.remap (INTER_LINEAR, BORDER_WRAP) on float32 maps computed
    with numpy from the same conventions, timed with the maps ("maps +
    remap") and with the maps precomputed ("remap only"), 2 threads.
The network input is cv2.remap's bilinear sampling (OpenCV has no ERP
resampling; remap does not average when downsampling).

Prints one JSON object {"<op>": {"numpy": s, "cv2_maps": s, "cv2_remap": s}} of medians.
"""
import json
import math
import os
import sys
import time

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import spherical_image_oracle as ref  # noqa: E402

W, H = 5760, 2880
F32 = np.float32


def erp_maps(d):
    """float32 ERP sampling maps (pixel-index coordinates) of rays d [..., 3]."""
    theta = np.arctan2(d[..., 1], d[..., 0])
    phi = np.arcsin(np.clip(d[..., 2] / np.sqrt((d * d).sum(-1)), -1, 1))
    x = (theta + F32(math.pi)) * F32(W / (2 * math.pi)) - F32(0.5)
    y = (F32(math.pi / 2) - phi) * F32(H / math.pi) - F32(0.5)
    return x.astype(F32), y.astype(F32)


def view_rays32(n, fov, r):
    j = (np.arange(n, dtype=F32) + F32(0.5)) * F32(2 / n) - F32(1)
    a, b = np.meshgrid(j * F32(math.tan(fov / 2)), j * F32(math.tan(fov / 2)))
    return np.stack([np.ones_like(a), a, -b], -1) @ r.T.astype(F32)


def maps_cube():
    return [erp_maps(view_rays32(1440, math.pi / 2, ref.orientation(yaw, pitch, 0))) for yaw, pitch in ref.FACES]


def maps_view():
    return [erp_maps(view_rays32(1024, math.pi / 2, ref.orientation(0, 0, 0)))]


def maps_network():
    j, i = np.meshgrid(np.arange(2496, dtype=F32), np.arange(512, dtype=F32))
    x = (j + F32(0.5)) * F32(W / 2496) - F32(0.5)
    phi = F32(math.pi / 2) - (i + F32(0.5)) * F32((math.pi / 2 + 0.815) / 512)
    y = (F32(math.pi / 2) - phi) * F32(H / math.pi) - F32(0.5)
    return [(x, y.astype(F32))]


def remap(img, maps):
    return [cv2.remap(img, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP) for x, y in maps]


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main():
    cv2.setNumThreads(2)
    img = np.random.default_rng(7).integers(0, 256, (H, W, 3), dtype=np.uint8)
    src = img.astype(np.float64)
    numpy_repeats = int(os.environ.get("NUMPY_REPEATS", "3"))
    ops = {
        "e2c": (maps_cube, lambda: ref.e2c(src, 1440)),
        "e2p": (maps_view, lambda: ref.e2p(src, 1024, 1024, math.pi / 2, math.pi / 2, 0, 0, 0)),
        "resample": (maps_network, lambda: ref.resample(src, ref.FULL, 2496, 512, (-0.815, math.pi / 2))),
    }
    out = {}
    for name, (maps, numpy_fn) in ops.items():
        m = maps()
        out[name] = {"cv2_remap": median_time(lambda: remap(img, m), 11),
                     "cv2_maps": median_time(lambda: remap(img, maps()), 11),
                     "numpy": median_time(numpy_fn, numpy_repeats)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
