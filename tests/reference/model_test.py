"""The module tree: the paper's parameter counts, upstream names, DCNv2, frozen BN, lifting, CSRR, decoder skips."""
import dataclasses
import math
import unittest

import numpy as np
import torch

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import geometry, images, init
from sphereocc_ref.model import (FrozenBatchNorm2d, ModulatedDeformConv2dPack, SphereOcc, SpatialCrossAttention,
                                 queries_to_volume, volume_to_queries)


# The paper's SurroundOcc baseline: ResNet-101-DCN without CSRR and SER.
SURROUNDOCC = dataclasses.replace(cfg.baseline(), csrr=False, ser=False)


def count(config):
    return sum(p.numel() for p in SphereOcc(config, device="meta").parameters())


class ParameterCounts(unittest.TestCase):
    """The paper's counts (Table 'parameter efficiency'), exact: they pin down the architecture."""

    def test_surroundocc(self):
        self.assertEqual(count(SURROUNDOCC), 90_069_582)

    def test_csrr_adds_1283(self):
        self.assertEqual(count(dataclasses.replace(SURROUNDOCC, csrr=True)) - 90_069_582, 1_283)

    def test_ser_adds_326480(self):
        self.assertEqual(count(dataclasses.replace(SURROUNDOCC, ser=True)) - 90_069_582, 326_480)

    def test_full_is_the_sum(self):
        self.assertEqual(count(cfg.baseline()), 90_069_582 + 1_283 + 326_480)

    def test_xyz_descriptor_has_one_input_fewer(self):
        xyz = dataclasses.replace(cfg.baseline(), ser_descriptor="xyz")
        self.assertEqual(count(cfg.baseline()) - count(xyz), 64 + 128 + 256)


# Names read off upstream's code (mmdet ResNet / FPN, SurroundOcc OccHead, PerceptionTransformer,
# OccLayer, SpatialCrossAttention, MSDeformableAttention3D, mmcv FFN), with their shapes at docs/spec.md §4's widths.
UPSTREAM = {
    "img_backbone.conv1.weight": (64, 3, 7, 7),
    "img_backbone.bn1.running_var": (64,),
    "img_backbone.layer1.0.downsample.0.weight": (256, 64, 1, 1),
    "img_backbone.layer1.0.downsample.1.weight": (256,),
    "img_backbone.layer2.0.conv1.weight": (128, 256, 1, 1),
    "img_backbone.layer3.22.conv2.weight": (256, 256, 3, 3),
    "img_backbone.layer3.0.conv2.conv_offset.weight": (27, 256, 3, 3),
    "img_backbone.layer4.2.conv2.conv_offset.bias": (27,),
    "img_backbone.layer4.2.bn3.running_mean": (2048,),
    "img_neck.lateral_convs.0.conv.weight": (512, 512, 1, 1),
    "img_neck.lateral_convs.2.conv.bias": (512,),
    "img_neck.fpn_convs.1.conv.weight": (512, 512, 3, 3),
    "pts_bbox_head.transfer_conv.0.0.weight": (64, 512, 1, 1),
    "pts_bbox_head.transfer_conv.2.0.bias": (256,),
    "pts_bbox_head.volume_embedding.0.weight": (80000, 64),
    "pts_bbox_head.transformer.1.cams_embeds": (6, 128),
    "pts_bbox_head.transformer.1.level_embeds": (4, 128),
    "pts_bbox_head.transformer.2.encoder.layers.5.attentions.0.deformable_attention.sampling_offsets.weight":
        (128, 256),
    "pts_bbox_head.transformer.0.encoder.layers.0.attentions.0.deformable_attention.attention_weights.bias": (16,),
    "pts_bbox_head.transformer.1.encoder.layers.2.attentions.0.deformable_attention.value_proj.weight": (128, 128),
    "pts_bbox_head.transformer.1.encoder.layers.2.attentions.0.output_proj.weight": (128, 128),
    "pts_bbox_head.transformer.0.encoder.layers.0.ffns.0.layers.0.0.weight": (128, 64),
    "pts_bbox_head.transformer.0.encoder.layers.0.ffns.0.layers.1.weight": (64, 128),
    "pts_bbox_head.transformer.0.encoder.layers.0.norms.1.weight": (64,),
    "pts_bbox_head.transformer.0.encoder.layers.0.deblock.1.0.weight": (64, 64, 3, 3, 3),
    "pts_bbox_head.transformer.0.encoder.layers.0.deblock.1.1.bias": (64,),
    "pts_bbox_head.deblocks.0.0.weight": (256, 256, 3, 3, 3),
    "pts_bbox_head.deblocks.1.0.weight": (256, 128, 2, 2, 2),
    "pts_bbox_head.deblocks.6.1.weight": (32,),
    "pts_bbox_head.occ.0.weight": (10, 256, 1, 1, 1),
    "pts_bbox_head.occ.3.weight": (10, 32, 1, 1, 1),
}


