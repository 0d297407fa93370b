"""InternImage: the paper's parameter counts, upstream's names, the DCNv3 core against a direct evaluation, block forms."""
import dataclasses
import math
import unittest

import numpy as np
import torch
import torch.nn.functional as F

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import images, init
from sphereocc_ref.internimage import DCNv3, InternImage, InternImageLayer, dcnv3_core
from sphereocc_ref.model import SphereOcc

SPHEREOCC_HEAD_ONLY = dataclasses.replace(cfg.sphereocc(), csrr=False, ser=False)


def count(config):
    return sum(p.numel() for p in SphereOcc(config, device="meta").parameters())


class ParameterCounts(unittest.TestCase):
    """The paper's table: InternImage-T + SurroundOcc head 73.141 M, + CSRR 73.142 M, + CSRR + SER 73.469 M."""

    def test_head_only(self):
        self.assertEqual(count(SPHEREOCC_HEAD_ONLY), 73_141_184)

    def test_with_csrr(self):
        self.assertEqual(count(dataclasses.replace(SPHEREOCC_HEAD_ONLY, csrr=True)), 73_142_467)

    def test_with_csrr_and_ser(self):
        self.assertEqual(count(cfg.sphereocc()), 73_468_947)

    def test_upstream_detection_config_is_ruled_out(self):
        # post_norm off (four stage norms, 2 * (64 + 128 + 256 + 512)) and layer_scale 1.0 (two gammas
        # per block, 2 * (64 * 4 + 128 * 4 + 256 * 18 + 512 * 4)): 73.158 M, not the paper's 73.141 M.
        upstream = dataclasses.replace(SPHEREOCC_HEAD_ONLY, internimage_post_norm=False, internimage_layer_scale=1.0)
        self.assertEqual(count(upstream) - 73_141_184, 1_920 + 14_848)
        self.assertEqual(round(count(upstream) / 1e6, 3), 73.158)


# Names and shapes read off upstream's intern_image.py / dcnv3.py at InternImage-T widths.
UPSTREAM = {
    "patch_embed.conv1.weight": (32, 3, 3, 3), "patch_embed.conv1.bias": (32,),
    "patch_embed.norm1.1.weight": (32,), "patch_embed.norm1.1.bias": (32,),
    "patch_embed.conv2.weight": (64, 32, 3, 3), "patch_embed.norm2.1.bias": (64,),
    "levels.0.blocks.0.norm1.0.weight": (64,), "levels.0.blocks.3.norm2.0.bias": (64,),
    "levels.0.blocks.0.dcn.dw_conv.0.weight": (64, 1, 3, 3), "levels.0.blocks.0.dcn.dw_conv.0.bias": (64,),
    "levels.0.blocks.0.dcn.dw_conv.1.1.weight": (64,),
    "levels.0.blocks.0.dcn.offset.weight": (72, 64), "levels.0.blocks.0.dcn.mask.weight": (36, 64),
    "levels.2.blocks.17.dcn.offset.bias": (288,), "levels.3.blocks.3.dcn.mask.bias": (288,),
    "levels.1.blocks.2.dcn.input_proj.weight": (128, 128), "levels.1.blocks.2.dcn.output_proj.bias": (128,),
    "levels.3.blocks.0.mlp.fc1.weight": (2048, 512), "levels.3.blocks.0.mlp.fc2.weight": (512, 2048),
    "levels.0.downsample.conv.weight": (128, 64, 3, 3), "levels.2.downsample.norm.1.weight": (512,),
}


