"""PyTorch checkpoint (upstream SurroundOcc / mmdet / InternImage naming) -> our safetensors.

Usage: convert.py CHECKPOINT --config PRESET|cfg.json --out W.safetensors [--seed N]

Our names are upstream's wherever the module exists upstream, so names map
by these rules only, applied in order to every key:
1. strip every leading "module." (DataParallel / DistributedDataParallel);
2. drop "*.num_batches_tracked" (a BN step counter, not a weight);
3. drop "pts_bbox_head.transformer.<l>.reference_points.*" (upstream's
   Linear that its forward never uses);
4. "<p>.conv2_offset.<w>" -> "<p>.conv2.conv_offset.<w>" (mmcv's renaming of
   ModulatedDeformConvPack offsets in its state-dict version 2).
Floating-point tensors are converted to float32. The result must match the
model of the configuration exactly: every missing, unexpected or misshaped
tensor is reported and nothing is written. The checkpoint is a state_dict or
a dict holding one under "state_dict" or "model"; it is loaded with
torch.load(weights_only=True) unless --trust-pickle is given.

With an InternImage backbone (config.backbone 'internimage') the backbone's
structure is read off the checkpoint and overrides the configuration's:
channels, depths, groups, mlp_ratio, layer_scale (gamma1/gamma2 present)
and post_norm (no stage norms `levels.{i}.norm`); offset_scale, which no
tensor holds, stays the configuration's. A checkpoint of the InternImage
backbone alone (upstream's ImageNet `{"model": ...}` with `patch_embed.*`,
`levels.*`, or a detector's `backbone.*`) fills `img_backbone.*`: the
classification head (conv_head, head, and InternImage-H/G's clip projector)
and every other part of a detector (neck, rpn_head, roi_head, ...) are
dropped and listed; the rest of the network gets the seeded initialisation
of init.py (--seed) and the provenance says so. A backbone tensor that has
no place in our InternImage (the H/G variants' extra modules) is an error.
"""
import argparse
import os
import re
import sys

import torch

if __package__ in (None, ""):
    sys.path[0] = __import__("os").path.dirname(sys.path[0])
    __package__ = "sphereocc_ref"

import dataclasses  # noqa: E402

from . import config as config_module  # noqa: E402
from . import init, store  # noqa: E402
from .model import SphereOcc  # noqa: E402

_REFERENCE_POINTS = re.compile(r"^pts_bbox_head\.transformer\.\d+\.reference_points\.")
_OLD_DCN_OFFSET = re.compile(r"^(.*)\.conv2_offset\.(weight|bias)$")


def map_name(name):
    """Returns: (our name, None) or (None, reason it is dropped)."""
    while name.startswith("module."):
        name = name[len("module."):]
    if name.endswith(".num_batches_tracked"):
        return None, "BN step counter"
    if _REFERENCE_POINTS.match(name):
        return None, "upstream's unused reference_points Linear"
    old = _OLD_DCN_OFFSET.match(name)
    if old:
        name = f"{old.group(1)}.conv2.conv_offset.{old.group(2)}"
    return name, None


def state_dict_of(checkpoint, source):
    """Returns: the state_dict inside a loaded checkpoint; raises ValueError if there is none."""
    for key in ("state_dict", "model"):
        if isinstance(checkpoint, dict) and isinstance(checkpoint.get(key), dict):
            checkpoint = checkpoint[key]
            break
    if not isinstance(checkpoint, dict) or not all(torch.is_tensor(v) for v in checkpoint.values()):
        raise ValueError(f"{source}: no state_dict of tensors (looked at the top level, 'state_dict', 'model')")
    return checkpoint


# The classification heads of upstream's InternImage (T-XL: conv_head, head; H/G: the clip projector).
_CLASSIFIER = ("conv_head.", "head.", "clip_projector.", "fc_norm.", "dcnv3_head_x3.", "dcnv3_head_x4.")
_LEVEL_KEY = re.compile(r"^img_backbone\.levels\.(\d+)\.(?:blocks\.(\d+)\.)?")


def is_backbone_only(state_dict):
    """Returns: whether the checkpoint holds an InternImage without our network around it."""
    names = [map_name(k)[0] or "" for k in state_dict]
    return any(n.startswith(("patch_embed.", "backbone.patch_embed.")) for n in names)


def backbone_tensors(state_dict):
    """Returns: ({'img_backbone.<name>': tensor}, [(key, reason)] dropped) of an InternImage-only checkpoint."""
    tensors, dropped = {}, []
    for key, value in state_dict.items():
        name, reason = map_name(key)
        if name is not None and name.startswith("backbone."):
            name = name[len("backbone."):]
        elif name is not None and not name.startswith(("patch_embed.", "levels.") + _CLASSIFIER):
            name, reason = None, f"not part of the backbone ({name.split('.')[0]})"
        if name is not None and name.startswith(_CLASSIFIER):
            name, reason = None, "classification head"
        if name is None:
            dropped.append((key, reason))
        else:
            tensors["img_backbone." + name] = value
    return tensors, dropped


