"""Seeded initialisation: bit-reproducible, seed-dependent, activations O(1), labels not degenerate."""
import dataclasses
import unittest

import numpy as np
import torch

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import images, init
from sphereocc_ref.model import SphereOcc


def build(seed):
    m = SphereOcc(cfg.tiny())
    init.initialise(m, seed)
    return m.eval()


def forward(model, seed):
    out = {}
    x = images.normalise(images.synthetic_image(256, 64, seed), model.config)
    with torch.no_grad():
        model(x, lambda name, t: out.__setitem__(name, t.clone()))
    return out


class Initialisation(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.a, cls.b = build(support.SEED), build(support.SEED)

    def test_same_seed_same_weights_bit_for_bit(self):
        sa, sb = self.a.state_dict(), self.b.state_dict()
        self.assertEqual(list(sa), list(sb))
        for k in sa:
            self.assertTrue(torch.equal(sa[k], sb[k]), k)

    def test_weights_do_not_depend_on_the_thread_count(self):
        torch.set_num_threads(2)
        try:
            c = build(support.SEED).state_dict()
        finally:
            torch.set_num_threads(1)
        for k, v in self.a.state_dict().items():
            self.assertTrue(torch.equal(v, c[k]), k)

    def test_same_seed_same_forward_bit_for_bit(self):
        fa, fb = forward(self.a, support.SEED), forward(self.b, support.SEED)
        for k in fa:
            self.assertTrue(torch.equal(fa[k], fb[k]), k)

    def test_other_seed_other_weights(self):
        other = build(support.SEED + 1).state_dict()
        same = [k for k, v in self.a.state_dict().items() if torch.equal(v, other[k])]
        self.assertEqual(same, [])

    def test_running_var_positive(self):
        for k, v in self.a.state_dict().items():
            if k.endswith("running_var"):
                self.assertGreater(v.min().item(), 0, k)

    def test_resnet101_dcn_is_well_conditioned(self):
        # float32 and float64 forwards of the seeded ResNet-101-DCN stay close: rounding is not amplified
        # (input-driven DCN offsets once made them disagree by O(1) at C4).
        c = dataclasses.replace(cfg.tiny(), depth=101, stem_channels=64, base_channels=64)
        m = SphereOcc(c)
        init.initialise(m, support.SEED)
        x = images.normalise(images.synthetic_image(256, 64, support.SEED), c)
        backbone = m.img_backbone.eval()
        with torch.no_grad():
            single = backbone(x)
            double = backbone.double()(x.double())
        for name, a, b in zip(("c3", "c4", "c5"), single, double):
            error = ((a.double() - b).abs().max() / b.abs().max()).item()
            self.assertLess(error, 1e-4, name)

    def test_activations_order_one_and_labels_varied(self):
        out = forward(self.a, support.SEED)
        for name, t in out.items():
            if name.startswith("csrr_gate"):
                # N times a softmax over the N regions, repeated over each region's voxels: mean 1, positive.
                self.assertAlmostEqual(t.double().mean().item(), 1.0, places=5, msg=name)
                self.assertTrue((t > 0).all(), name)
            elif t.dtype == torch.float32 and not name.startswith("reference_points"):
                self.assertTrue(torch.isfinite(t).all(), name)
                std = t.std().item()
                self.assertTrue(0.05 < std < 20 and t.abs().max().item() < 100, f"{name}: std {std}")
        counts = np.bincount(out["labels"].numpy().ravel(), minlength=10)
        self.assertGreaterEqual((counts > 0).sum(), 6, counts)
        self.assertLess(counts.max() / counts.sum(), 0.6, counts)
        # argmax margins: the top two logits are rarely within float32 noise of each other
        top2 = out["logits.3"].topk(2, dim=0).values
        self.assertLess(((top2[0] - top2[1]) < 1e-4).float().mean().item(), 1e-3)


if __name__ == "__main__":
    support.main()
