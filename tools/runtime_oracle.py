"""PyTorch oracle for the runtime's ops (tests/runtime/ops_test.cpp).

Emits a suite of cases generated from --seed: case k has `k.params` (int64:
op code then the op's integer parameters), its inputs `k.in0`, `k.in1`, ...
in PyTorch's layouts, and the expected output `k.out` computed by PyTorch
(float32, no_grad). --full adds the full-size SphereOcc shapes of docs/spec.md §4.
The op codes and parameter lists are documented in OPS below; the C++ test
reads the same lists.
"""
import argparse

import numpy as np
import torch
import torch.nn.functional as F
import torchvision

from oracle_io import emit, end
from sampling_dcnv3 import dcnv3_core

# op code: parameter list
OPS = {
    1: "conv2d: n c_in c_out h w k stride padding dilation groups bias",
    2: "conv3d: n c_in c_out d0 d1 d2 k padding bias",
    3: "conv_transpose3d: n c_in c_out d0 d1 d2 bias",
    4: "linear: rows k n bias",
    5: "layer_norm: rows c",
    6: "group_norm: n c groups s0 s1 s2 (s2 = 0 for 2D)",
    7: "softmax: rows n",
    8: "unary: kind (0 relu, 1 silu, 2 sigmoid, 3 gelu) count",
    9: "binary: kind (0 add, 1 sub, 2 mul) rank_a a.. rank_b b..",
    10: "max_pool2d: n c h w k stride padding",
    11: "upsample_nearest: n c factor s0 s1 [s2]",
    12: "composite: n c d0 d1 d2 hidden",
    13: "avg_pool3d: n c d0 d1 d2 k0 k1 k2 s0 s1 s2",
    14: "deform_conv2d (torchvision, mmcv layout): n c_in c_out h w k stride padding dilation groups deform_groups bias",
    15: "dcnv3 core (InternImage's dcnv3_core_pytorch, tools/sampling_dcnv3.py; channels-last in and out): n h w c groups",
    16: "permute: rank shape.. perm..",
}


def randn(g, *shape, scale=1.0):
    return torch.randn(*shape, generator=g) * scale


