"""Peer for bench/geometry/erp_bench.cpp: the same 230,400-point sweep projected
to ERP (u, v, valid) with numpy's and PyTorch's vectorised formulas (paper
eq. 1-2), float32, timed with the median of repeated runs.

Prints one JSON object: {"numpy_1": seconds, "torch_1": seconds, "torch_2": seconds}.
numpy runs on one thread (its ufuncs are single-threaded); torch at 1 and 2.
"""
import json
import math
import sys
import time

import numpy as np
import torch

W, H = 2496, 512
PHI_MAX, PHI_MIN = math.pi / 2, -0.815


def sweep():
    """sim::lidar_pattern{} directions times bench/geometry/sweep.hpp's ranges."""
    beams, columns = 128, 1800
    elevation = np.radians(-25.0 + np.arange(beams) * (40.0 / (beams - 1)))
    azimuth = -math.pi + np.arange(columns) * np.radians(0.2)
    el = np.tile(elevation, columns)
    az = np.repeat(azimuth, beams)
    i = np.arange(beams * columns, dtype=np.int64)
    r = 2.0 + 60.0 * ((i * 7919) % 1000) / 1000.0
    return [(r * f).astype(np.float32) for f in
            (np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el))]


def project_numpy(x, y, z):
    theta = np.arctan2(y, x)
    phi = np.arcsin(z / np.sqrt(x * x + y * y + z * z))
    u = (theta + np.float32(math.pi)) * np.float32(W / (2 * math.pi))
    v = (np.float32(PHI_MAX) - phi) * np.float32(H / (PHI_MAX - PHI_MIN))
    return u, v, (v >= 0) & (v < H)


def project_torch(x, y, z):
    theta = torch.atan2(y, x)
    phi = torch.asin(z / torch.sqrt(x * x + y * y + z * z))
    u = (theta + math.pi) * (W / (2 * math.pi))
    v = (PHI_MAX - phi) * (H / (PHI_MAX - PHI_MIN))
    return u, v, (v >= 0) & (v < H)


def median_time(fn, repeats=51):
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    x, y, z = sweep()
    out = {"numpy_1": median_time(lambda: project_numpy(x, y, z))}
    tx, ty, tz = (torch.from_numpy(a) for a in (x, y, z))
    with torch.no_grad():
        for threads in (1, 2):
            torch.set_num_threads(threads)
            out[f"torch_{threads}"] = median_time(lambda: project_torch(tx, ty, tz))
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
