"""Multi-head deformable sampling of one feature level (mmcv semantics).

`deformable_sample` is mmcv's `multi_scale_deformable_attn_pytorch` for a
single level and batch 1: locations s in [0, 1]^2 of the value map, bilinear
`grid_sample` with align_corners=False, so s maps to pixel coordinates
(s_x * W - 0.5, s_y * H - 0.5); attention weights multiply the samples,
summed over points; heads concatenated head-major.

Padding 'zeros' is upstream's (taps outside the map read 0). 'wrap_x' makes
the map periodic horizontally (column -1 is column W - 1; the 360 degree ERP
image) and keeps zeros vertically: the map is circularly padded by one column
on each side and each x coordinate is reduced modulo W into [-0.5, W - 0.5)
before sampling the padded map, so both bilinear taps land inside it.
A NaN or +-Inf location makes its query's output NaN (grid_sample multiplies
its NaN tap weights by the zero taps; the C++ samplers return 0 there
instead); other queries are unaffected. Huge finite x locations wrap under
wrap_x (to whatever float precision leaves of them) and read 0 under zeros.
"""
import torch
import torch.nn.functional as F


def deformable_sample(value, height, width, locations, weights, padding):
    """Returns: (N, heads * head_dim) sums over points of weights * bilinear(value, locations).

    value: (height * width, heads * head_dim), rows in (y, x) order, x fastest.
    locations: (N, heads, points, 2) normalised [s_x, s_y]; weights: (N, heads, points).
    N = 0 gives an empty (0, heads * head_dim) result. Raises ValueError on inconsistent shapes or an unknown padding.
    """
    n, heads, points, _ = locations.shape
    if value.shape[0] != height * width or value.shape[1] % heads != 0:
        raise ValueError(f"deformable_sample: value {tuple(value.shape)} does not fit "
                         f"{height}x{width} with {heads} heads")
    if tuple(weights.shape) != (n, heads, points):
        raise ValueError(f"deformable_sample: weights {tuple(weights.shape)} != {(n, heads, points)}")
    head_dim = value.shape[1] // heads
    # (H*W, heads*hd) -> (heads, hd, H, W), mmcv's value_l_
    maps = value.t().reshape(heads, head_dim, height, width)
    s_x, s_y = locations[..., 0], locations[..., 1]
    if padding == "wrap_x":
        maps = torch.cat([maps[..., -1:], maps, maps[..., :1]], dim=-1)
        x = torch.remainder(s_x * width, float(width)) - 0.5
        x = torch.where(x >= width - 0.5, x - width, x)
        s_x = (x + 1.5) / (width + 2)
    elif padding != "zeros":
        raise ValueError(f"deformable_sample: padding '{padding}' is not zeros or wrap_x")
    grid = torch.stack([s_x, s_y], -1) * 2 - 1
    # (N, heads, P, 2) -> (heads, N, P, 2); samples (heads, hd, N, P)
    samples = F.grid_sample(maps, grid.transpose(0, 1), mode="bilinear", padding_mode="zeros",
                            align_corners=False)
    out = (samples * weights.permute(1, 0, 2)[:, None]).sum(-1)  # (heads, hd, N)
    return out.reshape(heads * head_dim, n).t()