class Names(unittest.TestCase):
    def test_upstream_names_and_shapes(self):
        state = InternImage(cfg.sphereocc(), device="meta").state_dict()
        for name, shape in UPSTREAM.items():
            self.assertEqual(tuple(state[name].shape), shape, name)
        self.assertFalse(any(".norm." in k and k.startswith("levels.") and "downsample" not in k for k in state))
        self.assertFalse(any("gamma" in k for k in state))
        self.assertFalse(any(k.startswith("levels.3.downsample") for k in state))

    def test_layer_scale_and_stage_norms(self):
        c = dataclasses.replace(cfg.sphereocc(), internimage_post_norm=False, internimage_layer_scale=1.0)
        state = InternImage(c, device="meta").state_dict()
        self.assertEqual(tuple(state["levels.2.blocks.5.gamma1"].shape), (256,))
        self.assertEqual(tuple(state["levels.3.norm.0.weight"].shape), (512,))

    def test_norms_are_eps_1e6_and_gelu_exact(self):
        m = InternImage(cfg.tiny_sphereocc())
        norms = [x for x in m.modules() if isinstance(x, torch.nn.LayerNorm)]
        self.assertTrue(norms and all(n.eps == 1e-6 for n in norms))
        self.assertTrue(all(x.approximate == "none" for x in m.modules() if isinstance(x, torch.nn.GELU)))

    def test_invalid_knobs(self):
        cases = {"internimage_groups[1]": dict(internimage_groups=(2, 3, 8, 16)),
                 "internimage_out_indices": dict(internimage_out_indices=(0, 1, 2)),
                 "backbone": dict(backbone="vit"), "pixel_order": dict(pixel_order="rgba"),
                 "pixel_std": dict(pixel_std=(1.0, 0.0, 1.0)),
                 "internimage_depths": dict(internimage_depths=(1, 1, 2))}
        for word, change in cases.items():
            with self.assertRaises(ValueError) as e:
                dataclasses.replace(cfg.tiny_sphereocc(), **change).validate()
            self.assertIn(word, str(e.exception))


def direct_dcnv3(value, offset, mask, group, offset_scale):
    """Float64 loops over pixels, groups and points: bilinear with zero padding, pixel centres at integers."""
    n, h, w, c = value.shape
    gc = c // group
    v = value.numpy().astype(np.float64)
    off = offset.numpy().astype(np.float64).reshape(n, h, w, group, 9, 2)
    m = mask.numpy().astype(np.float64).reshape(n, h, w, group, 9)
    out = np.zeros((n, h, w, c))

    def tap(b, yy, xx, g):
        if 0 <= yy < h and 0 <= xx < w:
            return v[b, yy, xx, g * gc:(g + 1) * gc]
        return np.zeros(gc)

    for b in range(n):
        for y in range(h):
            for x in range(w):
                for g in range(group):
                    for p in range(9):
                        dx, dy = p // 3 - 1, p % 3 - 1
                        px = x + (dx + off[b, y, x, g, p, 0]) * offset_scale
                        py = y + (dy + off[b, y, x, g, p, 1]) * offset_scale
                        x0, y0 = math.floor(px), math.floor(py)
                        fx, fy = px - x0, py - y0
                        s = ((1 - fy) * (1 - fx) * tap(b, y0, x0, g) + (1 - fy) * fx * tap(b, y0, x0 + 1, g)
                             + fy * (1 - fx) * tap(b, y0 + 1, x0, g) + fy * fx * tap(b, y0 + 1, x0 + 1, g))
                        out[b, y, x, g * gc:(g + 1) * gc] += m[b, y, x, g, p] * s
    return out


class Core(unittest.TestCase):
    def test_matches_a_direct_evaluation(self):
        g = torch.Generator().manual_seed(support.SEED)
        for (h, w, group, gc, scale) in ((5, 7, 2, 3, 1.0), (4, 3, 4, 2, 0.7), (3, 6, 1, 4, 2.0)):
            value = torch.randn(1, h, w, group * gc, generator=g, dtype=torch.float64)
            offset = 1.5 * torch.randn(1, h, w, group * 18, generator=g, dtype=torch.float64)
            mask = torch.rand(1, h, w, group * 9, generator=g, dtype=torch.float64)
            got = dcnv3_core(value, offset, mask, group, scale).numpy()
            np.testing.assert_allclose(got, direct_dcnv3(value, offset, mask, group, scale), rtol=1e-12, atol=1e-12)

    def test_zero_offsets_one_hot_mask_shift(self):
        # Point p = 3 * a + b reads pixel (y + b - 1, x + a - 1): point 5 (a = 1, b = 2) is the pixel below.
        value = torch.arange(2 * 3 * 4 * 2, dtype=torch.float64).reshape(2, 3, 4, 2)
        mask = torch.zeros(2, 3, 4, 18, dtype=torch.float64)
        mask[..., 5] = 1
        mask[..., 9 + 7] = 1  # group 1, point 7: the pixel to the right
        out = dcnv3_core(value, torch.zeros(2, 3, 4, 36, dtype=torch.float64), mask, 2, 1.0)
        want0 = F.pad(value[:, 1:, :, 0], (0, 0, 0, 1))
        want1 = F.pad(value[:, :, 1:, 1], (0, 1))
        torch.testing.assert_close(out[..., 0], want0, rtol=1e-12, atol=1e-12)
        torch.testing.assert_close(out[..., 1], want1, rtol=1e-12, atol=1e-12)


