"""PyTorch checkpoint (upstream SurroundOcc / mmdet naming) -> our safetensors.

Usage: convert.py CHECKPOINT --config tiny|full|baseline|cfg.json --out W.safetensors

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
"""
import argparse
import os
import re
import sys

import torch

if __package__ in (None, ""):
    sys.path[0] = __import__("os").path.dirname(sys.path[0])
    __package__ = "sphereocc_ref"

from . import config as config_module  # noqa: E402
from . import store  # noqa: E402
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


def convert(state_dict, config, source):
    """Returns: ({our name: float32 tensor}, [(upstream name, reason)] dropped).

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
    store.check_names(SphereOcc(config, device="meta"), tensors, source)
    return tensors, dropped


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("checkpoint")
    p.add_argument("--config", required=True, help="preset (tiny, full, baseline) or JSON file")
    p.add_argument("--out", required=True, help="output .safetensors")
    p.add_argument("--trust-pickle", action="store_true", help="allow arbitrary pickles (trusted files only)")
    args = p.parse_args(argv)
    try:
        config = config_module.load(args.config)
        try:
            checkpoint = torch.load(args.checkpoint, map_location="cpu", weights_only=not args.trust_pickle)
        except Exception as e:  # torch.load raises many types for a bad file
            raise ValueError(f"{args.checkpoint}: cannot load: {type(e).__name__}: {str(e).splitlines()[0]}")
        tensors, dropped = convert(state_dict_of(checkpoint, args.checkpoint), config, args.checkpoint)
        model = SphereOcc(config)
        model.load_state_dict(tensors, strict=True)
        model.provenance = "converted from " + os.path.basename(args.checkpoint)
        store.save(args.out, model)
    except ValueError as e:
        print(f"convert: {e}", file=sys.stderr)
        return 1
    for key, reason in dropped:
        print(f"dropped {key}: {reason}")
    print(f"wrote {len(tensors)} tensors to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
