"""Checks examples/grid: usage: compile_time_grid_check.py COMPILE_TIME_GRID.

Writes labelled KITTI (4 floats a point) and nuScenes (5) sweeps from a fixed
seed, with the hard cases of tools/grid_oracle.py (NaN, Inf, points on the
faces, ties, ignored points); the example's .npy must hold exactly the rows
of numpy's voxelisation of the same points (tools/grid_oracle.py) in dense
order, with 255 written as 0, and it must print the oracle's point counts.
Mismatched files, a bad record size and a label above 255 must fail naming
the file.
"""
import os
import re
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402
import grid_oracle  # noqa: E402

check, run = CHECKS.check, CHECKS.run
EXTENTS, LO, HI = (200, 200, 16), (-50.0, -50.0, -5.0), (50.0, 50.0, 3.0)


def main():
    rng = np.random.default_rng(19)
    with tempfile.TemporaryDirectory() as tmp:
        for floats, flag in ((4, ()), (5, ("--nuscenes",))):
            points, labels = grid_oracle.random_cloud(rng, 20000, EXTENTS, LO, HI, floats)
            sweep, label_file, out = (os.path.join(tmp, f"{n}{floats}") for n in ("sweep.bin", "sweep.label", "gt.npy"))
            points.tofile(sweep)
            labels.astype(np.uint32).tofile(label_file)
            r = run(sweep, label_file, out, *flag)
            print(r.stdout)
            dense, in_grid, outside, non_finite = grid_oracle.voxelize(points, labels, EXTENTS, LO, HI)
            check(f"{len(points)} points: {in_grid} in the grid, {outside} outside, {non_finite} not finite"
                  in r.stdout, f"counts differ from {in_grid}, {outside}, {non_finite}")
            rows = np.load(out)
            occupied = np.argwhere(dense.reshape(EXTENTS) != 0)
            want = np.column_stack([occupied, dense[dense != 0]]).astype(np.int64)
            want[want[:, 3] == 255, 3] = 0
            check(rows.dtype == np.int64 and np.array_equal(rows, want), f"{floats}-float rows differ from numpy's")
            check(re.search(rf"{len(want)} occupied voxels of 640000", r.stdout) is not None, "occupied count")
            check("read back: the same volume" in r.stdout, "round trip")

        run(sweep, label_file, out, code=1, contains="sweep.bin5 has 25000 points")  # 5-float records read as 4
        odd = os.path.join(tmp, "odd.bin")
        np.zeros(6, dtype=np.float32).tofile(odd)
        run(odd, label_file, out, code=1, contains="odd.bin: size 24 bytes is not a multiple of the 16-byte record")
        big = os.path.join(tmp, "big.label")
        np.full(len(points), 300, dtype=np.uint32).tofile(big)
        run(sweep, big, out, "--nuscenes", code=1, contains="big.label: voxelize: point 0 has label 300")
        run(sweep, code=2, contains="usage")
    CHECKS.finish()


if __name__ == "__main__":
    main()