class Forward(unittest.TestCase):
    def test_block_forms(self):
        torch.manual_seed(support.SEED)
        x = torch.randn(1, 4, 5, 16)
        for post_norm in (False, True):
            for scale in (None, 0.5):
                layer = InternImageLayer(16, 2, 4.0, scale, post_norm, 1.0)
                with torch.no_grad():
                    for p in layer.parameters():
                        p.copy_(torch.randn(p.shape))
                    gamma1 = layer.gamma1 if scale else 1.0
                    gamma2 = layer.gamma2 if scale else 1.0
                    if post_norm:
                        y = x + gamma1 * layer.norm1(layer.dcn(x))
                        want = y + gamma2 * layer.norm2(layer.mlp(y))
                    else:
                        y = x + gamma1 * layer.dcn(layer.norm1(x))
                        want = y + gamma2 * layer.mlp(layer.norm2(y))
                    self.assertTrue(torch.equal(layer(x), want))

    def test_dcnv3_module_softmax_per_group(self):
        # Identity projections, zero offsets, input-independent mask logits: the output is, per group,
        # the softmax of that group's 9 logits weighting the 9 shifted copies of the input.
        g = torch.Generator().manual_seed(support.SEED)
        m = DCNv3(8, 2, 1.0).double()
        logits = torch.randn(18, generator=g, dtype=torch.float64)
        with torch.no_grad():
            for lin in (m.input_proj, m.output_proj):
                lin.weight.copy_(torch.eye(8, dtype=torch.float64))
                lin.bias.zero_()
            m.offset.weight.zero_()
            m.offset.bias.zero_()
            m.mask.weight.zero_()
            m.mask.bias.copy_(logits)
            x = torch.randn(1, 4, 5, 8, generator=g, dtype=torch.float64)
            got = m(x)
        padded = F.pad(x, (0, 0, 1, 1, 1, 1))
        want = torch.zeros_like(x)
        for group in range(2):
            w = logits[group * 9:(group + 1) * 9].softmax(0)
            ch = slice(group * 4, (group + 1) * 4)
            for p in range(9):
                a, b = p // 3, p % 3
                want[..., ch] += w[p] * padded[:, b:b + 4, a:a + 5, ch]
        torch.testing.assert_close(got, want, rtol=1e-12, atol=1e-12)

    def test_tiny_forward_is_well_conditioned(self):
        c = cfg.tiny_sphereocc()
        m = SphereOcc(c)
        init.initialise(m, support.SEED)
        m.eval()
        out = {}
        x = images.normalise(images.synthetic_image(c.image_width, c.image_height, support.SEED), c)
        with torch.no_grad():
            m(x, lambda name, t: out.__setitem__(name, t.clone()))
        for name in ("backbone.stem", "backbone.level0.block0", "backbone.level2.block1", "backbone.c5"):
            self.assertTrue(0.3 < float(out[name].std()) < 10, name)
        self.assertEqual(tuple(out["backbone.c3"].shape), (1, 32, 8, 32))
        counts = np.bincount(out["labels"].numpy().ravel(), minlength=10)
        self.assertGreaterEqual((counts > 0).sum(), 6, counts)


if __name__ == "__main__":
    support.main()
