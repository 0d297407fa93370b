"""Checks examples/sampling: usage: samplers_on_your_tensors_check.py SAMPLERS_ON_YOUR_TENSORS.

Rebuilds the example's tensors in numpy (float32) and computes the same
samples with the PyTorch references of the sampler tests: torch's
grid_sample for zeros padding, the five-times-tiled map for the 360° wrap
(tools/sampling_grid_sample.py), mmcv's deformable attention algorithm
(tools/sampling_msda.py) with zeros padding and on the tiled value maps for
the wrap. Every printed value must be within 1e-5 of its largest magnitude;
the wrong-sized span must be reported.
"""
import os
import re
import sys

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from checks import CHECKS  # noqa: E402
import sampling_grid_sample  # noqa: E402
import sampling_msda  # noqa: E402

check = CHECKS.check


def printed(out, what):
    m = re.search(re.escape(what) + r":((?: \S+)+)\n", out)
    check(m is not None, f"{what} not printed")
    return np.array([float(v) for v in m.group(1).split()]) if m else np.array([])


def compare(out, what, want):
    got, want = printed(out, what), np.asarray(want, dtype=np.float64).ravel()
    ok = got.shape == want.shape and np.abs(got - want).max() <= 1e-5 * np.abs(want).max()
    check(ok, f"{what}: {got} vs {want}")


def main():
    out = CHECKS.run().stdout
    print(out)
    c, y, x = np.meshgrid(np.arange(2), np.arange(4), np.arange(8), indexing="ij")
    fmap = (100 * c + 10 * y + x).astype(np.float32)[None]
    s = np.array([[0.99, 0.5], [0.01, 0.5], [0.4, 0.3]], dtype=np.float32)
    grid = (np.float32(2) * s - np.float32(1)).reshape(1, 1, 3, 2)
    with torch.no_grad():
        zeros = F.grid_sample(torch.from_numpy(fmap).double(), torch.from_numpy(grid).double(), mode="bilinear",
                              padding_mode="zeros", align_corners=False).numpy()
    compare(out, "grid_sample zeros [c][point]", zeros)
    compare(out, "grid_sample wrap_x [c][point]",
            sampling_grid_sample.wrap_reference(fmap, grid, "bilinear", "zeros", False, np.float32))

    row, m, d = np.meshgrid(np.arange(32), np.arange(2), np.arange(4), indexing="ij")
    value = (1000 * m + 100 * d + 10 * (row // 8) + row % 8).astype(np.float32)[None]
    loc = np.array([0.98, 0.40, 0.03, 0.60, 0.95, 0.10, 0.99, 0.90, 0.30, 0.50, 0.55, 0.45, 0.20, 0.20, 0.70, 0.80],
                   dtype=np.float32).reshape(1, 2, 2, 1, 2, 2)
    attn = np.array([0.25, 0.75, 0.5, 0.5, 0.9, 0.1, 0.4, 0.6], dtype=np.float32).reshape(1, 2, 2, 1, 2)
    shapes = [(4, 8)]
    a = torch.from_numpy(attn.astype(np.float64))
    with torch.no_grad():
        plain = sampling_msda.msda_from_grids(torch.from_numpy(value.astype(np.float64)), shapes,
                                              sampling_msda.exact_grids(loc, shapes, np.float32), a)
        wrap = sampling_msda.msda_from_grids(
            torch.from_numpy(sampling_msda.tile_value(value.astype(np.float64), shapes, 5)), [(4, 40)],
            sampling_msda.exact_grids(loc, shapes, np.float32, shift_tiles=2, tiles=5), a)
    compare(out, "attention zeros [q][m][d]", plain.numpy())
    compare(out, "attention wrap_x [q][m][d]", wrap.numpy())
    check("a wrong size: grid_sample: input has 10 elements, its shape needs 64" in out, "wrong size not reported")
    CHECKS.finish()


if __name__ == "__main__":
    main()