class Names(unittest.TestCase):
    def test_upstream_names_and_shapes(self):
        state = SphereOcc(cfg.baseline(), device="meta").state_dict()
        for name, shape in UPSTREAM.items():
            self.assertIn(name, state)
            self.assertEqual(tuple(state[name].shape), shape, name)

    def test_nothing_upstream_does_not_use(self):
        state = SphereOcc(cfg.baseline(), device="meta").state_dict()
        self.assertFalse([k for k in state if "reference_points" in k or "num_batches_tracked" in k])
        self.assertFalse([k for k in state if k.endswith(".bias") and (".occ." in k or ".deblocks." in k
                                                                       and k.split(".")[3] == "0")])

    def test_csrr_and_ser_names(self):
        state = SphereOcc(cfg.baseline(), device="meta").state_dict()
        self.assertEqual(tuple(state["pts_bbox_head.csrr.2.coord_embed.weight"].shape), (16, 6, 1, 1, 1))
        self.assertEqual(tuple(state["pts_bbox_head.csrr.2.saliency.weight"].shape), (1, 272, 1, 1, 1))
        self.assertEqual(tuple(state["pts_bbox_head.csrr.0.region_bias"].shape), (64,))
        self.assertEqual(tuple(state["pts_bbox_head.ser.1.pos_embed.0.weight"].shape), (128, 4))
        self.assertEqual(tuple(state["pts_bbox_head.ser.1.pos_embed.2.weight"].shape), (128, 128))
        self.assertEqual(tuple(state["pts_bbox_head.ser.2.sampling_offsets.weight"].shape), (128, 256))
        self.assertEqual(tuple(state["pts_bbox_head.ser.0.attention_weights.weight"].shape), (16, 64))


def mmcv_modulated_deform_conv(x, offset, mask, weight, stride, pad):
    """mmcv's CPU kernel (modulated_deformable_im2col_cpu_kernel + dmcn_im2col_bilinear_cpu), as loops."""
    _, cin, h, w = x.shape
    cout, _, kh, kw = weight.shape
    ho, wo = (h + 2 * pad - kh) // stride + 1, (w + 2 * pad - kw) // stride + 1
    out = np.zeros((1, cout, ho, wo))

    def bilinear(plane, hh, ww):
        hl, wl = math.floor(hh), math.floor(ww)
        lh, lw = hh - hl, ww - wl
        v = 0.0
        for yy, wy in ((hl, 1 - lh), (hl + 1, lh)):
            for xx, wx in ((wl, 1 - lw), (wl + 1, lw)):
                if 0 <= yy <= h - 1 and 0 <= xx <= w - 1:
                    v += wy * wx * plane[yy, xx]
        return v

    for oy in range(ho):
        for ox in range(wo):
            for i in range(kh):
                for j in range(kw):
                    k = i * kw + j
                    hh = oy * stride - pad + i + offset[0, 2 * k, oy, ox]
                    ww = ox * stride - pad + j + offset[0, 2 * k + 1, oy, ox]
                    for c in range(cin):
                        val = bilinear(x[0, c], hh, ww) if (-1 < hh < h and -1 < ww < w) else 0.0
                        out[0, :, oy, ox] += weight[:, c, i, j] * val * mask[0, k, oy, ox]
    return out