def cases(full):
    c = [
        (1, [1, 8, 16, 13, 17, 3, 1, 1, 1, 1, 1]),
        (1, [1, 8, 12, 16, 15, 3, 2, 1, 1, 2, 0]),
        (1, [2, 5, 7, 9, 11, 1, 1, 0, 1, 1, 1]),
        (1, [1, 3, 10, 20, 24, 7, 2, 3, 1, 1, 0]),
        (1, [1, 4, 8, 11, 13, 3, 1, 2, 2, 1, 1]),
        (1, [1, 16, 16, 9, 10, 1, 2, 0, 1, 1, 0]),
        (1, [1, 300, 40, 7, 9, 3, 1, 1, 1, 1, 1]),    # C_in > 256: a tap split in depth chunks; a panel tail
        (1, [2, 33, 45, 9, 8, 3, 2, 2, 2, 3, 1]),     # groups of 11 -> 15, stride 2, dilation 2
        (1, [1, 64, 64, 13, 17, 3, 1, 1, 1, 64, 1]),  # depthwise (DCNv3's offset branch)
        (1, [2, 12, 12, 9, 7, 3, 2, 2, 2, 12, 0]),    # depthwise, stride 2, dilation 2
        (2, [1, 8, 16, 6, 7, 5, 3, 1, 0]),
        (2, [1, 6, 10, 4, 5, 3, 1, 0, 1]),
        (2, [2, 3, 4, 3, 3, 3, 3, 1, 1]),
        (2, [1, 20, 37, 5, 6, 7, 3, 1, 1]),           # 37 output channels: a panel and a tail (Winograd)
        (2, [2, 16, 24, 6, 5, 3, 3, 0, 0]),           # Winograd without padding: 4 x 3 x 1 outputs, batch 2
        (1, [2, 48, 40, 13, 10, 3, 1, 1, 1, 1, 1]),   # Winograd: partial tiles, batch 2, channel tails
        (1, [1, 33, 64, 6, 9, 3, 1, 0, 1, 1, 0]),     # Winograd without padding or bias
        (3, [1, 8, 4, 3, 4, 5, 1]),
        (3, [2, 5, 6, 2, 3, 1, 0]),
        (3, [1, 70, 37, 3, 4, 5, 1]),                 # output taps' panels with tails
        (4, [37, 24, 40, 1]),
        (4, [1100, 33, 7, 0]),
        (4, [100, 300, 45, 1]),                       # K > 256: two depth chunks
        (5, [50, 64]),
        (5, [3, 5]),
        (6, [1, 32, 16, 5, 6, 7]),
        (6, [2, 16, 4, 9, 8, 0]),
        (7, [33, 8]),
        (7, [4, 400]),
        (8, [0, 1000]),
        (8, [1, 1000]),
        (8, [2, 1000]),
        (8, [3, 1000]),
        (9, [0, 3, 4, 5, 6, 1, 6]),
        (9, [2, 4, 7, 8, 1, 2, 4, 7, 1, 3, 2]),
        (9, [1, 2, 3, 1, 3, 2, 1, 1]),
        (9, [0, 5, 5000, 8, 1, 2, 2, 5, 5000, 1, 1, 1, 2]),  # the attention's locations: 10 blocks of runs of 2
        (9, [2, 2, 1, 5, 2, 4, 1]),                           # both operands stretched
        (9, [1, 3, 9, 70, 65, 3, 9, 70, 65]),                 # one axis after coalescing, over several blocks
        (9, [2, 1, 1, 2, 300, 7]),                            # a one-element operand
        (10, [1, 3, 17, 15, 3, 2, 1]),
        (10, [2, 4, 8, 9, 2, 2, 0]),
        (11, [1, 5, 2, 6, 7]),
        (11, [1, 3, 2, 3, 4, 2]),
        (12, [1, 16, 4, 5, 3, 24]),
        (13, [1, 3, 10, 10, 4, 5, 5, 2, 5, 5, 2]),
        (13, [2, 4, 7, 6, 5, 3, 2, 2, 2, 1, 3]),
        (14, [1, 8, 12, 9, 11, 3, 1, 1, 1, 1, 1, 0]),
        (14, [2, 8, 8, 7, 6, 3, 2, 1, 1, 2, 2, 1]),
        (14, [1, 6, 4, 10, 9, 3, 1, 2, 2, 1, 3, 1]),
        (15, [1, 9, 13, 64, 4]),
        (15, [2, 5, 7, 48, 3]),
        (16, [5, 1, 6, 70, 5, 10, 0, 4, 1, 2, 3]),   # channels-last to first: a transpose of [2100][10]
        (16, [4, 3, 1, 40, 5, 3, 1, 0, 2]),          # an extent-1 axis; tiles with tails
        (16, [5, 2, 3, 4, 5, 6, 4, 2, 0, 3, 1]),     # no axes merge
        (16, [3, 50, 40, 33, 1, 0, 2]),              # contiguous rows
        (16, [2, 70, 45, 1, 0]),
        (16, [3, 3, 4, 5, 0, 1, 2]),                 # the identity
    ]
    if full:
        c += [
            (1, [1, 512, 512, 64, 312, 3, 1, 1, 1, 1, 1]),  # FPN output conv, stride 8
            (2, [1, 64, 64, 100, 100, 8, 3, 1, 0]),          # encoder level 0
            (2, [1, 128, 128, 50, 50, 4, 3, 1, 0]),          # encoder level 1
            (2, [1, 256, 256, 25, 25, 2, 3, 1, 0]),          # encoder level 2
            (3, [1, 64, 64, 100, 100, 8, 0]),                # decoder upsampling
            (4, [80000, 64, 64, 1]),                         # lifting linear, level 0
            (5, [80000, 64]),
            (14, [1, 256, 256, 32, 156, 3, 1, 1, 1, 1, 1, 0]),  # DCN, backbone stage 3
            (15, [1, 64, 312, 128, 8]),                       # DCNv3, InternImage-T stage 2
        ]
    return c


