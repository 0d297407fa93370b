"""The InternImage backbone (DCNv3) with upstream's state_dict names.

Transcribed from the semantics of OpenGVLab/InternImage
(`classification/models/intern_image.py`, the detection backbone of
`detection/mmdet_custom/models/backbones/intern_image.py`, and
`ops_dcnv3/modules/dcnv3.py` / `ops_dcnv3/functions/dcnv3_func.py`):

- StemLayer `patch_embed`: conv1 (3x3 s2, C/2) -> norm1 -> GELU -> conv2
  (3x3 s2, C) -> norm2; convs with bias.
- `levels.{i}`: blocks `levels.{i}.blocks.{j}` with norm1, dcn, norm2,
  mlp.fc1, mlp.fc2 (and gamma1, gamma2 with layer_scale); the stage-output
  norm `levels.{i}.norm` only without post_norm; `levels.{i}.downsample`
  (conv 3x3 s2 to 2C without bias, norm) on all levels but the last.
- Block: post_norm gives x + norm1(dcn(x)), x + norm2(mlp(x)); otherwise
  x + dcn(norm1(x)), x + mlp(norm2(x)); layer_scale multiplies each branch by
  its gamma (after the norm under post_norm).
- Every LayerNorm has eps 1e-6 and sits in an nn.Sequential, as upstream's
  build_norm_layer builds it: channels-first inputs get a permute at index 0,
  so the stem's and downsample's norms are `<name>.1.*`, the others `<name>.0.*`.
- GELU is the exact (erf) form, nn.GELU().
- The detection forward returns, for each level in out_indices, the level's
  output before its downsample, NCHW.
No classification head (conv_head, head): the backbone ends at the last level.

The feature maps are channels-last (N, H, W, C) inside, as upstream's.
"""
import torch
import torch.nn as nn
import torch.nn.functional as F

LN_EPS = 1e-6


class _ToChannelsLast(nn.Module):
    def forward(self, x):
        return x.permute(0, 2, 3, 1)


class _ToChannelsFirst(nn.Module):
    def forward(self, x):
        return x.permute(0, 3, 1, 2)


def _norm(channels, channels_first, device):
    """upstream's build_norm_layer(channels, 'LN', in_format, 'channels_last'): output channels-last."""
    layers = [_ToChannelsLast()] if channels_first else []
    return nn.Sequential(*layers, nn.LayerNorm(channels, eps=LN_EPS, device=device))


def dcnv3_core(value, offset, mask, group, offset_scale):
    """DCNv3 sampling with the semantics of upstream's dcnv3_core_pytorch (kernel 3, stride 1, pad 1, dilation 1).

    value (N, H, W, C) channels-last, C = group * group_channels; offset
    (N, H, W, group * 9 * 2), per group 9 points of (dx, dy) in pixels;
    mask (N, H, W, group * 9) weights (softmaxed by the caller). Point
    p = 3 * a + b of the 3x3 kernel sits at (dx, dy) = (a - 1, b - 1)
    (x is the slow index, as upstream's meshgrid orders them). Output pixel
    (y, x) samples, for group g and point p, the bilinear value (zero padding,
    align_corners=False) at x + (a - 1) * offset_scale + offset_x * offset_scale,
    and likewise in y, multiplied by the mask, summed over the 9 points.
    Returns: (N, H, W, C). NaN or Inf offsets make their output NaN (grid_sample's
    behaviour); the C++ operator returns the padding result (0) there.
    """
    n, h, w, c = value.shape
    gc = c // group
    # Upstream pads by one pixel and normalises by the padded size; the same
    # sampling positions, in pixel coordinates of the unpadded map, are used here.
    ys = torch.arange(h, dtype=value.dtype, device=value.device)
    xs = torch.arange(w, dtype=value.dtype, device=value.device)
    k = torch.arange(-1, 2, dtype=value.dtype, device=value.device)
    kx, ky = torch.meshgrid(k, k, indexing="ij")  # point p = 3 * a + b: kx = a - 1, ky = b - 1
    kernel = torch.stack([kx.reshape(-1), ky.reshape(-1)], -1)  # (9, 2)
    off = offset.reshape(n, h, w, group, 9, 2)
    px = xs[None, None, :, None, None] + (kernel[:, 0] + off[..., 0]) * offset_scale
    py = ys[None, :, None, None, None] + (kernel[:, 1] + off[..., 1]) * offset_scale
    # grid_sample, align_corners=False: pixel u <-> normalised (2u + 1) / size - 1.
    grid = torch.stack([(2 * px + 1) / w - 1, (2 * py + 1) / h - 1], -1)  # (N, H, W, G, 9, 2)
    grid = grid.permute(0, 3, 1, 2, 4, 5).reshape(n * group, h * w, 9, 2)
    maps = value.permute(0, 3, 1, 2).reshape(n * group, gc, h, w)
    samples = F.grid_sample(maps, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    weights = mask.reshape(n, h, w, group, 9).permute(0, 3, 1, 2, 4).reshape(n * group, 1, h * w, 9)
    out = (samples * weights).sum(-1)  # (N * G, gc, H * W)
    return out.reshape(n, c, h, w).permute(0, 2, 3, 1).contiguous()


class DCNv3(nn.Module):
    """upstream's DCNv3 module (kernel 3, stride 1, pad 1, dilation 1): names dw_conv.{0,1.1}, offset, mask,
    input_proj, output_proj.

    x = input_proj(input); y = GELU(LN(depthwise 3x3 conv(input))) (the LN
    channels-last); offset = offset(y); mask = softmax over each group's 9
    points of mask(y); output_proj(core(x, offset, mask)).
    """

    def __init__(self, channels, group, offset_scale, device=None):
        super().__init__()
        if channels % group:
            raise ValueError(f"DCNv3: channels {channels} not divisible by {group} groups")
        self.group, self.offset_scale = group, offset_scale
        self.dw_conv = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1, groups=channels, device=device),
            _norm(channels, True, device), nn.GELU())
        self.offset = nn.Linear(channels, group * 9 * 2, device=device)
        self.mask = nn.Linear(channels, group * 9, device=device)
        self.input_proj = nn.Linear(channels, channels, device=device)
        self.output_proj = nn.Linear(channels, channels, device=device)

    def forward(self, x):
        n, h, w, _ = x.shape
        value = self.input_proj(x)
        y = self.dw_conv(x.permute(0, 3, 1, 2))
        offset = self.offset(y)
        mask = self.mask(y).reshape(n, h, w, self.group, 9).softmax(-1).reshape(n, h, w, -1)
        return self.output_proj(dcnv3_core(value, offset, mask, self.group, self.offset_scale))


