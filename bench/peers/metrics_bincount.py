"""Peer of bench/metrics/accumulate_bench.cpp: the np.bincount confusion
matrix of one 200 x 200 x 16 frame in each protocol, timed with the median of
repeated runs (numpy is single-threaded here).

--write DIR saves the frames both sides evaluate, as .npy:
  <protocol>_<case>_{gt,pred,mask}.npy, uint8 [x][y][z] (mask: occ3d only),
  case "structured" (a driving-scene-like volume and a prediction with
  mistakes, tools/metrics_oracle.structured_frame) or "uniform" (uniform
  random labels: every voxel differs from the background, the worst case).
--time DIR prints {"<protocol>_<case>": seconds, ...} as JSON.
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

EXTENTS = (200, 200, 16)
CASES = [(p, c) for p in ("surroundocc", "occ3d") for c in ("structured", "uniform")]


def frame(protocol, case, rng):
    labels, free = (18, 17) if protocol == "occ3d" else (10, 0)
    if case == "structured":
        gt, pred = structured_frame(rng, EXTENTS, 9, 0)
        if protocol == "occ3d":  # empty -> free; a camera mask over the lower layers
            gt[gt == 0], pred[pred == 0] = free, free
    else:
        gt = rng.integers(0, labels, size=EXTENTS).astype(np.uint8)
        pred = rng.integers(0, labels, size=EXTENTS).astype(np.uint8)
    gt[rng.random(EXTENTS) < 0.02] = 255
    mask = None
    if protocol == "occ3d":
        mask = np.broadcast_to(rng.random(EXTENTS[:2])[:, :, None] < 0.7, EXTENTS) & (np.arange(16) < 12)
        mask = mask.astype(np.uint8)
    return gt, pred, mask


def surroundocc_confusion(gt, pred, labels=10):
    k = gt != 255
    return np.bincount(gt[k].astype(np.intp) * labels + pred[k], minlength=labels * labels)


def occ3d_confusion(gt, pred, mask, labels=18):
    m = mask.astype(bool)
    g, p = gt[m], pred[m]
    k = g < labels
    return np.bincount(g[k].astype(np.intp) * labels + p[k], minlength=labels * labels)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--write")
    parser.add_argument("--time")
    a = parser.parse_args()
    if a.write:
        rng = np.random.default_rng(2024)
        for protocol, case in CASES:
            gt, pred, mask = frame(protocol, case, rng)
            for name, array in (("gt", gt), ("pred", pred), ("mask", mask)):
                if array is not None:
                    np.save(os.path.join(a.write, f"{protocol}_{case}_{name}.npy"), np.ascontiguousarray(array))
    if a.time:
        out = {}
        for protocol, case in CASES:
            load = lambda n: np.load(os.path.join(a.time, f"{protocol}_{case}_{n}.npy"))  # noqa: E731
            gt, pred = load("gt"), load("pred")
            if protocol == "occ3d":
                mask = load("mask")
                out[f"{protocol}_{case}"] = median_time(lambda: occ3d_confusion(gt, pred, mask))
            else:
                out[f"{protocol}_{case}"] = median_time(lambda: surroundocc_confusion(gt, pred))
        print(json.dumps(out))


if __name__ == "__main__":
    main()
