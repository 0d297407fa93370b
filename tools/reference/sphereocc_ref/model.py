"""The SphereOcc forward pass of docs/spec.md §4 as a PyTorch module tree.

Module and parameter names are upstream SurroundOcc's state_dict names
(mmdet ResNet and FPN, OccHead, PerceptionTransformer, OccEncoder, OccLayer,
SpatialCrossAttention, MSDeformableAttention3D, mmcv FFN), so a checkpoint
trained upstream loads by name; CSRR lives under `pts_bbox_head.csrr.{l}` and
SER under `pts_bbox_head.ser.{l}`. Batch size is 1 (one ERP image).

Layouts: images and feature maps NCHW; voxel volumes (C, X, Y, Z) (PyTorch's
Conv3d sees D = X, H = Y, W = Z, as upstream's permute(0, 4, 3, 2, 1));
queries (N, D) in (z, y, x) order, x fastest.

Every constructor takes `device`, so the full model can be built on the
'meta' device to count its parameters without allocating them.
"""
import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision

from . import geometry
from .config import RESNET_STAGES
from .internimage import InternImage
from .sampling import deformable_sample


# --- Backbone: mmdet ResNet, caffe style, frozen BN, DCNv2 -------------------

class FrozenBatchNorm2d(nn.Module):
    """BatchNorm2d in eval mode with frozen statistics, eps 1e-5 (mmdet's BN2d, requires_grad=False).

    weight and bias are parameters (they are counted; the paper's count
    includes them), running_mean and running_var are buffers (not counted).
    y = (x - running_mean) / sqrt(running_var + eps) * weight + bias.
    """

    def __init__(self, channels, device=None):
        super().__init__()
        self.weight = nn.Parameter(torch.ones(channels, device=device), requires_grad=False)
        self.bias = nn.Parameter(torch.zeros(channels, device=device), requires_grad=False)
        self.register_buffer("running_mean", torch.zeros(channels, device=device))
        self.register_buffer("running_var", torch.ones(channels, device=device))

    def forward(self, x):
        scale = self.weight * torch.rsqrt(self.running_var + 1e-5)
        shift = self.bias - self.running_mean * scale
        return x * scale[None, :, None, None] + shift[None, :, None, None]


class ModulatedDeformConv2dPack(nn.Module):
    """DCNv2 with mmcv's ModulatedDeformConv2dPack semantics (deform_groups 1, no bias).

    conv_offset (a 3x3 Conv2d with bias, 3 * 9 outputs) gives o1, o2, m =
    chunk(out, 3); offset = cat(o1, o2) holds (dy, dx) of tap k = i * 3 + j in
    channels (2k, 2k + 1), mask = sigmoid(m) channel k. torchvision's
    deform_conv2d reads offset and mask in this same layout (mmcv's own MLU
    path hands them to it unchanged; tests/reference checks it against a
    direct evaluation of mmcv's CPU kernel). Taps outside the map read 0.
    """

    def __init__(self, in_channels, out_channels, stride=1, device=None):
        super().__init__()
        self.stride = stride
        self.weight = nn.Parameter(torch.empty(out_channels, in_channels, 3, 3, device=device))
        self.conv_offset = nn.Conv2d(in_channels, 27, 3, stride=stride, padding=1, bias=True, device=device)

    def forward(self, x):
        o1, o2, m = torch.chunk(self.conv_offset(x), 3, dim=1)
        return torchvision.ops.deform_conv2d(x, torch.cat([o1, o2], 1), self.weight, None,
                                             stride=self.stride, padding=1, mask=torch.sigmoid(m))


def _conv(cin, cout, k, stride=1, device=None):
    return nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2, bias=False, device=device)


class BasicBlock(nn.Module):
    """mmdet's BasicBlock (ResNet-18/34): two 3x3 convs, stride on the first.

    `dcn` is taken for the common block signature; Config.validate rejects
    DCN on BasicBlocks, as mmdet has none.
    """
    expansion = 1

    def __init__(self, inplanes, planes, stride, downsample, dcn, device=None):
        super().__init__()
        self.conv1 = _conv(inplanes, planes, 3, stride, device)
        self.bn1 = FrozenBatchNorm2d(planes, device)
        self.conv2 = _conv(planes, planes, 3, 1, device)
        self.bn2 = FrozenBatchNorm2d(planes, device)
        self.downsample = downsample

    def forward(self, x):
        out = F.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        identity = x if self.downsample is None else self.downsample(x)
        return F.relu(out + identity)


