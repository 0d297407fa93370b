"""numpy oracle of viz/gate_map.hpp's bin_gate (CSRR gate map binning).

An independent vectorised formulation of the binning the header states:
per column (i, j) the mean of its finite voxels (np.nanmean), columns
without one left out; theta = arctan2(y, x) of the column centre,
azimuth bin floor((theta + pi) / (2 pi) * A) with A taken as 0 (theta = pi
is -pi); range bin floor(hypot(x, y) / max_range * R), R and beyond left out;
a bin's value is the mean of its columns' values (np.bincount).

Run as a script it draws a float32 volume [X][Y][Z] from --seed (uniform
values, some NaN and +-Inf voxels, some columns entirely NaN) and emits it
(in dense [x][y][z] or, with --order query, [z][y][x] order) with the
expected bins for tests/viz/gate_map_test.cpp.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_io import emit, end  # noqa: E402


def bin_gate(gate, lo, hi, azimuth_bins, range_bins, max_range):
    """Returns (mean [R][A] float64 with NaN for empty bins, columns [R][A], non_finite, beyond)."""
    nx, ny, nz = gate.shape
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    size = (hi - lo) / np.array([nx, ny, nz])
    if max_range == 0:
        max_range = np.hypot(max(abs(lo[0]), abs(hi[0])), max(abs(lo[1]), abs(hi[1])))
    g = gate.astype(np.float64)
    finite = np.isfinite(g)
    count = finite.sum(axis=2)
    value = np.where(finite, g, 0.0).sum(axis=2) / np.maximum(count, 1)
    xc = lo[0] + (np.arange(nx) + 0.5) * size[0]
    yc = lo[1] + (np.arange(ny) + 0.5) * size[1]
    x, y = np.meshgrid(xc, yc, indexing="ij")
    rb = np.floor(np.hypot(x, y) / max_range * range_bins).astype(np.int64)
    ab = np.floor((np.arctan2(y, x) + np.pi) / (2 * np.pi) * azimuth_bins).astype(np.int64)
    ab[ab >= azimuth_bins] = 0
    has = count > 0
    keep = has & (rb < range_bins)
    flat = (rb * azimuth_bins + ab)[keep]
    n = azimuth_bins * range_bins
    columns = np.bincount(flat, minlength=n)
    sums = np.bincount(flat, weights=value[keep], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(columns > 0, sums / np.maximum(columns, 1), np.nan)
    return (mean.reshape(range_bins, azimuth_bins), columns.reshape(range_bins, azimuth_bins),
            int((~finite).sum()), int((has & (rb >= range_bins)).sum()))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--extents", type=int, nargs=3, required=True)
    p.add_argument("--lo", type=float, nargs=3, required=True)
    p.add_argument("--hi", type=float, nargs=3, required=True)
    p.add_argument("--azimuth-bins", type=int, required=True)
    p.add_argument("--range-bins", type=int, required=True)
    p.add_argument("--max-range", type=float, default=0.0)
    p.add_argument("--order", choices=["dense", "query"], default="dense")
    a = p.parse_args()
    rng = np.random.default_rng(a.seed)
    gate = rng.uniform(-1.0, 3.0, size=a.extents).astype(np.float32)
    special = rng.uniform(size=a.extents)
    gate[special < 0.05] = np.nan
    gate[(special >= 0.05) & (special < 0.06)] = np.inf
    gate[(special >= 0.06) & (special < 0.07)] = -np.inf
    dead = rng.uniform(size=a.extents[:2]) < 0.03
    gate[dead] = np.nan
    mean, columns, non_finite, beyond = bin_gate(gate, a.lo, a.hi, a.azimuth_bins, a.range_bins, a.max_range)
    # query order [z][y][x] (x fastest) is the transpose of dense [x][y][z]
    emit("gate", gate if a.order == "dense" else np.ascontiguousarray(gate.transpose(2, 1, 0)))
    emit("mean", mean)
    emit("columns", columns.astype(np.int64))
    emit("counts", np.array([non_finite, beyond], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
