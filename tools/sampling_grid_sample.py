"""Oracle for tests/sampling/grid_sample_test.cpp: PyTorch's grid_sample.

Generates cases from a fixed seed (map shapes including SphereOcc's level
maps, odd and degenerate sizes; grid coordinates s in [-0.5, 1.5] mixed with
exact pixel centres, pixel edges and +-1) and emits, per case i:
  i.input [N, C, H, W], i.grid [N, Ho, Wo, 2]
  i.out.<mode>.<padding>.<align>   torch grid_sample, same dtype
  i.mag.<padding>.<align>          grid_sample(|input|) in float64 at the pixel
                                   coordinates computed in dtype: the sum of
                                   |weight * value| that bounds rounding
  i.wrap.<mode>.<vertical>.<align> the 360-degree wrap reference: bilinear is
                                   torch grid_sample (float64) on the map tiled
                                   five times horizontally with the grid moved
                                   to the centre tile; nearest is an explicit
                                   numpy gather (round half to even, then the
                                   column index mod W)
  i.wrapmag.<vertical>.<align>     the bilinear wrap reference on |input|
Case "nan" has NaN and +-Inf stored in the input (torch propagates them).

Usage: sampling_grid_sample.py --seed S --dtype f4|f8
"""
import numpy as np
import torch
import torch.nn.functional as F

from oracle_io import emit, end
from sampling_oracle import oracle_setup

SHAPES = [  # N, C, H, W, Ho, Wo
    (1, 1, 1, 1, 7, 9),
    (2, 3, 5, 7, 11, 13),
    (1, 5, 1, 9, 4, 25),
    (3, 17, 13, 2, 8, 8),
    (1, 64, 64, 312, 40, 50),  # SphereOcc level 0 value map (D = 64)
    (1, 33, 16, 78, 30, 30),  # level 2 map size, odd channel count
]
PADDINGS = ["zeros", "border", "reflection"]
MODES = ["bilinear", "nearest"]


def special_coordinates(n):
    """Grid values that land exactly on pixel centres and edges of an n-pixel
    axis under both align_corners conventions, and the ends of [-1, 1]."""
    i = np.arange(-1, n + 1, dtype=np.float64)
    values = [(2 * i + 1) / n - 1, 2 * i / n - 1, [-1.0, 1.0, 0.0]]
    if n > 1:
        values += [2 * i / (n - 1) - 1, (2 * i + 1) / (n - 1) - 1]
    return np.concatenate(values)


def make_grid(rng, n, ho, wo, h, w, dtype):
    count = n * ho * wo
    s = rng.uniform(-0.5, 1.5, size=(count, 2))
    g = 2 * s - 1
    special = rng.random(size=(count, 2)) < 0.4
    sx, sy = special_coordinates(w), special_coordinates(h)
    g[:, 0] = np.where(special[:, 0], rng.choice(sx, size=count), g[:, 0])
    g[:, 1] = np.where(special[:, 1], rng.choice(sy, size=count), g[:, 1])
    return g.reshape(n, ho, wo, 2).astype(dtype)


def pixel(g, n, align, dtype):
    """The pixel coordinate exactly as the kernels compute it in dtype
    (align_corners=False fused: fma(g + 1, n / 2, -0.5), one rounding)."""
    g1 = (g + dtype(1)).astype(dtype)
    if align:
        return (g1 * dtype((n - 1) / 2)).astype(dtype)
    exact = g1.astype(np.longdouble) * np.longdouble(n / 2) - np.longdouble(0.5)
    return exact.astype(dtype)


def normalised(p, n, align):
    """The float64 grid value whose pixel coordinate is p (inverse of pixel)."""
    if align:
        return 2 * p / (n - 1) - 1 if n > 1 else np.zeros_like(p)
    return (2 * p + 1) / n - 1


