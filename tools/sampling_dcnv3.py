"""Oracle for tests/sampling/dcnv3_test.cpp and tests/model/dcnv3_test.cpp:
InternImage's dcnv3_core_pytorch and its DCNv3 module (ops_dcnv3), written
out below from their published algorithm in torch ops: the input zero-padded
(F.pad's order: the width by pad_h, the height by pad_w), reference points
and the kernel's dilation grid normalised by the padded size, offsets scaled
by offset_scale and the padded size, grid_sample (bilinear, zeros,
align_corners=False) per group, the mask-weighted sum over the points.
Upstream builds its reference points in float32 whatever the input's dtype;
here they are in the input's dtype (the same in float32, exact in float64).

Core cases from a fixed seed: InternImage-T's four stages (64/128/256/512
channels in 4/8/16/32 groups of 16) on odd-sized maps smaller than the
network's, a group width without a register tile, a non-square kernel with
stride, dilation, unequal pads and offset_scale 0.5, remove_center, a batch
of two, a 1x1 map. Offsets are N(0, 2) pixels, a third rounded to whole or
half pixels; masks a softmax over each group's points. Per case i:
  i.params [G, kh, kw, sh, sw, ph, pw, dh, dw, remove_center], i.scale [os]
  i.input [N, H, W, C], i.offset [N, Ho, Wo, G P 2], i.mask [N, Ho, Wo, G P]
  i.out      the transcription in the case's dtype
  i.mag      the same in float64 on |input| and |mask| at the pixel
             coordinates computed in dtype (bounds the rounding)
  i.wrap     horizontal wrap: float64 on the map tiled i.tiles times
             horizontally (enough for every point), the points moved to
             the centre tile
  i.wrapmag  the same on |input| and |mask|
Hostile case "hostile" (the first stage's shape): a fifth of the offsets
NaN, +-Inf, +-1e30 or +-2^31 pixels; hostile.out is the transcription with
those offsets set to 0 and the masks of their samples to 0 (a sample whose
point is not finite or leaves the map gives the padding value, 0).
Module cases (--module, float32): upstream's DCNv3 with random weights under
its state_dict names (input_proj, dw_conv.0 the depthwise 3x3 conv,
dw_conv.1.1 the LayerNorm with eps 1e-6, GELU, offset, mask, output_proj).
Per case m.i: m.i.channels [C, G], m.i.input [N, H, W, C], m.i.<name> for
every weight (PyTorch's layout), m.i.out.

Usage: sampling_dcnv3.py --seed S --dtype f4|f8 [--module]
"""
import sys

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from oracle_io import emit, end
from sampling_oracle import oracle_setup

CORE_CASES = [  # N, H, W, C, G, (kh, kw), (sh, sw), (ph, pw), (dh, dw), offset_scale, remove_center
    (1, 15, 37, 64, 4, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),  # stage 1
    (1, 9, 21, 128, 8, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),  # stage 2
    (1, 7, 13, 256, 16, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),  # stage 3
    (1, 5, 11, 512, 32, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),  # stage 4
    (2, 7, 9, 20, 4, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),  # group width 5
    (1, 11, 10, 24, 3, (5, 3), (2, 1), (1, 2), (1, 2), 0.5, 0),
    (1, 6, 7, 32, 2, (3, 3), (1, 1), (1, 1), (1, 1), 2.0, 1),  # remove_center
    (1, 1, 1, 16, 1, (3, 3), (1, 1), (1, 1), (1, 1), 1.0, 0),
]

MODULE_CASES = [  # N, H, W, C, G
    (1, 12, 29, 64, 4),
    (1, 7, 15, 128, 8),
    (2, 5, 8, 256, 16),
    (1, 3, 6, 512, 32),
]


def out_size(h, w, kernel, stride, pad, dil):
    """Output size of upstream's padded map (the height padded by pad_w)."""
    h_in, w_in = h + 2 * pad[1], w + 2 * pad[0]
    return (h_in - dil[0] * (kernel[0] - 1) - 1) // stride[0] + 1, (w_in - dil[1] * (kernel[1] - 1) - 1) // stride[1] + 1