def internimage_structure(tensors, config, source):
    """Returns: `config` with the InternImage knobs that the img_backbone.* tensors determine.

    Raises ValueError naming `source` when the tensors do not describe an InternImage.
    """
    def shape(name):
        if name not in tensors:
            raise ValueError(f"{source}: not an InternImage: no tensor '{name}'")
        return tuple(tensors[name].shape)

    channels = shape("img_backbone.patch_embed.conv2.weight")[0]
    blocks = {}
    for name in tensors:
        m = _LEVEL_KEY.match(name)
        if m:
            level = int(m.group(1))
            blocks.setdefault(level, set())
            if m.group(2) is not None:
                blocks[level].add(int(m.group(2)))
    if sorted(blocks) != list(range(len(blocks))) or not all(blocks.values()):
        raise ValueError(f"{source}: not an InternImage: levels {sorted(blocks)} are not 0..n-1 with blocks")
    depths = tuple(max(blocks[i]) + 1 for i in range(len(blocks)))
    first = "img_backbone.levels.{}.blocks.0."
    groups = tuple(shape(first.format(i) + "dcn.mask.weight")[0] // 9 for i in range(len(blocks)))
    mlp_ratio = shape(first.format(0) + "mlp.fc1.weight")[0] / channels
    layer_scale = any(".gamma1" in n for n in tensors)
    post_norm = not any(re.match(r"^img_backbone\.levels\.\d+\.norm\.", n) for n in tensors)
    return dataclasses.replace(
        config, internimage_channels=channels, internimage_depths=depths,
        internimage_groups=groups, internimage_mlp_ratio=mlp_ratio,
        internimage_layer_scale=(config.internimage_layer_scale or 1.0) if layer_scale else None,
        internimage_post_norm=post_norm)


def _floats(tensors, source):
    out = {}
    for name, value in tensors.items():
        if not value.is_floating_point():
            raise ValueError(f"{source}: tensor '{name}' is {value.dtype}, not floating point")
        out[name] = value.detach().to(torch.float32).contiguous()
    return out


def convert_backbone(state_dict, config, source, seed):
    """Returns: (model, [(key, reason)] dropped): an InternImage-only checkpoint in a SphereOcc of `config`
    (its backbone structure from the checkpoint) whose other blocks have the seeded initialisation.

    Raises ValueError naming `source` for tensors it cannot place or a backbone tensor the checkpoint lacks.
    """
    if config.backbone != "internimage":
        raise ValueError(f"{source}: an InternImage checkpoint needs an InternImage configuration "
                         f"(--config sphereocc), not backbone '{config.backbone}'")
    tensors, dropped = backbone_tensors(state_dict)
    tensors = _floats(tensors, source)
    config = internimage_structure(tensors, config, source)
    config.validate()
    model = SphereOcc(config)
    init.initialise(model, seed)
    expected = model.img_backbone.state_dict()
    ours = {k[len("img_backbone."):]: v for k, v in tensors.items()}
    problems = [f"could not place tensor '{k}' {list(v.shape)}" for k, v in ours.items() if k not in expected]
    problems += [f"missing tensor 'img_backbone.{k}' {list(v.shape)}" for k, v in expected.items() if k not in ours]
    problems += [f"tensor 'img_backbone.{k}' has shape {list(ours[k].shape)}, expected {list(v.shape)}"
                 for k, v in expected.items() if k in ours and ours[k].shape != v.shape]
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))
    model.img_backbone.load_state_dict(ours, strict=True)
    model.provenance = (f"untrained head: backbone converted from {os.path.basename(source)}, "
                        f"the rest seeded initialisation (seed {seed})")
    return model, dropped


def convert(state_dict, config, source):
    """Returns: ({our name: float32 tensor}, [(upstream name, reason)] dropped, the config of the tensors).

    Raises ValueError naming `source` for non-float tensors, two keys mapping
    to one name, and missing, unexpected or misshaped tensors.
    """
    tensors, dropped = {}, []
    for key, value in state_dict.items():
        name, reason = map_name(key)
        if name is None:
            dropped.append((key, reason))
            continue
        if not value.is_floating_point():
            raise ValueError(f"{source}: tensor '{key}' is {value.dtype}, not floating point")
        if name in tensors:
            raise ValueError(f"{source}: '{key}' maps to '{name}', which another key already gave")
        tensors[name] = value.detach().to(torch.float32).contiguous()
    if config.backbone == "internimage":
        config = internimage_structure(tensors, config, source)
        config.validate()
    store.check_names(SphereOcc(config, device="meta"), tensors, source)
    return tensors, dropped, config


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint")
    p.add_argument("--config", required=True, help="preset (sphereocc, baseline, tiny, tiny_sphereocc) or JSON file")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the blocks an InternImage-only checkpoint does not hold (default 0)")
    p.add_argument("--out", required=True, help="output .safetensors")
    p.add_argument("--trust-pickle", action="store_true", help="allow arbitrary pickles (trusted files only)")
    args = p.parse_args(argv)
    try:
        config = config_module.load(args.config)
        try:
            checkpoint = torch.load(args.checkpoint, map_location="cpu", weights_only=not args.trust_pickle)
        except Exception as e:  # torch.load raises many types for a bad file
            raise ValueError(f"{args.checkpoint}: cannot load: {type(e).__name__}: {str(e).splitlines()[0]}")
        state_dict = state_dict_of(checkpoint, args.checkpoint)
        if is_backbone_only(state_dict):
            model, dropped = convert_backbone(state_dict, config, args.checkpoint, args.seed)
        else:
            tensors, dropped, config = convert(state_dict, config, args.checkpoint)
            model = SphereOcc(config)
            model.load_state_dict(tensors, strict=True)
            model.provenance = "converted from " + os.path.basename(args.checkpoint)
        store.save(args.out, model)
        tensors = model.state_dict()
    except ValueError as e:
        print(f"convert: {e}", file=sys.stderr)
        return 1
    for key, reason in dropped:
        print(f"dropped {key}: {reason}")
    c = model.config
    if c.backbone == "internimage":
        print(f"backbone: InternImage channels {c.internimage_channels}, depths {list(c.internimage_depths)}, "
              f"groups {list(c.internimage_groups)}, mlp_ratio {c.internimage_mlp_ratio:g}, "
              f"layer_scale {'on' if c.internimage_layer_scale is not None else 'off'}, "
              f"post_norm {'on' if c.internimage_post_norm else 'off'}")
    print(f"wrote {len(tensors)} tensors to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