class Backbone(unittest.TestCase):
    def test_dcn_is_mmcv_modulated_deform_conv(self):
        g = torch.Generator().manual_seed(support.SEED)
        for stride in (1, 2):
            dcn = ModulatedDeformConv2dPack(3, 4, stride)
            with torch.no_grad():
                dcn.weight.copy_(torch.randn(dcn.weight.shape, generator=g))
                dcn.conv_offset.weight.copy_(torch.randn(dcn.conv_offset.weight.shape, generator=g))
                dcn.conv_offset.bias.copy_(torch.randn(27, generator=g))
            x = torch.randn(1, 3, 6, 7, generator=g)
            with torch.no_grad():
                o1, o2, m = torch.chunk(dcn.conv_offset(x), 3, dim=1)
                offset = torch.cat([o1, o2], 1).double().numpy()
                self.assertGreater(np.abs(offset).max(), 2.0)  # taps leave the map
                want = mmcv_modulated_deform_conv(x.double().numpy(), offset, torch.sigmoid(m).double().numpy(),
                                                  dcn.weight.double().numpy(), stride, 1)
                np.testing.assert_allclose(dcn(x).numpy(), want, rtol=1e-4, atol=1e-4, err_msg=f"stride {stride}")

    def test_frozen_bn_is_batchnorm_in_eval(self):
        g = torch.Generator().manual_seed(support.SEED)
        frozen, reference = FrozenBatchNorm2d(5), torch.nn.BatchNorm2d(5, eps=1e-5).eval()
        for name in ("weight", "bias", "running_mean"):
            value = torch.randn(5, generator=g)
            getattr(frozen, name).data.copy_(value)
            getattr(reference, name).data.copy_(value)
        var = torch.rand(5, generator=g) + 0.1
        frozen.running_var.copy_(var)
        reference.running_var.copy_(var)
        x = torch.randn(2, 5, 3, 4, generator=g)
        with torch.no_grad():
            np.testing.assert_allclose(frozen(x).numpy(), reference(x).numpy(), rtol=1e-5, atol=1e-6)

    def test_names_and_counts_match_torchvision_resnets(self):
        import torchvision
        for depth in (18, 34, 50, 101):
            c = dataclasses.replace(cfg.baseline(), depth=depth, stage_with_dcn=(False,) * 4)
            ours = SphereOcc(c, device="meta").img_backbone.state_dict()
            theirs = {k: v for k, v in getattr(torchvision.models, f"resnet{depth}")().state_dict().items()
                      if not k.startswith("fc.") and not k.endswith("num_batches_tracked")}
            self.assertEqual({k: tuple(v.shape) for k, v in ours.items()},
                             {k: tuple(v.shape) for k, v in theirs.items()}, f"ResNet-{depth}")

    def test_resnet18_forward_matches_torchvision(self):
        # BasicBlocks put the stride on conv1 in both styles, so torchvision's ResNet-18 is an oracle.
        import torchvision
        torch.manual_seed(support.SEED)
        reference = torchvision.models.resnet18()
        for m in reference.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.5, 0.5)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.data.uniform_(0.5, 1.5)
                m.bias.data.uniform_(-0.2, 0.2)
        reference.eval()
        c = dataclasses.replace(cfg.tiny(), depth=18, stage_with_dcn=(False,) * 4, stem_channels=64, base_channels=64)
        ours = SphereOcc(c).img_backbone
        ours.load_state_dict({k: v for k, v in reference.state_dict().items()
                              if not k.startswith("fc.") and not k.endswith("num_batches_tracked")})
        x = torch.randn(1, 3, 64, 96)
        with torch.no_grad():
            got = ours(x)
            y = reference.maxpool(reference.relu(reference.bn1(reference.conv1(x))))
            c2 = reference.layer1(y)
            c3 = reference.layer2(c2)
            c4 = reference.layer3(c3)
            want = [c3, c4, reference.layer4(c4)]
        for g, w in zip(got, want):
            np.testing.assert_allclose(g.numpy(), w.numpy(), rtol=1e-4, atol=1e-4)

    def test_backbone_strides_and_channels(self):
        c = cfg.tiny()
        m = SphereOcc(c)
        with torch.no_grad():
            feats = m.img_backbone(torch.zeros(1, 3, 64, 256))
        self.assertEqual([tuple(f.shape) for f in feats], [(1, 128, 8, 32), (1, 256, 4, 16), (1, 512, 2, 8)])


class Lifting(unittest.TestCase):
    def test_query_order(self):
        shape = (4, 3, 2)
        q = torch.arange(24 * 2, dtype=torch.float32).reshape(24, 2)
        v = queries_to_volume(q, shape)
        self.assertEqual(tuple(v.shape), (1, 2, 4, 3, 2))
        for i in range(4):
            for j in range(3):
                for k in range(2):
                    self.assertEqual(v[0, :, i, j, k].tolist(), q[(k * 3 + j) * 4 + i].tolist())
        self.assertTrue(torch.equal(volume_to_queries(v), q))

    def test_invisible_queries_get_output_proj_bias_plus_residual(self):
        g = torch.Generator().manual_seed(support.SEED)
        sca = SpatialCrossAttention(16, 8, 2)
        for p in sca.parameters():
            p.data.copy_(torch.randn(p.shape, generator=g))
        query = torch.randn(10, 16, generator=g)
        value = torch.randn(4 * 6, 16, generator=g)
        reference = torch.rand(10, 2, generator=g)
        visible = torch.tensor([True, False] * 5)
        with torch.no_grad():
            out = sca(query, value, 4, 6, reference, visible, "zeros")
            np.testing.assert_allclose(out[~visible].numpy(), (query[~visible] + sca.output_proj.bias).numpy(),
                                       rtol=1e-6, atol=1e-6)
            moved = sca(query, value * 2, 4, 6, reference, visible, "zeros")
        self.assertTrue(torch.equal(moved[~visible], out[~visible]))
        self.assertGreater((moved[visible] - out[visible]).abs().max().item(), 1e-3)