class MLPLayer(nn.Module):
    def __init__(self, channels, hidden, device=None):
        super().__init__()
        self.fc1 = nn.Linear(channels, hidden, device=device)
        self.act = nn.GELU()
        self.fc2 = nn.Linear(hidden, channels, device=device)

    def forward(self, x):
        return self.fc2(self.act(self.fc1(x)))


class InternImageLayer(nn.Module):
    def __init__(self, channels, group, mlp_ratio, layer_scale, post_norm, offset_scale, device=None):
        super().__init__()
        self.post_norm = post_norm
        self.norm1 = _norm(channels, False, device)
        self.dcn = DCNv3(channels, group, offset_scale, device)
        self.norm2 = _norm(channels, False, device)
        self.mlp = MLPLayer(channels, int(channels * mlp_ratio), device)
        self.layer_scale = layer_scale is not None
        if self.layer_scale:
            self.gamma1 = nn.Parameter(torch.full((channels,), float(layer_scale), device=device))
            self.gamma2 = nn.Parameter(torch.full((channels,), float(layer_scale), device=device))

    def forward(self, x):
        a = self.norm1(self.dcn(x)) if self.post_norm else self.dcn(self.norm1(x))
        x = x + (self.gamma1 * a if self.layer_scale else a)
        b = self.norm2(self.mlp(x)) if self.post_norm else self.mlp(self.norm2(x))
        return x + (self.gamma2 * b if self.layer_scale else b)


class InternImageBlock(nn.Module):
    """One level: blocks, the stage norm (without post_norm), the downsample (all but the last level)."""

    def __init__(self, channels, depth, group, downsample, config, device=None):
        super().__init__()
        self.blocks = nn.ModuleList(
            InternImageLayer(channels, group, config.internimage_mlp_ratio, config.internimage_layer_scale,
                             config.internimage_post_norm, config.internimage_offset_scale, device)
            for _ in range(depth))
        if not config.internimage_post_norm:
            self.norm = _norm(channels, False, device)
        self.downsample = DownsampleLayer(channels, device) if downsample else None

    def forward(self, x, record):
        for j, block in enumerate(self.blocks):
            x = block(x)
            record(j, x)
        if hasattr(self, "norm"):
            x = self.norm(x)
        out = x
        if self.downsample is not None:
            x = self.downsample(x)
        return x, out


class DownsampleLayer(nn.Module):
    def __init__(self, channels, device=None):
        super().__init__()
        self.conv = nn.Conv2d(channels, 2 * channels, 3, stride=2, padding=1, bias=False, device=device)
        self.norm = _norm(2 * channels, True, device)

    def forward(self, x):
        return self.norm(self.conv(x.permute(0, 3, 1, 2)))


class StemLayer(nn.Module):
    def __init__(self, channels, device=None):
        super().__init__()
        self.conv1 = nn.Conv2d(3, channels // 2, 3, stride=2, padding=1, device=device)
        self.norm1 = nn.Sequential(_ToChannelsLast(), nn.LayerNorm(channels // 2, eps=LN_EPS, device=device),
                                   _ToChannelsFirst())
        self.act = nn.GELU()
        self.conv2 = nn.Conv2d(channels // 2, channels, 3, stride=2, padding=1, device=device)
        self.norm2 = _norm(channels, True, device)

    def forward(self, x):
        return self.norm2(self.conv2(self.act(self.norm1(self.conv1(x)))))


class InternImage(nn.Module):
    """NCHW image -> the levels of config.internimage_out_indices, NCHW (the detection backbone's outputs).

    `forward(x, dump)` calls dump(name, NCHW tensor) for the stem
    (`backbone.stem`) and every block (`backbone.level{i}.block{j}`).
    """

    def __init__(self, config, device=None):
        super().__init__()
        c = config.internimage_channels
        self.out_indices = tuple(config.internimage_out_indices)
        self.patch_embed = StemLayer(c, device)
        n = len(config.internimage_depths)
        self.levels = nn.ModuleList(
            InternImageBlock(c * 2 ** i, config.internimage_depths[i], config.internimage_groups[i], i < n - 1,
                             config, device)
            for i in range(n))

    def forward(self, x, dump=None):
        record = dump or (lambda name, tensor: None)
        x = self.patch_embed(x)
        record("backbone.stem", x.permute(0, 3, 1, 2))
        outs = []
        for i, level in enumerate(self.levels):
            x, out = level(x, lambda j, t: record(f"backbone.level{i}.block{j}", t.permute(0, 3, 1, 2)))
            if i in self.out_indices:
                outs.append(out.permute(0, 3, 1, 2).contiguous())
        return outs
