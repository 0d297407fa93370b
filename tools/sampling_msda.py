"""Oracle for tests/sampling/deformable_attention_test.cpp: mmcv's
multi_scale_deformable_attn_pytorch (written out below from its published
algorithm: grid_sample per level, align_corners=False, zeros padding).

Cases from a fixed seed: SphereOcc's three lifting levels (8 heads, one level,
dims 8/16/32, points 2/4/8, value maps 64x312, 32x156, 16x78, fewer queries
than the model), a four-level case with odd sizes including a 1x1 map and an
odd head width, and a batched 64-wide case. Sampling locations s are uniform
in [-0.5, 1.5] mixed with exact pixel centres, pixel edges, 0 and 1. Per case:
  i.value [B, S, M, D], i.shapes [L, 2] (h, w), i.start [L],
  i.loc [B, Q, M, L, P, 2], i.attn [B, Q, M, L, P]
  i.out     the PyTorch algorithm in the case's dtype
  i.mag     the algorithm on |value| and |attn| in float64 at the pixel
            coordinates computed in dtype (bounds the rounding)
  i.wrap    horizontal wrap: the algorithm in float64 on every level's map
            tiled five times horizontally, the grid moved to the centre tile
  i.wrapmag the same on |value| and |attn|

Usage: sampling_msda.py --seed S --dtype f4|f8
"""
import numpy as np
import torch
import torch.nn.functional as F

from oracle_io import emit, end
from sampling_oracle import oracle_setup

CASES = [  # B, Q, M, D, P, [(h, w), ...]
    (1, 1500, 8, 8, 2, [(64, 312)]),  # lifting level 0
    (1, 800, 8, 16, 4, [(32, 156)]),  # lifting level 1
    (1, 400, 8, 32, 8, [(16, 78)]),  # lifting level 2
    (2, 37, 3, 5, 3, [(13, 17), (7, 9), (4, 5), (1, 1)]),
    (2, 50, 2, 64, 2, [(9, 40), (5, 20)]),
]


def msda_from_grids(value, shapes, grids, attn, channels_last=False):
    """mmcv's algorithm with the grid (2 s - 1) given per level;
    channels_last keeps each level map in NHWC memory instead of copying it
    to NCHW (bench/peers/sampling_peer.py times both)."""
    bs, _, heads, dim = value.shape
    _, queries, _, levels, points, _ = grids.shape
    value_list = value.split([h * w for h, w in shapes], dim=1)
    sampled = []
    for level, (h, w) in enumerate(shapes):
        if channels_last:
            v = value_list[level].view(bs, h, w, heads, dim).permute(0, 3, 4, 1, 2).reshape(bs * heads, dim, h, w)
            v = v.contiguous(memory_format=torch.channels_last)
        else:
            v = value_list[level].flatten(2).transpose(1, 2).reshape(bs * heads, dim, h, w)
        g = grids[:, :, :, level].transpose(1, 2).flatten(0, 1)
        sampled.append(F.grid_sample(v, g, mode="bilinear", padding_mode="zeros", align_corners=False))
    a = attn.transpose(1, 2).reshape(bs * heads, 1, queries, levels * points)
    out = (torch.stack(sampled, dim=-2).flatten(-2) * a).sum(-1).view(bs, heads * dim, queries)
    return out.transpose(1, 2).contiguous()


def pixel(s, n, dtype):
    """x_pix = fma((2 s - 1) + 1, n / 2, -0.5) evaluated exactly as in dtype."""
    g1 = ((dtype(2) * s - dtype(1)) + dtype(1)).astype(dtype)
    return (g1.astype(np.longdouble) * np.longdouble(n / 2) - np.longdouble(0.5)).astype(dtype)


def exact_grids(loc, shapes, dtype, shift_tiles=0, tiles=1):
    """float64 grids whose pixel coordinates are the dtype ones, optionally
    moved shift_tiles map widths to the right in a map tiled `tiles` times."""
    grids = np.empty(loc.shape, dtype=np.float64)
    for level, (h, w) in enumerate(shapes):
        px = pixel(loc[..., level, :, 0], w, dtype).astype(np.float64) + shift_tiles * w
        py = pixel(loc[..., level, :, 1], h, dtype).astype(np.float64)
        grids[..., level, :, 0] = (2 * px + 1) / (tiles * w) - 1
        grids[..., level, :, 1] = (2 * py + 1) / h - 1
    return torch.from_numpy(grids)


def tile_value(value, shapes, tiles):
    bs, _, heads, dim = value.shape
    parts = []
    for (h, w), part in zip(shapes, np.split(value, np.cumsum([h * w for h, w in shapes])[:-1], axis=1)):
        maps = part.reshape(bs, h, w, heads, dim)
        parts.append(np.tile(maps, (1, 1, tiles, 1, 1)).reshape(bs, h * w * tiles, heads, dim))
    return np.concatenate(parts, axis=1)


def special_locations(n):
    i = np.arange(-1, n + 1, dtype=np.float64)
    return np.concatenate([(i + 0.5) / n, i / n, [0.0, 1.0]])


def main():
    dtype, rng = oracle_setup()
    for i, (b, q, m, d, p, shapes) in enumerate(CASES):
        rows = sum(h * w for h, w in shapes)
        levels = len(shapes)
        value = rng.standard_normal((b, rows, m, d)).astype(dtype)
        loc = rng.uniform(-0.5, 1.5, size=(b, q, m, levels, p, 2))
        for level, (h, w) in enumerate(shapes):
            for axis, n in ((0, w), (1, h)):
                pick = rng.random(size=(b, q, m, p)) < 0.3
                loc[:, :, :, level, :, axis] = np.where(pick, rng.choice(special_locations(n), size=pick.shape),
                                                        loc[:, :, :, level, :, axis])
        loc = loc.astype(dtype)
        logits = rng.standard_normal((b, q, m, levels * p))
        attn = (np.exp(logits) / np.exp(logits).sum(-1, keepdims=True)).reshape(b, q, m, levels, p).astype(dtype)
        name = str(i)
        emit(f"{name}.value", value)
        emit(f"{name}.shapes", np.array(shapes, dtype=np.int64))
        emit(f"{name}.start", np.concatenate([[0], np.cumsum([h * w for h, w in shapes])[:-1]]).astype(np.int64))
        emit(f"{name}.loc", loc)
        emit(f"{name}.attn", attn)
        t_value, t_attn = torch.from_numpy(value), torch.from_numpy(attn)
        with torch.no_grad():
            emit(f"{name}.out", msda_from_grids(t_value, shapes, 2 * torch.from_numpy(loc) - 1, t_attn).numpy())
            grids = exact_grids(loc, shapes, dtype)
            emit(f"{name}.mag", msda_from_grids(t_value.double().abs(), shapes, grids, t_attn.double().abs()).numpy())
            tiles = 5
            wide = [(h, w * tiles) for h, w in shapes]
            grids = exact_grids(loc, shapes, dtype, shift_tiles=2, tiles=tiles)
            tiled = torch.from_numpy(tile_value(value.astype(np.float64), shapes, tiles))
            emit(f"{name}.wrap", msda_from_grids(tiled, wide, grids, t_attn.double()).numpy())
            emit(f"{name}.wrapmag", msda_from_grids(tiled.abs(), wide, grids, t_attn.double().abs()).numpy())
    emit("cases", np.array([len(CASES)], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