class Csrr(unittest.TestCase):
    def test_against_the_formula(self):
        c = cfg.tiny()
        m = SphereOcc(c)
        init.initialise(m, support.SEED)
        csrr = m.pts_bbox_head.csrr[0]
        g = torch.Generator().manual_seed(support.SEED)
        volume = torch.randn(1, 16, 20, 20, 4, generator=g)
        descriptor = geometry.descriptor_volume(c, 0, "csrr")
        with torch.no_grad():
            got = csrr(volume, descriptor)[0].double().numpy()
        f, d = volume[0].double().numpy(), descriptor.double().numpy()
        w1 = csrr.coord_embed.weight.detach().double().numpy().reshape(16, 6)
        b1 = csrr.coord_embed.bias.detach().double().numpy()
        w2 = csrr.saliency.weight.detach().double().numpy().reshape(-1)
        b2 = csrr.saliency.bias.detach().double().numpy()[0]
        e = np.maximum(np.einsum("oc,cxyz->oxyz", w1, d) + b1[:, None, None, None], 0)
        s = np.einsum("c,cxyz->xyz", w2, np.concatenate([f, e])) + b2
        r = s.reshape(4, 5, 4, 5, 2, 2).mean(axis=(1, 3, 5))  # regions of 5 x 5 x 2
        a = np.exp(r - r.max())
        a /= a.sum()
        gain = (a.size * a).repeat(5, 0).repeat(5, 1).repeat(2, 2)
        want = f + gain[None] * csrr.region_bias.detach().double().numpy()[:, None, None, None]
        np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-5)


class Forward(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.config = cfg.tiny()
        cls.model = SphereOcc(cls.config)
        init.initialise(cls.model, support.SEED)
        cls.model.eval()
        cls.image = images.normalise(images.synthetic_image(256, 64, support.SEED), cls.config)

    def blocks(self, model=None):
        out = {}
        with torch.no_grad():
            (model or self.model)(self.image, lambda name, t: out.__setitem__(name, t.clone()))
        return out

    def test_wrong_image_size(self):
        with self.assertRaises(ValueError):
            self.model(torch.zeros(1, 3, 64, 224))
        with self.assertRaises(ValueError):
            self.model(torch.zeros(1, 4, 64, 256))

    def test_decoder_skips(self):
        # Level 1 enters after deblock 1, level 0 after deblock 3 (docs/spec.md §4): perturb SER's output of one level.
        base = self.blocks()
        for level, first in ((1, 1), (0, 3)):
            bias = self.model.pts_bbox_head.ser[level].output_proj.bias
            saved = bias.data.clone()
            bias.data += 1.0
            try:
                moved = self.blocks()
            finally:
                bias.data.copy_(saved)
            for i in range(7):
                changed = not torch.equal(moved[f"decoder.{i}"], base[f"decoder.{i}"])
                self.assertEqual(changed, i >= first, f"level {level}, decoder.{i}")

    def test_wrap_x_changes_the_samplers_only(self):
        wrapped = SphereOcc(dataclasses.replace(self.config, padding="wrap_x"))
        wrapped.load_state_dict(self.model.state_dict())
        a, b = self.blocks(), self.blocks(wrapped.eval())
        self.assertTrue(torch.equal(a["transfer.v2"], b["transfer.v2"]))
        self.assertFalse(torch.equal(a["lifting.2"], b["lifting.2"]))

    def test_output_shapes(self):
        out = self.blocks()
        self.assertEqual([tuple(out[f"logits.{s}"].shape) for s in range(4)],
                         [(10, 5, 5, 1), (10, 10, 10, 2), (10, 20, 20, 4), (10, 40, 40, 8)])
        self.assertEqual(tuple(out["labels"].shape), (40, 40, 8))
        self.assertTrue(torch.equal(out["labels"].long(), out["logits.3"].argmax(0)))


if __name__ == "__main__":
    support.main()
