"""The converter maps an upstream-named checkpoint (mmcv/mmdet/DataParallel conventions) to our weights."""
import contextlib
import io
import os

import torch

import support
from sphereocc_ref import config as cfg
from sphereocc_ref import convert, init, store
from sphereocc_ref.model import SphereOcc


def upstream_checkpoint(model):
    """The model's weights as an upstream training run saves them: mmcv's checkpoint dict, DDP
    prefixes, BN step counters, the unused reference_points Linear, pre-v2 DCN offset names, fp16."""
    state = {}
    for k, v in model.state_dict().items():
        name = "module." + k
        if ".conv2.conv_offset." in k and k.startswith("img_backbone.layer4."):
            name = "module." + k.replace(".conv2.conv_offset.", ".conv2_offset.")
        state[name] = v.clone()
        if k.endswith("running_var"):
            state["module." + k.replace("running_var", "num_batches_tracked")] = torch.tensor(1000)
    for l in range(3):
        state[f"module.pts_bbox_head.transformer.{l}.reference_points.weight"] = torch.zeros(3, 16)
        state[f"module.pts_bbox_head.transformer.{l}.reference_points.bias"] = torch.zeros(3)
    state["module.pts_bbox_head.occ.0.weight"] = state["module.pts_bbox_head.occ.0.weight"].half()
    return {"meta": {"epoch": 24}, "state_dict": state}


class Convert(support.TempDirCase):
    @classmethod
    def setUpClass(cls):
        cls.model = SphereOcc(cfg.tiny())
        init.initialise(cls.model, support.SEED)

    def setUp(self):
        super().setUp()
        self.ckpt = os.path.join(self.dir.name, "epoch_24.pth")
        self.out = os.path.join(self.dir.name, "w.safetensors")

    def run_main(self, *extra):
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = convert.main([self.ckpt, "--config", "tiny", "--out", self.out, *extra])
        return code, stdout.getvalue(), stderr.getvalue()

    def test_upstream_checkpoint(self):
        torch.save(upstream_checkpoint(self.model), self.ckpt)
        code, out, err = self.run_main()
        self.assertEqual(code, 0, err)
        loaded = store.load(self.out)
        self.assertEqual(loaded.provenance, "converted from " + os.path.basename(self.ckpt))
        back = loaded.state_dict()
        for k, v in self.model.state_dict().items():
            if k == "pts_bbox_head.occ.0.weight":
                self.assertTrue(torch.equal(back[k], v.half().float()), k)
            else:
                self.assertTrue(torch.equal(back[k], v), k)
        self.assertIn("dropped module.pts_bbox_head.transformer.0.reference_points.weight", out)
        self.assertIn("dropped module.img_backbone.bn1.num_batches_tracked", out)

    def test_name_rules(self):
        self.assertEqual(convert.map_name("module.module.img_neck.fpn_convs.0.conv.weight"),
                         ("img_neck.fpn_convs.0.conv.weight", None))
        self.assertEqual(convert.map_name("img_backbone.layer3.5.conv2_offset.bias"),
                         ("img_backbone.layer3.5.conv2.conv_offset.bias", None))
        self.assertIsNone(convert.map_name("pts_bbox_head.transformer.2.reference_points.bias")[0])

    def test_missing_and_unexpected_are_reported_and_nothing_written(self):
        ckpt = upstream_checkpoint(self.model)
        del ckpt["state_dict"]["module.pts_bbox_head.deblocks.2.1.weight"]
        ckpt["state_dict"]["module.pts_bbox_head.seg_head.weight"] = torch.zeros(2)
        torch.save(ckpt, self.ckpt)
        code, _, err = self.run_main()
        self.assertEqual(code, 1)
        self.assertIn("missing tensor 'pts_bbox_head.deblocks.2.1.weight'", err)
        self.assertIn("unexpected tensor 'pts_bbox_head.seg_head.weight'", err)
        self.assertFalse(os.path.exists(self.out))

    def test_not_a_checkpoint(self):
        with open(self.ckpt, "wb") as f:
            f.write(b"garbage")
        code, _, err = self.run_main()
        self.assertEqual(code, 1)
        self.assertIn("epoch_24.pth: cannot load", err)
        torch.save({"state_dict": {"a": 1}}, self.ckpt)
        code, _, err = self.run_main()
        self.assertEqual(code, 1)
        self.assertIn("no state_dict of tensors", err)


if __name__ == "__main__":
    support.main()
