"""Oracle for tests/sampling/region_gate_test.cpp: CSRR's region gate in
PyTorch (avg_pool3d with kernel = stride = r, softmax over the flattened
regions, nearest interpolation by r, times N) and the gated channel residual
F + G * b.

Cases from a fixed seed: SphereOcc's three levels (100x100x8, 50x50x4,
25x25x2 voxels, r = (5, 5, 2), D = 64 / 128 / 256), odd volumes and regions,
a region as large as the volume (N = 1), and a case with NaN and +-Inf scores.
Per case i: i.volume [3], i.region [3], i.scores [X, Y, Z], i.features
[D, X, Y, Z], i.residual [D], outputs i.pooled, i.weights (flattened),
i.gate [X, Y, Z], i.gated [D, X, Y, Z] in the case's dtype, and the magnitude
i.pooled_mag (mean of |scores|, float64).

Usage: sampling_region_gate.py --seed S --dtype f4|f8
"""
import numpy as np
import torch
import torch.nn.functional as F

from oracle_io import emit, end
from sampling_oracle import oracle_setup

CASES = [  # volume, region, channels
    ((100, 100, 8), (5, 5, 2), 64),
    ((50, 50, 4), (5, 5, 2), 128),
    ((25, 25, 2), (5, 5, 2), 256),
    ((6, 9, 4), (3, 3, 1), 5),
    ((7, 5, 3), (7, 1, 3), 3),
    ((4, 6, 2), (4, 6, 2), 2),
]


def main():
    dtype, rng = oracle_setup()
    cases = list(CASES) + [((6, 4, 2), (3, 2, 1), 2)]
    for i, (volume, region, channels) in enumerate(cases):
        scores = (3 * rng.standard_normal(volume)).astype(dtype)
        if i == len(CASES):  # non-finite scores: -Inf regions, then a NaN
            scores[0:3, 0:2, 0] = -np.inf
            scores[3, 2, 1] = np.nan
        features = rng.standard_normal((channels,) + volume).astype(dtype)
        residual = rng.standard_normal(channels).astype(dtype)
        with torch.no_grad():
            s = torch.from_numpy(scores)[None, None]
            pooled = F.avg_pool3d(s, region, stride=region)
            n = pooled.numel()
            weights = torch.softmax(pooled.flatten(), dim=0)
            gate = n * F.interpolate(weights.view(pooled.shape), scale_factor=region, mode="nearest")[0, 0]
            b = torch.from_numpy(residual).view(-1, 1, 1, 1)
            gated = torch.from_numpy(features) + gate * b
            pooled_mag = F.avg_pool3d(s.double().abs(), region, stride=region)
        name = str(i)
        emit(f"{name}.volume", np.array(volume, dtype=np.int64))
        emit(f"{name}.region", np.array(region, dtype=np.int64))
        emit(f"{name}.scores", scores)
        emit(f"{name}.features", features)
        emit(f"{name}.residual", residual)
        emit(f"{name}.pooled", pooled[0, 0].numpy())
        emit(f"{name}.weights", weights.numpy())
        emit(f"{name}.gate", gate.numpy())
        emit(f"{name}.gated", gated.numpy())
        emit(f"{name}.pooled_mag", pooled_mag[0, 0].numpy())
    emit("cases", np.array([len(cases)], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