def wrap_reference(inp, grid, mode, vertical, align, dtype):
    n_, c, h, w = inp.shape
    px = pixel(grid[..., 0], w, align, dtype).astype(np.float64)
    if mode == "nearest":
        py = pixel(grid[..., 1], h, align, dtype).astype(np.float64)
        if vertical == "border":
            py = np.clip(py, 0, h - 1)
        cols = np.mod(np.rint(px), w).astype(np.int64)
        rows = np.rint(py)
        inside = (rows >= 0) & (rows < h)
        rows = np.where(inside, rows, 0).astype(np.int64)
        out = np.zeros((n_, c) + grid.shape[1:3], dtype=np.float64)
        for b in range(n_):
            out[b] = np.where(inside[b], inp[b][:, rows[b], cols[b]], 0)
        return out
    # The float64 grid reproduces the pixel coordinates the kernels compute in
    # dtype (x moved to the centre tile), so the reference differs from them
    # only by float64 rounding.
    tiles = 5
    tiled = torch.from_numpy(np.tile(inp.astype(np.float64), (1, 1, 1, tiles)))
    gx = normalised(px + 2 * w, tiles * w, align)
    gy = normalised(pixel(grid[..., 1], h, align, dtype).astype(np.float64), h, align)
    g = np.stack([gx, gy], axis=-1)
    with torch.no_grad():
        return F.grid_sample(tiled, torch.from_numpy(g), mode="bilinear", padding_mode=vertical,
                             align_corners=align).numpy()


def exact_grid(inp, grid, align, dtype):
    """The float64 grid whose pixel coordinates are those computed in dtype."""
    h, w = inp.shape[2:]
    gx = normalised(pixel(grid[..., 0], w, align, dtype).astype(np.float64), w, align)
    gy = normalised(pixel(grid[..., 1], h, align, dtype).astype(np.float64), h, align)
    return torch.from_numpy(np.stack([gx, gy], axis=-1))


def emit_case(name, inp, grid, dtype, wrap):
    emit(f"{name}.input", inp)
    emit(f"{name}.grid", grid)
    t_inp, t_grid = torch.from_numpy(inp), torch.from_numpy(grid)
    with torch.no_grad():
        for mode in MODES:
            for padding in PADDINGS:
                for align in (0, 1):
                    out = F.grid_sample(t_inp, t_grid, mode=mode, padding_mode=padding, align_corners=bool(align))
                    emit(f"{name}.out.{mode}.{padding}.{align}", out.numpy())
                    if mode == "bilinear":
                        mag = F.grid_sample(t_inp.double().abs(), exact_grid(inp, grid, bool(align), dtype),
                                            mode=mode, padding_mode=padding, align_corners=bool(align))
                        emit(f"{name}.mag.{padding}.{align}", mag.numpy())
    if wrap:
        for mode in MODES:
            for vertical in ("zeros", "border"):
                for align in (0, 1):
                    emit(f"{name}.wrap.{mode}.{vertical}.{align}",
                         wrap_reference(inp, grid, mode, vertical, bool(align), dtype))
                    if mode == "bilinear":
                        emit(f"{name}.wrapmag.{vertical}.{align}",
                             wrap_reference(np.abs(inp), grid, mode, vertical, bool(align), dtype))


def main():
    dtype, rng = oracle_setup()
    for i, (n, c, h, w, ho, wo) in enumerate(SHAPES):
        inp = rng.standard_normal((n, c, h, w)).astype(dtype)
        emit_case(str(i), inp, make_grid(rng, n, ho, wo, h, w, dtype), dtype, wrap=True)
    n, c, h, w, ho, wo = 2, 3, 6, 5, 9, 10
    inp = rng.standard_normal((n, c, h, w)).astype(dtype)
    for value in (np.nan, np.inf, -np.inf):
        inp.reshape(-1)[rng.integers(0, inp.size, size=3)] = value
    emit_case("nan", inp, make_grid(rng, n, ho, wo, h, w, dtype), dtype, wrap=False)
    emit("cases", np.array([len(SHAPES)], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