def sampling_locations(h_in, w_in, h_out, w_out, offset, kernel, stride, dil, group, offset_scale, remove_center):
    """Normalised (x, y) ∈ [0, 1] of the padded map: [N, Ho, Wo, G P, 2]."""
    dtype, n = offset.dtype, offset.shape[0]
    (kh, kw), (sh, sw), (dh, dw) = kernel, stride, dil
    cy, cx = dh * (kh - 1) // 2, dw * (kw - 1) // 2
    ref_y, ref_x = torch.meshgrid(torch.linspace(cy + 0.5, cy + 0.5 + (h_out - 1) * sh, h_out, dtype=dtype),
                                  torch.linspace(cx + 0.5, cx + 0.5 + (w_out - 1) * sw, w_out, dtype=dtype),
                                  indexing="ij")
    ref = torch.stack((ref_x / w_in, ref_y / h_in), -1).reshape(1, h_out, w_out, 1, 2)
    # Kernel points column-major: meshgrid's first axis runs over the columns.
    gx, gy = torch.meshgrid(torch.linspace(-cx, -cx + (kw - 1) * dw, kw, dtype=dtype),
                            torch.linspace(-cy, -cy + (kh - 1) * dh, kh, dtype=dtype), indexing="ij")
    grid = torch.stack((gx / w_in, gy / h_in), -1).reshape(-1, 2)
    if remove_center:
        grid = torch.cat((grid[:(kh * kw - 1) // 2], grid[(kh * kw + 1) // 2:]))
    grid = grid.repeat(group, 1).reshape(1, 1, 1, -1, 2)
    norm = torch.tensor([w_in, h_in], dtype=dtype)
    loc = (ref + grid * offset_scale).repeat(n, 1, 1, 1, 1)
    return loc + offset.reshape(loc.shape) * offset_scale / norm


def sample_groups(value, grids, mask, group):
    """grid_sample of each group's channels at its points, weighted by the mask
    and summed over the points: value [N, H, W, C], grids [N, Ho, Wo, G P, 2]
    in [-1, 1], mask [N, Ho, Wo, G P] -> [N, Ho, Wo, C]."""
    n, h, w, c = value.shape
    _, ho, wo, gp, _ = grids.shape
    points = gp // group
    v = value.reshape(n, h * w, c).transpose(1, 2).reshape(n * group, c // group, h, w)
    g = grids.reshape(n, ho * wo, group, points, 2).transpose(1, 2).flatten(0, 1)
    sampled = F.grid_sample(v, g, mode="bilinear", padding_mode="zeros", align_corners=False)
    m = mask.reshape(n, ho * wo, group, points).transpose(1, 2).reshape(n * group, 1, ho * wo, points)
    return (sampled * m).sum(-1).view(n, c, ho * wo).transpose(1, 2).reshape(n, ho, wo, c)


def dcnv3_core(x, offset, mask, kernel, stride, pad, dil, group, offset_scale, remove_center):
    """dcnv3_core_pytorch on x [N, H, W, C] (pad = (pad_h, pad_w))."""
    xp = F.pad(x, [0, 0, pad[0], pad[0], pad[1], pad[1]])
    _, h_in, w_in, _ = xp.shape
    _, h_out, w_out, _ = offset.shape
    loc = sampling_locations(h_in, w_in, h_out, w_out, offset, kernel, stride, dil, group, offset_scale, remove_center)
    return sample_groups(xp, 2 * loc - 1, mask, group)


def pixels(loc, h_in, w_in, pad, dtype):
    """The unpadded pixel coordinates the C++ core computes in dtype:
    fma((2 s - 1) + 1, n / 2, -0.5) - pad, as float64 [.., 2]."""
    out = np.empty(loc.shape, dtype=np.float64)
    for axis, n, p in ((0, w_in, pad[0]), (1, h_in, pad[1])):
        s = loc[..., axis].numpy()
        g1 = ((dtype(2) * s - dtype(1)) + dtype(1)).astype(dtype)
        pix = (g1.astype(np.longdouble) * np.longdouble(n / 2) - np.longdouble(0.5)).astype(dtype)
        out[..., axis] = (pix - dtype(p)).astype(np.float64)
    return out


def at_pixels(value, pix, mask, group, shift_tiles=0, tiles=1):
    """sample_groups in float64 at pixel coordinates of value (optionally
    moved shift_tiles widths right in value tiled `tiles` times)."""
    _, h, w, _ = value.shape
    v = value.repeat(1, 1, tiles, 1)
    gx = (2 * (pix[..., 0] + shift_tiles * w) + 1) / (tiles * w) - 1
    gy = (2 * pix[..., 1] + 1) / h - 1
    return sample_groups(v, torch.from_numpy(np.stack((gx, gy), -1)), mask, group)


def random_offsets(rng, shape, dtype):
    offset = 2 * rng.standard_normal(shape)
    snap = rng.random(shape) < 1 / 3
    return np.where(snap, np.round(2 * offset) / 2, offset).astype(dtype)


def random_masks(rng, n, ho, wo, group, points, dtype):
    logits = rng.standard_normal((n, ho, wo, group, points))
    return (np.exp(logits) / np.exp(logits).sum(-1, keepdims=True)).reshape(n, ho, wo, -1).astype(dtype)


def core_cases(dtype, rng):
    for i, (n, h, w, c, group, kernel, stride, pad, dil, scale, rc) in enumerate(CORE_CASES):
        ho, wo = out_size(h, w, kernel, stride, pad, dil)
        points = kernel[0] * kernel[1] - rc
        x = rng.standard_normal((n, h, w, c)).astype(dtype)
        offset = random_offsets(rng, (n, ho, wo, group * points * 2), dtype)
        mask = random_masks(rng, n, ho, wo, group, points, dtype)
        t = {k: torch.from_numpy(v) for k, v in dict(x=x, offset=offset, mask=mask).items()}
        name = str(i)
        emit(f"{name}.params", np.array([group, *kernel, *stride, *pad, *dil, rc], dtype=np.int64))
        emit(f"{name}.scale", np.array([scale]))
        emit(f"{name}.input", x)
        emit(f"{name}.offset", offset)
        emit(f"{name}.mask", mask)
        emit(f"{name}.out", dcnv3_core(t["x"], t["offset"], t["mask"], kernel, stride, pad, dil, group, scale, rc).numpy())
        h_in, w_in = h + 2 * pad[1], w + 2 * pad[0]
        loc = sampling_locations(h_in, w_in, ho, wo, t["offset"], kernel, stride, dil, group, scale, rc)
        pix = pixels(loc, h_in, w_in, pad, dtype)
        x64, mask64 = t["x"].double(), t["mask"].double()
        emit(f"{name}.mag", at_pixels(x64.abs(), pix, mask64.abs(), group).numpy())
        # Enough tiles on either side for the farthest point.
        shift = int(np.ceil(max(-pix[..., 0].min(), pix[..., 0].max() - w + 1) / w)) + 1
        emit(f"{name}.tiles", np.array([2 * shift + 1], dtype=np.int64))
        emit(f"{name}.wrap", at_pixels(x64, pix, mask64, group, shift_tiles=shift, tiles=2 * shift + 1).numpy())
        emit(f"{name}.wrapmag",
             at_pixels(x64.abs(), pix, mask64.abs(), group, shift_tiles=shift, tiles=2 * shift + 1).numpy())
    emit("cases", np.array([len(CORE_CASES)], dtype=np.int64))


def hostile_case(dtype, rng):
    n, h, w, c, group, kernel, stride, pad, dil, scale, rc = CORE_CASES[0]
    ho, wo = out_size(h, w, kernel, stride, pad, dil)
    points = kernel[0] * kernel[1]
    x = rng.standard_normal((n, h, w, c)).astype(dtype)
    offset = random_offsets(rng, (n, ho, wo, group * points, 2), dtype)
    mask = random_masks(rng, n, ho, wo, group, points, dtype)
    hostile = np.array([np.nan, np.inf, -np.inf, 1e30, -1e30, 2.0**31, -(2.0**31)])
    bad = rng.random(offset.shape) < 0.2
    offset = np.where(bad, rng.choice(hostile, size=offset.shape), offset).astype(dtype)
    clean = np.where(bad, 0, offset).astype(dtype)
    kept = np.where(bad.any(-1).reshape(mask.shape), 0, mask).astype(dtype)
    emit("hostile.offset", offset.reshape(n, ho, wo, -1))
    emit("hostile.input", x)
    emit("hostile.mask", mask)
    t = [torch.from_numpy(v) for v in (x, clean.reshape(n, ho, wo, -1), kept)]
    emit("hostile.out", dcnv3_core(*t, kernel, stride, pad, dil, group, scale, rc).numpy())
    h_in, w_in = h + 2 * pad[1], w + 2 * pad[0]
    loc = sampling_locations(h_in, w_in, ho, wo, t[1], kernel, stride, dil, group, scale, rc)
    emit("hostile.mag", at_pixels(t[0].double().abs(), pixels(loc, h_in, w_in, pad, dtype), t[2].double(), group).numpy())


class ToChannelsLast(nn.Module):
    def forward(self, x):
        return x.permute(0, 2, 3, 1)


class DCNv3(nn.Module):
    """Upstream's DCNv3 module (kernel 3, stride 1, pad 1, dilation 1,
    LayerNorm, GELU, no center_feature_scale) with the PyTorch core."""

    def __init__(self, channels, group, offset_scale=1.0):
        super().__init__()
        self.group, self.offset_scale = group, offset_scale
        self.dw_conv = nn.Sequential(nn.Conv2d(channels, channels, 3, 1, 1, groups=channels),
                                     nn.Sequential(ToChannelsLast(), nn.LayerNorm(channels, eps=1e-6)), nn.GELU())
        self.offset = nn.Linear(channels, group * 9 * 2)
        self.mask = nn.Linear(channels, group * 9)
        self.input_proj = nn.Linear(channels, channels)
        self.output_proj = nn.Linear(channels, channels)

    def forward(self, x):
        n, h, w, _ = x.shape
        value = self.input_proj(x)
        x1 = self.dw_conv(x.permute(0, 3, 1, 2))
        offset = self.offset(x1)
        mask = F.softmax(self.mask(x1).reshape(n, h, w, self.group, -1), -1).reshape(n, h, w, -1)
        out = dcnv3_core(value, offset, mask, (3, 3), (1, 1), (1, 1), (1, 1), self.group, self.offset_scale, 0)
        return self.output_proj(out)


def random_module(channels, group, seed):
    """Random weights at scales that move the points by about a pixel."""
    torch.manual_seed(seed)
    m = DCNv3(channels, group)
    with torch.no_grad():
        for p in m.parameters():
            p.normal_(0, 1 / np.sqrt(p.shape[-1] if p.dim() > 1 else 4))
        m.dw_conv[0].weight.normal_(0, 1 / 3)
        m.offset.weight.mul_(2)
        m.dw_conv[1][1].weight.add_(1)
    return m


def module_cases(rng):
    for i, (n, h, w, c, group) in enumerate(MODULE_CASES):
        m = random_module(c, group, int(rng.integers(1 << 30)))
        x = torch.from_numpy(rng.standard_normal((n, h, w, c)).astype(np.float32))
        name = f"m.{i}"
        emit(f"{name}.channels", np.array([c, group], dtype=np.int64))
        emit(f"{name}.input", x.numpy())
        for key, value in m.state_dict().items():
            emit(f"{name}.{key}", value.numpy())
        with torch.no_grad():
            emit(f"{name}.out", m(x).numpy())
    emit("m.cases", np.array([len(MODULE_CASES)], dtype=np.int64))


def main():
    module = "--module" in sys.argv
    if module:
        sys.argv.remove("--module")
    dtype, rng = oracle_setup()
    if module:
        module_cases(rng)
    else:
        core_cases(dtype, rng)
        hostile_case(dtype, rng)
    end()


if __name__ == "__main__":
    main()
