"""numpy oracle of grid/voxelize.hpp and grid/sparse.hpp (docs/spec.md §3, §7).

voxelize() is an independent numpy formulation (np.unique over (voxel, label)
keys, then a lexsort for the majority with ties to the smaller label); it is
also the numpy peer of bench/grid. Run as a script it generates a labelled
point cloud from --seed, with the hard cases mixed in (NaN, ±Inf, huge values,
points on and just inside the max faces, ties, ignored points), and emits the
inputs and the expected outputs for tests/grid/voxelize_test.cpp.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oracle_io import emit, end  # noqa: E402


def voxelize(points, labels, extents, lo, hi, empty=0, ignore=255):
    """Returns (dense labels [x][y][z] uint8, in_grid, outside, non_finite).

    The index is floor((c - lo) / voxel) in float64 with voxel = (hi - lo) / n,
    range-checked as an integer, as the C++ code specifies.
    """
    extents = np.asarray(extents, dtype=np.int64)
    lo = np.asarray(lo, dtype=np.float64)
    voxel = (np.asarray(hi, dtype=np.float64) - lo) / extents
    xyz = points[:, :3].astype(np.float64)
    finite = np.isfinite(xyz).all(axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        f = np.floor((np.where(finite[:, None], xyz, 0.0) - lo) / voxel)
    inside = finite & ((f >= 0) & (f < extents)).all(axis=1)
    idx = f[inside].astype(np.int64)
    flat = (idx[:, 0] * extents[1] + idx[:, 1]) * extents[2] + idx[:, 2]
    lab = labels[inside].astype(np.int64)

    dense = np.full(int(np.prod(extents)), empty, dtype=np.uint8)
    dense[flat] = ignore  # voxels whose points are all ignored stay so
    vote = lab != ignore
    keys, counts = np.unique(flat[vote] * 256 + lab[vote], return_counts=True)
    voxels, values = keys // 256, keys % 256
    order = np.lexsort((values, -counts, voxels))
    first = np.ones(order.size, dtype=bool)
    first[1:] = voxels[order][1:] != voxels[order][:-1]
    dense[voxels[order][first]] = values[order][first]
    return dense, int(inside.sum()), int((finite & ~inside).sum()), int((~finite).sum())


def sparse_to_dense(rows, extents):
    """SurroundOcc's LoadOccupancy (label 0 -> 255) then gt_to_voxel, in numpy."""
    occ = rows.astype(np.float32)
    occ[..., 3][occ[..., 3] == 0] = 255
    dense = np.zeros(extents)
    dense[occ[:, 0].astype(np.int64), occ[:, 1].astype(np.int64), occ[:, 2].astype(np.int64)] = occ[:, 3]
    return dense.astype(np.uint8).reshape(-1)


def random_cloud(rng, n, extents, lo, hi, floats_per_point):
    """A cloud over a box 20% larger than the grid, with the hard cases."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    xyz = centre + half * rng.uniform(-1.2, 1.2, size=(n, 3))
    # Clusters of points in few voxels make majorities and ties.
    voxel = (hi - lo) / np.asarray(extents)
    cluster = rng.integers(0, n, size=n // 4)
    xyz[cluster] = (lo + (np.floor((xyz[cluster] - lo) / voxel) + rng.uniform(0.01, 0.99, (cluster.size, 3)))
                    * voxel)
    special = rng.integers(0, n, size=min(n, 64))
    values = [np.nan, np.inf, -np.inf, 1e30, -1e30, 3.4e38]
    for s, p in enumerate(special[:24]):
        xyz[p, s % 3] = values[s % len(values)]
    # On the max face (outside), just inside it, and on the min face (inside).
    for s, p in enumerate(special[24:]):
        axis = s % 3
        xyz[p, axis] = [hi[axis], np.nextafter(np.float32(hi[axis]), np.float32(-np.inf)), lo[axis]][s % 3]
    pts = np.zeros((n, floats_per_point), dtype=np.float32)
    pts[:, :3] = xyz.astype(np.float32)
    pts[:, 3:] = rng.uniform(0, 1, size=(n, floats_per_point - 3))
    labels = rng.choice(np.array([1, 2, 3, 7, 9, 255], dtype=np.uint8), size=n, p=[.3, .25, .2, .1, .05, .1])
    return pts, labels


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--case", choices=["voxelize", "sparse"], default="voxelize")
    parser.add_argument("--points", type=int, default=50000)
    parser.add_argument("--extents", type=int, nargs=3, default=[40, 30, 8])
    parser.add_argument("--lo", type=float, nargs=3, default=[-10.0, -7.5, -2.0])
    parser.add_argument("--hi", type=float, nargs=3, default=[10.0, 7.5, 2.0])
    parser.add_argument("--floats-per-point", type=int, default=4)
    a = parser.parse_args()
    rng = np.random.default_rng(a.seed)
    if a.case == "sparse":
        # Distinct occupied voxels (upstream files hold one row per voxel).
        n = int(np.prod(a.extents))
        flat = rng.choice(n, size=n // 5, replace=False)
        ijk = np.stack(np.unravel_index(flat, a.extents), axis=1)
        rows = np.concatenate([ijk, rng.integers(0, 10, size=(flat.size, 1))], axis=1).astype(np.int64)
        emit("rows", rows)
        emit("dense", sparse_to_dense(rows, a.extents))
        end()
        return
    pts, labels = random_cloud(rng, a.points, a.extents, a.lo, a.hi, a.floats_per_point)
    dense, in_grid, outside, non_finite = voxelize(pts, labels, a.extents, a.lo, a.hi)
    emit("points", pts)
    emit("labels", labels)
    emit("dense", dense)
    emit("counts", np.array([in_grid, outside, non_finite], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