def run_case(code, p, g):
    if code == 1:
        n, ci, co, h, w, k, s, pad, dil, groups, bias = p
        x = randn(g, n, ci, h, w)
        wt = randn(g, co, ci // groups, k, k, scale=(ci // groups * k * k) ** -0.5)
        b = randn(g, co) if bias else None
        return [x, wt] + ([b] if bias else []), F.conv2d(x, wt, b, s, pad, dil, groups)
    if code == 2:
        n, ci, co, d0, d1, d2, k, pad, bias = p
        x = randn(g, n, ci, d0, d1, d2)
        wt = randn(g, co, ci, k, k, k, scale=(ci * k ** 3) ** -0.5)
        b = randn(g, co) if bias else None
        return [x, wt] + ([b] if bias else []), F.conv3d(x, wt, b, 1, pad)
    if code == 3:
        n, ci, co, d0, d1, d2, bias = p
        x = randn(g, n, ci, d0, d1, d2)
        wt = randn(g, ci, co, 2, 2, 2, scale=ci ** -0.5)
        b = randn(g, co) if bias else None
        return [x, wt] + ([b] if bias else []), F.conv_transpose3d(x, wt, b, stride=2)
    if code == 4:
        rows, k, n, bias = p
        x = randn(g, rows, k)
        wt = randn(g, n, k, scale=k ** -0.5)
        b = randn(g, n) if bias else None
        return [x, wt] + ([b] if bias else []), F.linear(x, wt, b)
    if code == 5:
        rows, c = p
        x = randn(g, rows, c, scale=3.0) + 2.0
        gamma, beta = randn(g, c), randn(g, c)
        return [x, gamma, beta], F.layer_norm(x, (c,), gamma, beta, 1e-5)
    if code == 6:
        n, c, groups, s0, s1, s2 = p
        x = randn(g, n, c, s0, s1, *([s2] if s2 else [])) * 2 + 1
        gamma, beta = randn(g, c), randn(g, c)
        return [x, gamma, beta], F.group_norm(x, groups, gamma, beta, 1e-5)
    if code == 7:
        rows, n = p
        x = randn(g, rows, n, scale=10.0)
        return [x], torch.softmax(x, -1)
    if code == 8:
        kind, count = p
        x = randn(g, count, scale=6.0)
        x[:4] = torch.tensor([0.0, -0.0, 80.0, -80.0])
        fn = [torch.relu, F.silu, torch.sigmoid, F.gelu][kind]
        return [x], fn(x)
    if code == 9:
        kind, ra = p[0], p[1]
        sa = p[2:2 + ra]
        rb = p[2 + ra]
        sb = p[3 + ra:3 + ra + rb]
        a, b = randn(g, *sa), randn(g, *sb)
        return [a, b], [a + b, a - b, a * b][kind]
    if code == 10:
        n, c, h, w, k, s, pad = p
        x = randn(g, n, c, h, w)
        return [x], F.max_pool2d(x, k, s, pad)
    if code == 11:
        n, c, f = p[:3]
        x = randn(g, n, c, *p[3:])
        return [x], F.interpolate(x, scale_factor=f, mode="nearest")
    if code == 12:
        # conv3d 3x3x3 -> GroupNorm -> ReLU -> ConvTranspose3d k2s2 -> Linear over channels
        n, c, d0, d1, d2, hidden = p
        x = randn(g, n, c, d0, d1, d2)
        w1 = randn(g, c, c, 3, 3, 3, scale=(27 * c) ** -0.5)
        gamma, beta = randn(g, c), randn(g, c)
        w2 = randn(g, c, c, 2, 2, 2, scale=c ** -0.5)
        w3, b3 = randn(g, hidden, c, scale=c ** -0.5), randn(g, hidden)
        y = F.conv3d(x, w1, None, 1, 1)
        y = torch.relu(F.group_norm(y, 4, gamma, beta, 1e-5))
        y = F.conv_transpose3d(y, w2, None, stride=2)
        y = F.linear(y.permute(0, 2, 3, 4, 1), w3, b3).permute(0, 4, 1, 2, 3)
        return [x, w1, gamma, beta, w2, w3, b3], y
    if code == 13:
        n, c, d0, d1, d2, k0, k1, k2, s0, s1, s2 = p
        x = randn(g, n, c, d0, d1, d2)
        return [x], F.avg_pool3d(x, (k0, k1, k2), (s0, s1, s2))
    if code == 14:
        n, ci, co, h, w, k, s, pad, dil, groups, dg, bias = p
        x = randn(g, n, ci, h, w)
        wt = randn(g, co, ci // groups, k, k, scale=(ci // groups * k * k) ** -0.5)
        ho, wo = (h + 2 * pad - dil * (k - 1) - 1) // s + 1, (w + 2 * pad - dil * (k - 1) - 1) // s + 1
        offset = randn(g, n, 2 * dg * k * k, ho, wo, scale=2.0)
        mask = torch.sigmoid(randn(g, n, dg * k * k, ho, wo))
        b = randn(g, co) if bias else None
        out = torchvision.ops.deform_conv2d(x, offset, wt, b, stride=s, padding=pad, dilation=dil, mask=mask)
        return [x, offset, mask, wt] + ([b] if bias else []), out
    if code == 15:
        n, h, w, c, groups = p
        x = randn(g, n, h, w, c)
        offset = randn(g, n, h, w, groups * 18, scale=2.0)
        mask = torch.softmax(randn(g, n, h, w, groups, 9), -1).reshape(n, h, w, -1)
        return [x, offset, mask], dcnv3_core(x, offset, mask, (3, 3), (1, 1), (1, 1), (1, 1), groups, 1.0, 0)
    if code == 16:
        rank = p[0]
        x = randn(g, *p[1:1 + rank])
        return [x], x.permute(*p[1 + rank:]).contiguous()
    raise ValueError(code)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(args.seed)
    suite = cases(args.full)
    emit("count", np.array([len(suite)], dtype=np.int64))
    with torch.no_grad():
        for k, (code, params) in enumerate(suite):
            inputs, out = run_case(code, params, g)
            emit(f"{k}.params", np.array([code] + params, dtype=np.int64))
            for i, t in enumerate(inputs):
                emit(f"{k}.in{i}", t.contiguous().numpy())
            emit(f"{k}.out", out.contiguous().numpy())
    end()


if __name__ == "__main__":
    main()