class Bottleneck(nn.Module):
    """Caffe style: the stride is on conv1 (1x1); conv2 is DCNv2 when `dcn`."""
    expansion = 4

    def __init__(self, inplanes, planes, stride, downsample, dcn, device=None):
        super().__init__()
        self.conv1 = _conv(inplanes, planes, 1, stride, device)
        self.bn1 = FrozenBatchNorm2d(planes, device)
        self.conv2 = (ModulatedDeformConv2dPack(planes, planes, 1, device) if dcn
                      else _conv(planes, planes, 3, 1, device))
        self.bn2 = FrozenBatchNorm2d(planes, device)
        self.conv3 = _conv(planes, planes * 4, 1, 1, device)
        self.bn3 = FrozenBatchNorm2d(planes * 4, device)
        self.downsample = downsample

    def forward(self, x):
        out = F.relu(self.bn1(self.conv1(x)))
        out = F.relu(self.bn2(self.conv2(out)))
        out = self.bn3(self.conv3(out))
        identity = x if self.downsample is None else self.downsample(x)
        return F.relu(out + identity)


class ResNet(nn.Module):
    """mmdet ResNet (7x7 stem, max pool, 4 stages); returns C3, C4, C5 (out_indices 1, 2, 3)."""

    def __init__(self, config, device=None):
        super().__init__()
        kind, blocks = RESNET_STAGES[config.depth]
        block = Bottleneck if kind == "bottleneck" else BasicBlock
        self.conv1 = nn.Conv2d(3, config.stem_channels, 7, stride=2, padding=3, bias=False, device=device)
        self.bn1 = FrozenBatchNorm2d(config.stem_channels, device)
        inplanes = config.stem_channels
        for i, n in enumerate(blocks):
            planes = config.base_channels * 2 ** i
            stride = 1 if i == 0 else 2
            layers = []
            for b in range(n):
                downsample = None
                if b == 0 and (stride != 1 or inplanes != planes * block.expansion):
                    downsample = nn.Sequential(_conv(inplanes, planes * block.expansion, 1, stride, device),
                                               FrozenBatchNorm2d(planes * block.expansion, device))
                layers.append(block(inplanes, planes, stride if b == 0 else 1, downsample,
                                    config.stage_with_dcn[i], device))
                inplanes = planes * block.expansion
            self.add_module(f"layer{i + 1}", nn.Sequential(*layers))

    def forward(self, x):
        x = F.max_pool2d(F.relu(self.bn1(self.conv1(x))), 3, stride=2, padding=1)
        c2 = self.layer1(x)
        c3 = self.layer2(c2)
        c4 = self.layer3(c3)
        return [c3, c4, self.layer4(c4)]


# --- Neck: mmdet FPN ---------------------------------------------------------

class ConvModule(nn.Module):
    """mmcv ConvModule without norm and activation: the names `.conv.weight`, `.conv.bias`."""

    def __init__(self, cin, cout, k, device=None):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, padding=k // 2, bias=True, device=device)

    def forward(self, x):
        return self.conv(x)


class FPN(nn.Module):
    """Lateral 1x1, top-down nearest x2 upsampling and add, 3x3 output convs; 3 outputs."""

    def __init__(self, in_channels, out_channels, device=None):
        super().__init__()
        self.lateral_convs = nn.ModuleList(ConvModule(c, out_channels, 1, device) for c in in_channels)
        self.fpn_convs = nn.ModuleList(ConvModule(out_channels, out_channels, 3, device) for _ in in_channels)

    def forward(self, feats):
        laterals = [conv(f) for conv, f in zip(self.lateral_convs, feats)]
        for i in range(len(laterals) - 1, 0, -1):
            laterals[i - 1] = laterals[i - 1] + F.interpolate(laterals[i], size=laterals[i - 1].shape[2:],
                                                              mode="nearest")
        return [conv(p) for conv, p in zip(self.fpn_convs, laterals)]


# --- Initial lifting: PerceptionTransformer / OccEncoder / OccLayer ----------

class MSDeformableAttention3D(nn.Module):
    """Deformable attention, 1 level: offsets rows (head, point, xy), softmax over points.

    Offsets are in pixels of the value map, divided by [W_l, H_l]; no output
    projection of its own (SpatialCrossAttention applies it).
    """

    def __init__(self, dims, heads, points, device=None):
        super().__init__()
        self.heads, self.points = heads, points
        self.sampling_offsets = nn.Linear(dims, heads * points * 2, device=device)
        self.attention_weights = nn.Linear(dims, heads * points, device=device)
        self.value_proj = nn.Linear(dims, dims, device=device)

    def forward(self, query, value, height, width, reference, padding):
        n = query.shape[0]
        offsets = self.sampling_offsets(query).view(n, self.heads, self.points, 2)
        weights = self.attention_weights(query).view(n, self.heads, self.points).softmax(-1)
        normaliser = torch.tensor([width, height], dtype=query.dtype, device=query.device)
        locations = reference[:, None, None, :] + offsets / normaliser
        return deformable_sample(self.value_proj(value), height, width, locations, weights, padding)


