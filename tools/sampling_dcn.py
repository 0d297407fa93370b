"""Oracle for tests/sampling/deformable_conv_test.cpp: torchvision's
deform_conv2d with a mask (DCNv2), cross-checked against mmcv's
ModulatedDeformConv2d semantics written out below in numpy (float64).

Cases from a fixed seed: the backbone's DCN layers (ResNet stage 4: 512
channels, stage 3: 256 channels, 3x3, pad 1; on maps smaller than the
model's 16x78 and 32x156 so that the sanitizer build stays quick; the
benchmarks run the full maps), and odd cases with groups, deform groups,
strides, dilations, non-square kernels and bias. Offsets are N(0, 2) pixels,
a third of them rounded to whole or half pixels (exact pixel centres and
edges); masks are in [0, 1]. Everything NCHW, as torchvision takes it; the
test moves it to channels-last. Per case i:
  i.params [stride_h, stride_w, pad_h, pad_w, dil_h, dil_w, groups,
            deform_groups, has_bias]
  i.input [N, C, H, W], i.offset [N, 2 G_d K, Ho, Wo], i.mask [N, G_d K, Ho, Wo]
  i.weight [Co, C / groups, kh, kw], i.bias [Co]
  i.out    torchvision, the case's dtype
  i.mag    torchvision in float64 on |input|, |weight|, |mask| (and |bias|)
  i.mmcv_gap  max |mmcv-semantics numpy - torchvision| / mag, both float64

Usage: sampling_dcn.py --seed S --dtype f4|f8
"""
import numpy as np
import torch
import torchvision

from oracle_io import emit, end
from sampling_oracle import oracle_setup

CASES = [  # N, C, H, W, Co, (kh, kw), stride, pad, dilation, groups, deform_groups, bias
    (1, 512, 8, 20, 512, (3, 3), (1, 1), (1, 1), (1, 1), 1, 1, False),  # stage 4 channels
    (1, 256, 16, 40, 256, (3, 3), (1, 1), (1, 1), (1, 1), 1, 1, False),  # stage 3 channels
    (2, 6, 7, 9, 4, (3, 2), (2, 1), (1, 0), (1, 2), 2, 3, True),
    (1, 5, 4, 6, 3, (1, 1), (1, 1), (0, 0), (1, 1), 1, 1, True),
    (1, 8, 11, 10, 8, (5, 5), (2, 2), (2, 3), (2, 1), 4, 2, True),
    (3, 3, 1, 1, 2, (3, 3), (1, 1), (1, 1), (1, 1), 1, 1, False),
]


def mmcv_reference(x, offset, mask, weight, bias, stride, pad, dilation, groups, deform_groups):
    """mmcv's modulated_deformable_im2col_cpu + GEMM, vectorised, float64."""
    n, c, h, w = x.shape
    co, cg, kh, kw = weight.shape
    ho, wo = offset.shape[2:]
    taps = kh * kw
    cd = c // deform_groups
    columns = np.zeros((n, c, taps, ho, wo))
    oy = np.arange(ho)[:, None] * stride[0] - pad[0]
    ox = np.arange(wo)[None, :] * stride[1] - pad[1]
    for b in range(n):
        for d in range(deform_groups):
            img = x[b, d * cd:(d + 1) * cd]
            for k in range(taps):
                i, j = divmod(k, kw)
                y = oy + i * dilation[0] + offset[b, (d * taps + k) * 2]
                xx = ox + j * dilation[1] + offset[b, (d * taps + k) * 2 + 1]
                inside = (y > -1) & (xx > -1) & (y < h) & (xx < w)
                y0 = np.floor(np.where(inside, y, 0)).astype(np.int64)
                x0 = np.floor(np.where(inside, xx, 0)).astype(np.int64)
                ly, lx = y - y0, xx - x0
                val = np.zeros((cd, ho, wo))
                for dy, dx, wt in ((0, 0, (1 - ly) * (1 - lx)), (0, 1, (1 - ly) * lx), (1, 0, ly * (1 - lx)),
                                   (1, 1, ly * lx)):
                    yy, xi = y0 + dy, x0 + dx
                    ok = inside & (yy >= 0) & (yy <= h - 1) & (xi >= 0) & (xi <= w - 1)
                    v = img[:, np.clip(yy, 0, h - 1), np.clip(xi, 0, w - 1)]
                    val += np.where(ok, wt * v, 0)
                columns[b, d * cd:(d + 1) * cd, k] = val * mask[b, d * taps + k]
    out = np.zeros((n, co, ho, wo))
    cog = co // groups
    for g in range(groups):
        cols = columns[:, g * cg:(g + 1) * cg].reshape(n, cg * taps, ho * wo)
        wg = weight[g * cog:(g + 1) * cog].reshape(cog, cg * taps)
        out[:, g * cog:(g + 1) * cog] = np.einsum("ok,nkp->nop", wg, cols).reshape(n, cog, ho, wo)
    return out + bias.reshape(1, -1, 1, 1)


