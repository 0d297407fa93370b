"""The reference's command line: write seeded weights, run a forward pass, dump blocks, count parameters.

  run.py --config tiny --seed 7 --write-weights W.safetensors
  run.py --weights W.safetensors --image pano.png --dump DIR [--dump-blocks]
  run.py --config tiny --seed 7 --synthetic-image --emit           (arrays on stdout)
  run.py --config full --count-params
  run.py --config full --list-tensors                              (name, shape)

--config is a preset (tiny, full, baseline) or a JSON file; with --weights the
configuration comes from the file. Without --weights the model is initialised
from --seed. --synthetic-image draws the input from --seed (the same image as
images.synthetic_image(W, H, seed)); --write-image saves the input (.ppm or
.npy). --dump DIR writes logits and labels (with --dump-blocks every block
boundary tensor, with --blocks A,B only the blocks whose names start with A
or B) as DIR/<name>.npy and DIR/manifest.json (shapes, dtypes, layouts).
--emit writes the same arrays (every block unless --blocks), plus "image"
and "input", to stdout in the format of tools/oracle_io.py, for
tests/support/python_oracle.hpp.
Errors (bad files, sizes, names) print one line naming the file and exit 1.
"""
import argparse
import json
import os
import sys

import numpy as np
import torch

if __package__ in (None, ""):
    sys.path[0] = os.path.dirname(sys.path[0])
    __package__ = "sphereocc_ref"

from . import config as config_module  # noqa: E402
from . import images, init, store  # noqa: E402
from .model import BLOCKS, PER_LEVEL, FrozenBatchNorm2d, SphereOcc, count_parameters  # noqa: E402

LAYOUTS = {
    "image": "H,W,3 uint8 RGB",
    "input": "N,C,H,W float32, BGR minus the caffe mean, std 1",
    "backbone": "N,C,H,W", "fpn": "N,C,H,W", "transfer": "N,C,H,W",
    "reference_points": "N,2 [s_x, s_y] normalised, queries in (z, y, x) order, x fastest",
    "visible": "N bool, queries in (z, y, x) order, x fastest",
    "lifting": "C,X,Y,Z", "csrr": "C,X,Y,Z", "ser": "C,X,Y,Z",
    "csrr_gate": "1,X,Y,Z, the CSRR gain G = N * up(softmax(AvgPool_r(S)))",
    "decoder": "C,X,Y,Z, after the deblock and its skip addition",
    "logits": "C+1,X,Y,Z (stage 0 coarsest)", "labels": "X,Y,Z uint8, argmax of logits.3",
}


def layout_of(name):
    return LAYOUTS[name.split(".")[0]]


def parameter_table(model):
    """Returns: the parameter count report by block, as text."""
    counts = count_parameters(model)
    total = sum(p.numel() for p in model.parameters())
    buffers = sum(b.numel() for m in model.modules() if isinstance(m, FrozenBatchNorm2d) for b in m.buffers())
    lines = [f"{'block':40s} {'parameters':>12s} {'M':>9s}"]
    for block in BLOCKS:
        lines.append(f"{block:40s} {counts[block]:12,d} {counts[block] / 1e6:9.3f}")
        if block in PER_LEVEL:
            for key in sorted(k for k in counts if k.startswith(block + ".")):
                lines.append(f"  {key:38s} {counts[key]:12,d} {counts[key] / 1e6:9.3f}")
    csrr, ser = counts["pts_bbox_head.csrr"], counts["pts_bbox_head.ser"]
    lines.append(f"{'total':40s} {total:12,d} {total / 1e6:9.3f}")
    lines.append(f"{'  without CSRR and SER (baseline)':40s} {total - csrr - ser:12,d} "
                 f"{(total - csrr - ser) / 1e6:9.3f}")
    lines.append(f"{'  CSRR':40s} {csrr:+12,d} {csrr / 1e6:+9.3f}")
    lines.append(f"{'  SER':40s} {ser:+12,d} {ser / 1e6:+9.3f}")
    lines.append(f"frozen BN running statistics (buffers, not counted): {buffers:,d}")
    return "\n".join(lines)


def build_model(args):
    if args.weights:
        config = config_module.load(args.config) if args.config else None
        return store.load(args.weights, config)
    config = config_module.load(args.config or "tiny")
    model = SphereOcc(config)
    init.initialise(model, args.seed)
    return model.eval()