class SpatialCrossAttention(nn.Module):
    """Attention for visible queries only; invisible ones get 0, then output_proj + residual for all."""

    def __init__(self, dims, heads, points, device=None):
        super().__init__()
        self.deformable_attention = MSDeformableAttention3D(dims, heads, points, device)
        self.output_proj = nn.Linear(dims, dims, device=device)

    def forward(self, query, value, height, width, reference, visible, padding):
        slots = torch.zeros_like(query)
        index = visible.nonzero().squeeze(-1)
        if index.numel():
            slots[index] = self.deformable_attention(query[index], value, height, width, reference[index],
                                                     padding)
        return self.output_proj(slots) + query


class FFN(nn.Module):
    """mmcv FFN, 2 fcs: Linear -> ReLU -> Linear, plus the input (names layers.0.0, layers.1)."""

    def __init__(self, dims, hidden, device=None):
        super().__init__()
        self.layers = nn.Sequential(nn.Sequential(nn.Linear(dims, hidden, device=device), nn.ReLU()),
                                    nn.Linear(hidden, dims, device=device))

    def forward(self, x):
        return x + self.layers(x)


def _conv3d_block(cin, cout, groups, device=None):
    return nn.Sequential(nn.Conv3d(cin, cout, 3, padding=1, bias=False, device=device),
                         nn.GroupNorm(groups, cout, device=device), nn.ReLU())


class OccLayer(nn.Module):
    """cross_attn -> norm -> ffn -> norm -> conv (two Conv3d-GN-ReLU, plus residual)."""

    def __init__(self, config, level, device=None):
        super().__init__()
        d = config.embed_dims[level]
        self.shape = config.grid_levels[level]
        self.attentions = nn.ModuleList([SpatialCrossAttention(d, config.num_heads, config.num_points[level],
                                                               device)])
        self.ffns = nn.ModuleList([FFN(d, config.ffn_dims[level], device)])
        self.norms = nn.ModuleList([nn.LayerNorm(d, device=device), nn.LayerNorm(d, device=device)])
        self.deblock = nn.ModuleList([_conv3d_block(d, d, config.gn_groups, device) for _ in range(2)])

    def forward(self, query, value, height, width, reference, visible, padding):
        query = self.norms[0](self.attentions[0](query, value, height, width, reference, visible, padding))
        query = self.norms[1](self.ffns[0](query))
        volume = queries_to_volume(query, self.shape)
        for block in self.deblock:
            volume = block(volume)
        return query + volume_to_queries(volume)


class OccEncoder(nn.Module):
    def __init__(self, config, level, device=None):
        super().__init__()
        self.layers = nn.ModuleList(OccLayer(config, level, device) for _ in range(config.num_layers[level]))

    def forward(self, query, value, height, width, reference, visible, padding):
        for layer in self.layers:
            query = layer(query, value, height, width, reference, visible, padding)
        return query


class PerceptionTransformer(nn.Module):
    """One level's lifting: value = V_l flattened + cams_embeds[0] + level_embeds[0].

    upstream's reference_points Linear is unused there and not part of this model.
    """

    def __init__(self, config, level, device=None):
        super().__init__()
        d = config.embed_dims[level]
        self.level_embeds = nn.Parameter(torch.empty(config.num_feature_levels, d, device=device))
        self.cams_embeds = nn.Parameter(torch.empty(config.num_cams, d, device=device))
        self.encoder = OccEncoder(config, level, device)

    def forward(self, features, queries, reference, visible, padding):
        _, d, height, width = features.shape
        value = features[0].reshape(d, height * width).t() + self.cams_embeds[0] + self.level_embeds[0]
        return self.encoder(queries, value, height, width, reference, visible, padding)


def queries_to_volume(queries, shape):
    """(N, D) in (z, y, x) order -> (1, D, X, Y, Z)."""
    x, y, z = shape
    return queries.reshape(z, y, x, -1).permute(3, 2, 1, 0)[None]


def volume_to_queries(volume):
    """(1, D, X, Y, Z) -> (N, D) in (z, y, x) order."""
    return volume[0].permute(3, 2, 1, 0).reshape(-1, volume.shape[1])


