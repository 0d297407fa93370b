"""Peer of bench/grid/voxelize_bench.cpp: voxelising one labelled 230,400-point
sweep into the 200 x 200 x 16 grid with numpy (tools/grid_oracle.voxelize:
np.unique over (voxel, label) keys and a lexsort for the majority), timed with
the median of repeated runs (numpy is single-threaded here).

--write DIR saves the inputs both sides use: sweep_points.npy (230400 x 4
float32: bench/peers/geometry_erp.py's sweep, intensity 0) and
sweep_labels.npy (uint8: 7 road / 8 surface below 1.5 m under the sensor,
else one of the other classes by azimuth sector, 5% ignore).
--time DIR prints {"numpy_1": seconds} as JSON.
"""
import argparse
import json
import os
import sys

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
sys.path.insert(0, os.path.join(here, "..", "..", "tools"))
from geometry_erp import median_time, sweep  # noqa: E402
from grid_oracle import voxelize  # noqa: E402

EXTENTS, LO, HI = (200, 200, 16), (-50.0, -50.0, -5.0), (50.0, 50.0, 3.0)


def inputs(rng):
    x, y, z = sweep()
    points = np.zeros((x.size, 4), dtype=np.float32)
    points[:, 0], points[:, 1], points[:, 2] = x, y, z
    sector = ((np.degrees(np.arctan2(y, x)) % 360) // 45).astype(np.int64)
    labels = np.where(z < -1.5, np.where(sector % 2 == 0, 7, 8), np.array([1, 2, 3, 4, 5, 6, 9, 4])[sector])
    labels = labels.astype(np.uint8)
    labels[rng.random(labels.size) < 0.05] = 255
    return points, labels


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--write")
    parser.add_argument("--time")
    a = parser.parse_args()
    if a.write:
        points, labels = inputs(np.random.default_rng(2024))
        np.save(os.path.join(a.write, "sweep_points.npy"), points)
        np.save(os.path.join(a.write, "sweep_labels.npy"), labels)
    if a.time:
        points = np.load(os.path.join(a.time, "sweep_points.npy"))
        labels = np.load(os.path.join(a.time, "sweep_labels.npy"))
        print(json.dumps({"numpy_1": median_time(lambda: voxelize(points, labels, EXTENTS, LO, HI))}))


if __name__ == "__main__":
    main()
