"""Oracle for tests/runtime/sampler_ops_test.cpp: PyTorch's grid_sample for the
runtime's channels-last grid_sample graph op.

Per case i (fixed seed): i.x [N, H, W, C] (channels-last), i.grid [N, Ho, Wo, 2]
(normalised coordinates in [-1.5, 1.5], so some points fall outside), and
i.out.<mode>.<padding>.<align> = F.grid_sample of x in NCHW, returned as
[N, Ho, Wo, C], in float64 rounded to float32. Usage: runtime_grid_sample.py --seed S
"""
import argparse

import numpy as np
import torch
import torch.nn.functional as F

from oracle_io import emit, end

SHAPES = [(1, 1, 1, 1, 3, 5), (2, 3, 5, 7, 4, 6), (1, 64, 16, 78, 20, 30), (1, 17, 9, 2, 8, 8)]  # N, C, H, W, Ho, Wo


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, required=True)
    rng = np.random.default_rng(p.parse_args().seed)
    emit("count", np.array([len(SHAPES)], dtype=np.int64))
    for i, (n, c, h, w, ho, wo) in enumerate(SHAPES):
        x = rng.standard_normal((n, h, w, c)).astype(np.float32)
        grid = rng.uniform(-1.5, 1.5, (n, ho, wo, 2)).astype(np.float32)
        emit(f"{i}.x", x)
        emit(f"{i}.grid", grid)
        xt = torch.from_numpy(x).double().permute(0, 3, 1, 2)
        for mode in ("bilinear", "nearest"):
            for padding in ("zeros", "border", "reflection"):
                for align in (0, 1):
                    out = F.grid_sample(xt, torch.from_numpy(grid).double(), mode=mode, padding_mode=padding,
                                        align_corners=bool(align))
                    emit(f"{i}.out.{mode}.{padding}.{align}", out.permute(0, 2, 3, 1).float().numpy())
    end()


if __name__ == "__main__":
    main()