# --- CSRR and SER ------------------------------------------------------------

class CSRR(nn.Module):
    """Cartesian-Spherical Representation Remodeling of one level (paper §CSRR).

    E = ReLU(coord_embed(C)), S = saliency([F; E]), R = AvgPool_r(S),
    A = softmax over all regions, G = N * nearest-upsample(A),
    F_bar = F + G * region_bias (a D-vector broadcast over voxels).
    """

    def __init__(self, config, level, device=None):
        super().__init__()
        d, k = config.embed_dims[level], config.csrr_kernel
        self.region = config.csrr_regions[level]
        self.coord_embed = nn.Conv3d(6, config.csrr_dims, 1, device=device)
        self.saliency = nn.Conv3d(d + config.csrr_dims, 1, k, padding=k // 2, device=device)
        self.region_bias = nn.Parameter(torch.empty(d, device=device))

    def forward(self, volume, descriptor, record=None):
        """`record(gain)`, when given, sees G as (1, X, Y, Z)."""
        embed = F.relu(self.coord_embed(descriptor[None]))
        score = self.saliency(torch.cat([volume, embed], 1))
        regions = F.avg_pool3d(score, self.region, stride=self.region)
        count = regions.numel()
        attention = regions.reshape(-1).softmax(0).reshape(regions.shape)
        gain = count * attention
        for axis, r in zip((2, 3, 4), self.region):
            gain = gain.repeat_interleave(r, dim=axis)
        if record:
            record(gain[0])
        return volume + gain * self.region_bias[None, :, None, None, None]


class SER(MSDeformableAttention3D):
    """Spherical Evidence Re-querying of one level (paper §SER); every voxel is re-queried.

    q~ = q + pos_embed(t) (Linear -> SiLU -> Linear, hidden width D); the
    deformable attention of the lifting (offsets and softmax weights from q~)
    samples value_proj(V_l) (no embeddings) around the lifting's reference
    points; then output_proj, plus the residual.
    """

    def __init__(self, config, level, device=None):
        d = config.embed_dims[level]
        super().__init__(d, config.num_heads, config.num_points[level], device)
        inputs = 4 if config.ser_descriptor == "rtz" else 3
        self.pos_embed = nn.Sequential(nn.Linear(inputs, d, device=device), nn.SiLU(),
                                       nn.Linear(d, d, device=device))
        self.output_proj = nn.Linear(d, d, device=device)

    def forward(self, queries, descriptor, features, reference, padding):
        _, d, height, width = features.shape
        value = features[0].reshape(d, height * width).t()
        evidence = super().forward(queries + self.pos_embed(descriptor), value, height, width, reference, padding)
        return queries + self.output_proj(evidence)


# --- Head: OccHead -----------------------------------------------------------

class OccHead(nn.Module):
    def __init__(self, config, device=None):
        super().__init__()
        self.config = config
        n = config.levels
        self.transformer = nn.ModuleList(PerceptionTransformer(config, l, device) for l in range(n))
        self.deblocks = nn.ModuleList()
        for cin, cout, stride in zip(config.conv_input, config.conv_output, config.upsample_strides):
            conv = (nn.ConvTranspose3d(cin, cout, 2, stride=2, bias=False, device=device) if stride == 2
                    else nn.Conv3d(cin, cout, 3, padding=1, bias=False, device=device))
            self.deblocks.append(nn.Sequential(conv, nn.GroupNorm(config.gn_groups, cout, device=device),
                                               nn.ReLU()))
        self.occ = nn.ModuleList(nn.Conv3d(config.conv_output[i], config.num_classes, 1, bias=False, device=device)
                                 for i in config.out_indices)
        self.volume_embedding = nn.ModuleList(
            nn.Embedding(x * y * z, config.embed_dims[l], device=device)
            for l, (x, y, z) in enumerate(config.grid_levels))
        self.transfer_conv = nn.ModuleList(
            nn.Sequential(nn.Conv2d(config.fpn_channels, d, 1, bias=True, device=device), nn.ReLU())
            for d in config.embed_dims)
        if config.csrr:
            self.csrr = nn.ModuleList(CSRR(config, l, device) for l in range(n))
        if config.ser:
            self.ser = nn.ModuleList(SER(config, l, device) for l in range(n))


class SphereOcc(nn.Module):
    """ERP image (1, 3, H, W), normalised as the config says (images.normalise) -> four logits (1, C + 1, X, Y, Z)."""

    def __init__(self, config, device=None):
        super().__init__()
        config.validate()
        self.config = config
        self.img_backbone = (InternImage(config, device) if config.backbone == "internimage"
                             else ResNet(config, device))
        self.img_neck = FPN(config.backbone_channels(), config.fpn_channels, device)
        self.pts_bbox_head = OccHead(config, device)
        self._geometry = [self._level_geometry(l) for l in range(config.levels)]

    def _level_geometry(self, level):
        c = self.config
        reference, visible = geometry.reference_points(c, level)
        return {"reference": reference, "visible": visible,
                "csrr": geometry.descriptor_volume(c, level, "csrr"),
                "ser": geometry.descriptor_volume(c, level, c.ser_descriptor)}

    def forward(self, image, dump=None):
        """Returns: the four logits, coarsest first; `dump(name, tensor)` sees every block boundary.

        Raises ValueError when the image is not (1, 3, H, W) of the configured size.
        Values are not checked: NaN or Inf pixels propagate to the logits.
        """
        c, head = self.config, self.pts_bbox_head
        want = (1, 3, c.image_height, c.image_width)
        if tuple(image.shape) != want:
            raise ValueError(f"image shape {tuple(image.shape)} != {want} (N, C, H, W)")
        record = dump or (lambda name, tensor: None)

        # Backbone and neck: C3, C4, C5 -> P0, P1, P2 (strides 8, 16, 32).
        feats = (self.img_backbone(image, record) if c.backbone == "internimage"
                 else self.img_backbone(image))
        for i, f in enumerate(feats):
            record(f"backbone.c{i + 3}", f)
        pyramid = self.img_neck(feats)
        for i, p in enumerate(pyramid):
            record(f"fpn.p{i}", p)

        levels = []
        for l in range(c.levels):
            g = self._geometry[l]
            # Transfer conv: V_l = ReLU(Conv1x1(P_l)).
            v = head.transfer_conv[l](pyramid[l])
            record(f"transfer.v{l}", v)
            record(f"reference_points.{l}", g["reference"])
            record(f"visible.{l}", g["visible"])
            # Initial lifting: learned queries attend to V_l around the reference points.
            q = head.transformer[l](v, head.volume_embedding[l].weight, g["reference"], g["visible"], c.padding)
            volume = queries_to_volume(q, c.grid_levels[l])
            record(f"lifting.{l}", volume[0])
            if c.csrr:
                volume = head.csrr[l](volume, g["csrr"], lambda gain: record(f"csrr_gate.{l}", gain))
                record(f"csrr.{l}", volume[0])
            if c.ser:
                descriptor = volume_to_queries(g["ser"][None])
                q = head.ser[l](volume_to_queries(volume), descriptor, v, g["reference"], c.padding)
                volume = queries_to_volume(q, c.grid_levels[l])
                record(f"ser.{l}", volume[0])
            levels.append(volume)

        # Decoder: seven deblocks from the coarsest level; skips after deblocks 1 and 3.
        logits = []
        result = levels[2]
        skips = {1: levels[1], 3: levels[0]}
        for i, deblock in enumerate(head.deblocks):
            result = deblock(result)
            if i in skips:
                result = result + skips[i]
            record(f"decoder.{i}", result[0])
            if i in c.out_indices:
                out = head.occ[c.out_indices.index(i)](result)
                record(f"logits.{len(logits)}", out[0])
                logits.append(out)
        record("labels", logits[-1][0].argmax(0).to(torch.uint8))
        return logits


BLOCKS = ("img_backbone", "img_neck", "pts_bbox_head.transfer_conv", "pts_bbox_head.volume_embedding",
          "pts_bbox_head.transformer", "pts_bbox_head.csrr", "pts_bbox_head.ser", "pts_bbox_head.deblocks",
          "pts_bbox_head.occ")


PER_LEVEL = ("pts_bbox_head.transfer_conv", "pts_bbox_head.volume_embedding", "pts_bbox_head.transformer",
             "pts_bbox_head.csrr", "pts_bbox_head.ser")


def count_parameters(model):
    """Returns: {block: parameter count} for BLOCKS (absent blocks count 0) and `<block>.<level>`
    for the per-level blocks.

    Counts nn.Parameters (frozen BN weight and bias included, BN running
    statistics excluded), i.e. `sum(p.numel() for p in model.parameters())`.
    """
    counts = {b: 0 for b in BLOCKS}
    for name, p in model.named_parameters():
        block = next(b for b in BLOCKS if name.startswith(b + "."))
        counts[block] += p.numel()
        if block in PER_LEVEL:
            key = f"{block}.{name[len(block) + 1:].split('.')[0]}"
            counts[key] = counts.get(key, 0) + p.numel()
    return counts