def main():
    dtype, rng = oracle_setup()
    for i, (n, c, h, w, co, (kh, kw), stride, pad, dil, groups, dgroups, has_bias) in enumerate(CASES):
        ho = (h + 2 * pad[0] - dil[0] * (kh - 1) - 1) // stride[0] + 1
        wo = (w + 2 * pad[1] - dil[1] * (kw - 1) - 1) // stride[1] + 1
        x = rng.standard_normal((n, c, h, w)).astype(dtype)
        offset = 2 * rng.standard_normal((n, 2 * dgroups * kh * kw, ho, wo))
        snap = rng.random(offset.shape) < 1 / 3
        offset = np.where(snap, np.round(2 * offset) / 2, offset).astype(dtype)
        mask = rng.random((n, dgroups * kh * kw, ho, wo)).astype(dtype)
        weight = (rng.standard_normal((co, c // groups, kh, kw)) / np.sqrt(c // groups * kh * kw)).astype(dtype)
        bias = (rng.standard_normal(co) if has_bias else np.zeros(co)).astype(dtype)
        t = {k: torch.from_numpy(v) for k, v in dict(x=x, offset=offset, mask=mask, weight=weight, bias=bias).items()}
        with torch.no_grad():
            out = torchvision.ops.deform_conv2d(t["x"], t["offset"], t["weight"], t["bias"], stride=stride, padding=pad,
                                                dilation=dil, mask=t["mask"])
            d = {k: v.double() for k, v in t.items()}
            mag = torchvision.ops.deform_conv2d(d["x"].abs(), d["offset"], d["weight"].abs(), d["bias"].abs(),
                                                stride=stride, padding=pad, dilation=dil, mask=d["mask"].abs())
            exact = torchvision.ops.deform_conv2d(d["x"], d["offset"], d["weight"], d["bias"], stride=stride,
                                                  padding=pad, dilation=dil, mask=d["mask"])
        mmcv = mmcv_reference(x.astype(np.float64), offset.astype(np.float64), mask.astype(np.float64),
                              weight.astype(np.float64), bias.astype(np.float64), stride, pad, dil, groups, dgroups)
        gap = np.max(np.abs(mmcv - exact.numpy()) / np.maximum(mag.numpy(), 1e-300))
        name = str(i)
        emit(f"{name}.params", np.array([*stride, *pad, *dil, groups, dgroups, int(has_bias)], dtype=np.int64))
        emit(f"{name}.input", x)
        emit(f"{name}.offset", offset)
        emit(f"{name}.mask", mask)
        emit(f"{name}.weight", weight)
        emit(f"{name}.bias", bias)
        emit(f"{name}.out", out.numpy())
        emit(f"{name}.mag", mag.numpy())
        emit(f"{name}.mmcv_gap", np.array([gap]))
    emit("cases", np.array([len(CASES)], dtype=np.int64))
    end()


if __name__ == "__main__":
    main()
