"""Peer of bench/metrics/rayiou_bench.cpp: RayIoU of one Occ3D frame (200 x
200 x 16, 0.4 m) from 8 origins with the numpy re-implementation of
SparseOcc (tools/metrics_rayiou.py: both volumes cast, the frame's counts),
timed with the median of repeated runs (numpy is single-threaded here).

--write DIR saves what both sides evaluate, as .npy: gt.npy and pred.npy
  (uint8 [x][y][z], a driving-scene-like volume and a prediction with
  mistakes, tools/metrics_oracle.structured_frame in Occ3D labels) and
  origins.npy (float64 [8, 3]: the LiDAR 1.84 m up, 8 positions along a
  40 m stretch of road, as temporal origins are).
--time DIR [--repeats N] prints {"rayiou_frame": seconds} as JSON.
"""
import argparse
import json
import os
import sys

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
sys.path.insert(0, os.path.join(here, "..", "..", "tools"))
from geometry_erp import median_time  # noqa: E402
from metrics_oracle import structured_frame  # noqa: E402
import metrics_rayiou as ray  # noqa: E402

EXTENTS = (200, 200, 16)
FREE = 17


def write(directory):
    rng = np.random.default_rng(2024)
    gt, pred = structured_frame(rng, EXTENTS, 9, FREE)
    x = np.linspace(-20.0, 20.0, 8)
    origins = np.stack([x + 0.9858, 0.3 * np.sin(x / 7), np.full(8, 1.8402)], 1)
    np.save(os.path.join(directory, "gt.npy"), gt)
    np.save(os.path.join(directory, "pred.npy"), pred)
    np.save(os.path.join(directory, "origins.npy"), origins)


def frame(gt, pred, origins, rays):
    lo = ray.OCC3D_RANGE[0]
    return ray.frame_counts(ray.cast(gt, FREE, origins, rays, lo, 0.4), ray.cast(pred, FREE, origins, rays, lo, 0.4),
                            FREE, 18)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--write")
    parser.add_argument("--time")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if args.write:
        write(args.write)
    if args.time:
        d = args.time
        gt, pred = np.load(os.path.join(d, "gt.npy")), np.load(os.path.join(d, "pred.npy"))
        origins, rays = np.load(os.path.join(d, "origins.npy")), ray.lidar_rays()
        print(json.dumps({"rayiou_frame": median_time(lambda: frame(gt, pred, origins, rays), args.repeats)}))


if __name__ == "__main__":
    main()
