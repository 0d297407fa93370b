"""The converter maps an upstream-named checkpoint (mmcv/mmdet/DataParallel conventions) to our weights."""
import contextlib
import dataclasses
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


def internimage_checkpoint(config, seed, prefix, extra):
    """An upstream InternImage state_dict (our InternImage of `config`, seeded) under `prefix`, plus `extra`."""
    model = SphereOcc(config)
    init.initialise(model, seed)
    state = {prefix + k: v.clone() for k, v in model.img_backbone.state_dict().items()}
    state.update(extra)
    return model, state


class ConvertInternImage(support.TempDirCase):
    def setUp(self):
        super().setUp()
        self.ckpt = os.path.join(self.dir.name, "internimage.pth")
        self.out = os.path.join(self.dir.name, "w.safetensors")

    def run_main(self, config="tiny_sphereocc"):
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = convert.main([self.ckpt, "--config", config, "--out", self.out, "--seed", "5"])
        return code, stdout.getvalue(), stderr.getvalue()

    def check_backbone(self, model):
        loaded = store.load(self.out)
        for k, v in model.img_backbone.state_dict().items():
            self.assertTrue(torch.equal(loaded.img_backbone.state_dict()[k], v), k)
        return loaded

    def test_imagenet_checkpoint_with_layer_scale_and_stage_norms(self):
        # upstream's classification checkpoint: {"model": ...}, bare names, conv_head and head.
        c = dataclasses.replace(cfg.tiny_sphereocc(), internimage_layer_scale=1.0, internimage_post_norm=False)
        model, state = internimage_checkpoint(c, 11, "", {
            "conv_head.0.weight": torch.zeros(192, 128, 1, 1), "conv_head.1.running_mean": torch.zeros(192),
            "head.weight": torch.zeros(1000, 192), "head.bias": torch.zeros(1000)})
        torch.save({"model": state}, self.ckpt)
        code, out, err = self.run_main()
        self.assertEqual(code, 0, err)
        loaded = self.check_backbone(model)
        self.assertEqual(loaded.config.internimage_layer_scale, 1.0)
        self.assertFalse(loaded.config.internimage_post_norm)
        self.assertIn("dropped head.weight: classification head", out)
        self.assertIn("dropped conv_head.1.running_mean: classification head", out)
        self.assertIn("layer_scale on, post_norm off", out)
        self.assertTrue(loaded.provenance.startswith("untrained head: backbone converted from internimage.pth"))
        # The blocks around the backbone are the seeded initialisation of the converted structure.
        seeded = SphereOcc(loaded.config)
        init.initialise(seeded, 5)
        self.assertTrue(torch.equal(seeded.state_dict()["pts_bbox_head.occ.3.weight"],
                                    loaded.state_dict()["pts_bbox_head.occ.3.weight"]))

    def test_detection_checkpoint_without_layer_scale(self):
        c = dataclasses.replace(cfg.tiny_sphereocc(), internimage_depths=(2, 1, 3, 1), internimage_groups=(1, 2, 4, 8))
        model, state = internimage_checkpoint(c, 12, "module.backbone.", {
            "module.neck.lateral_convs.0.conv.weight": torch.zeros(4, 16, 1, 1),
            "module.rpn_head.rpn_cls.bias": torch.zeros(3)})
        torch.save({"meta": {}, "state_dict": state}, self.ckpt)
        code, out, err = self.run_main()
        self.assertEqual(code, 0, err)
        loaded = self.check_backbone(model)
        self.assertEqual(loaded.config.internimage_depths, (2, 1, 3, 1))
        self.assertEqual(loaded.config.internimage_groups, (1, 2, 4, 8))
        self.assertIsNone(loaded.config.internimage_layer_scale)
        self.assertIn("dropped module.neck.lateral_convs.0.conv.weight: not part of the backbone (neck)", out)
        self.assertIn("dropped module.rpn_head.rpn_cls.bias: not part of the backbone (rpn_head)", out)

    def test_full_sphereocc_checkpoint(self):
        c = dataclasses.replace(cfg.tiny_sphereocc(), internimage_layer_scale=1.0)
        model = SphereOcc(c)
        init.initialise(model, 13)
        torch.save({"state_dict": {"module." + k: v for k, v in model.state_dict().items()}}, self.ckpt)
        code, out, err = self.run_main()  # tiny_sphereocc has no layer_scale: the checkpoint's structure wins
        self.assertEqual(code, 0, err)
        loaded = store.load(self.out)
        self.assertEqual(loaded.config, c)
        self.assertTrue(all(torch.equal(loaded.state_dict()[k], v) for k, v in model.state_dict().items()))
        self.assertEqual(loaded.provenance, "converted from internimage.pth")

    def test_unplaceable_and_missing_tensors(self):
        _, state = internimage_checkpoint(cfg.tiny_sphereocc(), 14, "", {
            "levels.0.blocks.0.dcn.center_feature_scale_proj_weight": torch.zeros(2, 16)})
        del state["levels.2.blocks.1.mlp.fc2.bias"]
        torch.save({"model": state}, self.ckpt)
        code, _, err = self.run_main()
        self.assertEqual(code, 1)
        self.assertIn("could not place tensor 'levels.0.blocks.0.dcn.center_feature_scale_proj_weight'", err)
        self.assertIn("missing tensor 'img_backbone.levels.2.blocks.1.mlp.fc2.bias'", err)
        self.assertFalse(os.path.exists(self.out))

    def test_needs_an_internimage_config(self):
        _, state = internimage_checkpoint(cfg.tiny_sphereocc(), 15, "", {})
        torch.save({"model": state}, self.ckpt)
        code, _, err = self.run_main("tiny")
        self.assertEqual(code, 1)
        self.assertIn("needs an InternImage configuration", err)


if __name__ == "__main__":
    support.main()
