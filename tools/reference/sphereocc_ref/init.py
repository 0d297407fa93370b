"""Deterministic seeded initialisation that keeps activations O(1) through the network.

Parity tests compare meaningful numbers only if nothing vanishes or
overflows, and argmax agreement means something only if the labels vary.
Every tensor is drawn from one torch.Generator, in module order:
- conv, linear and embedding weights N(0, 1/fan_in) (embeddings N(0, 1)),
  biases N(0, 0.1^2); the deformable-attention offset biases add upstream's
  init pattern (head h points along angle 2 pi h / heads, point k at k + 1 px);
- DCN offset convs: weight N(0, 0.01/fan_in), bias N(0, 0.5^2): offsets and
  mask logits of about half a pixel / half a unit that vary with the input
  only a little. Input-driven offsets of a pixel make every DCN block amplify
  float rounding (the offsets move with the features they sample), and over
  the 26 DCN blocks of ResNet-101 float32 and float64 forwards then disagree
  by O(1) at C4: no parity test could pass on such weights;
- frozen BN weight U(0.5, 1.5) (U(0.2, 0.6) on the last BN of a residual
  branch, so the residual stream grows slowly), bias N(0, 0.1^2);
  its running statistics are calibrated: a float64, single-threaded forward
  of the backbone on a seeded synthetic image sets each BN's running_mean and
  running_var to its input's per-channel mean and variance, jittered
  (mean + 0.1 std N(0, 1), var exp(0.2 N(0, 1)), var at least 1e-3), so the
  backbone sees the caffe-normalised pixel range and still normalises;
- DCNv3 offset Linears (InternImage): weight N(0, 0.01/fan_in), bias
  N(0, 0.5^2), for the same reason; layer_scale gammas U(0.5, 1.5);
- GroupNorm / LayerNorm weight U(0.5, 1.5), bias N(0, 0.1^2);
- CSRR region_bias N(0, 0.5^2).
Float64 single-threaded calibration makes the weights bit-identical from run
to run and independent of the caller's thread count.
"""
import math

import torch
import torch.nn as nn

from . import images
from .internimage import DCNv3, InternImageLayer
from .model import Bottleneck, BasicBlock, FrozenBatchNorm2d, ModulatedDeformConv2dPack


def _fan_in(weight, transposed):
    if transposed:  # ConvTranspose3d k2 s2: each output voxel sees one tap of each input channel
        return weight.shape[0]
    return weight[0].numel()


def initialise(model, seed):
    """Draws every parameter and BN statistic of `model` from `seed` (see the module doc)."""
    g = torch.Generator().manual_seed(seed)
    model.provenance = f"untrained: seeded initialisation (seed {seed})"

    def normal(t, std, mean=0.0):
        with torch.no_grad():
            t.copy_(torch.randn(t.shape, generator=g) * std + mean)

    def uniform(t, lo, hi):
        with torch.no_grad():
            t.copy_(torch.rand(t.shape, generator=g) * (hi - lo) + lo)

    last_bn, offset_convs = set(), set()
    for m in model.modules():
        if isinstance(m, ModulatedDeformConv2dPack):
            offset_convs.add(id(m.conv_offset))
        if isinstance(m, DCNv3):
            offset_convs.add(id(m.offset))
        if isinstance(m, Bottleneck):
            last_bn.add(id(m.bn3))
        elif isinstance(m, BasicBlock):
            last_bn.add(id(m.bn2))
    for m in model.modules():
        if id(m) in offset_convs:
            continue  # drawn with its DCN
        if isinstance(m, DCNv3):
            normal(m.offset.weight, 0.1 / math.sqrt(_fan_in(m.offset.weight, False)))
            normal(m.offset.bias, 0.5)
        elif isinstance(m, InternImageLayer) and m.layer_scale:
            uniform(m.gamma1, 0.5, 1.5)
            uniform(m.gamma2, 0.5, 1.5)
        if isinstance(m, (nn.Conv2d, nn.Conv3d, nn.ConvTranspose3d, nn.Linear)):
            normal(m.weight, 1 / math.sqrt(_fan_in(m.weight, isinstance(m, nn.ConvTranspose3d))))
            if m.bias is not None:
                normal(m.bias, 0.1)
        elif isinstance(m, ModulatedDeformConv2dPack):
            normal(m.weight, 1 / math.sqrt(_fan_in(m.weight, False)))
            normal(m.conv_offset.weight, 0.1 / math.sqrt(_fan_in(m.conv_offset.weight, False)))
            normal(m.conv_offset.bias, 0.5)
        elif isinstance(m, nn.Embedding):
            normal(m.weight, 1.0)
        elif isinstance(m, FrozenBatchNorm2d):
            uniform(m.weight, *((0.2, 0.6) if id(m) in last_bn else (0.5, 1.5)))
            normal(m.bias, 0.1)
        elif isinstance(m, (nn.GroupNorm, nn.LayerNorm)):
            uniform(m.weight, 0.5, 1.5)
            normal(m.bias, 0.1)
    head = model.pts_bbox_head
    for t in head.transformer:
        normal(t.level_embeds, 1.0)
        normal(t.cams_embeds, 1.0)
    for attention in _deformable_attentions(model):
        _add_offset_pattern(attention)
    for csrr in getattr(head, "csrr", []):
        normal(csrr.region_bias, 0.5)
    _calibrate_backbone(model, g, seed)


def _deformable_attentions(model):
    head = model.pts_bbox_head
    for t in head.transformer:
        for layer in t.encoder.layers:
            yield layer.attentions[0].deformable_attention
    yield from getattr(head, "ser", [])


def _add_offset_pattern(attention):
    heads, points = attention.heads, attention.points
    theta = torch.arange(heads, dtype=torch.float32) * (2 * math.pi / heads)
    direction = torch.stack([theta.cos(), theta.sin()], -1)
    direction = direction / direction.abs().max(-1, keepdim=True)[0]
    pattern = direction[:, None, :] * torch.arange(1, points + 1, dtype=torch.float32)[None, :, None]
    with torch.no_grad():
        attention.sampling_offsets.bias += pattern.reshape(-1)


def _calibrate_backbone(model, g, seed):
    c = model.config
    width, height = min(c.image_width, 512), min(c.image_height, 128)
    x = images.normalise(images.synthetic_image(width, height, seed + 1), c).double()
    backbone = model.img_backbone

    def hook(bn, inputs):
        x = inputs[0]
        mean = x.mean(dim=(0, 2, 3))
        var = x.var(dim=(0, 2, 3), unbiased=False)
        mean = mean + 0.1 * var.sqrt() * torch.randn(mean.shape, generator=g, dtype=torch.float64)
        var = torch.clamp(var * torch.exp(0.2 * torch.randn(var.shape, generator=g, dtype=torch.float64)),
                          min=1e-3)
        bn.running_mean.copy_(mean)
        bn.running_var.copy_(var)

    handles = [m.register_forward_pre_hook(hook) for m in backbone.modules() if isinstance(m, FrozenBatchNorm2d)]
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        backbone.double()
        with torch.no_grad():
            backbone(x)
    finally:
        backbone.float()
        torch.set_num_threads(threads)
        for h in handles:
            h.remove()