def input_image(args, config):
    if args.synthetic_image:
        return images.synthetic_image(config.image_width, config.image_height, args.seed)
    image = images.read_image(args.image)
    if image.shape[:2] != (config.image_height, config.image_width):
        raise ValueError(f"{args.image}: image is {image.shape[1]}x{image.shape[0]}, the model takes "
                         f"{config.image_width}x{config.image_height} (resize it first)")
    return image


def run_forward(model, image, prefixes):
    """Returns: {name: numpy array}: image, input and the blocks whose names start with one of `prefixes`."""
    arrays = {"image": image}
    x = images.normalise(image, model.config)
    arrays["input"] = x.numpy()

    def record(name, tensor):
        if name.startswith(prefixes):
            arrays[name] = tensor.detach().cpu().numpy().copy()

    with torch.no_grad():
        model(x, record)
    return arrays


def write_dump(directory, arrays, model, source):
    os.makedirs(directory, exist_ok=True)
    manifest = {"config": json.loads(model.config.to_json()), "image": source, "tensors": {}}
    for name, array in arrays.items():
        np.save(os.path.join(directory, name + ".npy"), array)
        manifest["tensors"][name] = {"file": name + ".npy", "shape": list(array.shape),
                                     "dtype": str(array.dtype), "layout": layout_of(name)}
    with open(os.path.join(directory, "manifest.json"), "w", encoding="utf-8") as f:
        json.dump(manifest, f, indent=1)


def emit_arrays(arrays):
    tools = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    sys.path.insert(0, tools)  # tools/oracle_io.py
    from oracle_io import emit, end
    for name, array in arrays.items():
        emit(name, array)
    end()


def main(argv=None):
    p = argparse.ArgumentParser(description="SphereOcc PyTorch reference", epilog=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", help="preset (tiny, full, baseline) or JSON file (default tiny)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--write-weights", metavar="W")
    p.add_argument("--weights", metavar="W")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--image", metavar="IMG", help=".png, .ppm or .npy (uint8 H,W,3 RGB)")
    source.add_argument("--synthetic-image", action="store_true")
    p.add_argument("--write-image", metavar="PATH", help="save the input image (.ppm or .npy)")
    p.add_argument("--dump", metavar="DIR")
    p.add_argument("--dump-blocks", action="store_true")
    p.add_argument("--blocks", metavar="A,B", help="only blocks whose names start with these prefixes")
    p.add_argument("--emit", action="store_true")
    p.add_argument("--count-params", action="store_true")
    p.add_argument("--list-tensors", action="store_true", help="print every weights-file tensor and its shape")
    args = p.parse_args(argv)
    if args.weights and args.write_weights:
        p.error("--weights and --write-weights exclude each other")
    if (args.dump or args.emit) and not (args.image or args.synthetic_image):
        p.error("--dump and --emit need --image or --synthetic-image")
    if args.threads < 1:
        p.error("--threads must be at least 1")
    torch.set_num_threads(args.threads)
    try:
        if (args.count_params or args.list_tensors) and not (args.weights or args.write_weights or args.image
                                                             or args.synthetic_image):
            model = SphereOcc(config_module.load(args.config or "tiny"), device="meta")
            if args.list_tensors:
                for name, tensor in model.state_dict().items():
                    print(name, list(tensor.shape))
            if args.count_params:
                print(parameter_table(model))
            return 0
        model = build_model(args)
        if args.count_params:
            print(parameter_table(model), file=sys.stderr if args.emit else sys.stdout)
        if args.write_weights:
            store.save(args.write_weights, model)
        if args.image or args.synthetic_image:
            image = input_image(args, model.config)
            if args.write_image:
                if args.write_image.lower().endswith(".npy"):
                    np.save(args.write_image, image)
                else:
                    images.write_ppm(args.write_image, image)
            if args.blocks:
                prefixes = tuple(b for b in args.blocks.split(",") if b)
            elif args.dump_blocks or args.emit:
                prefixes = ("",)
            else:
                prefixes = ("logits", "labels")
            arrays = run_forward(model, image, prefixes)
            if args.dump:
                write_dump(args.dump, arrays, model, args.image or f"synthetic seed {args.seed}")
            if args.emit:
                emit_arrays(arrays)
    except (ValueError, OSError) as e:
        print(f"run: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
