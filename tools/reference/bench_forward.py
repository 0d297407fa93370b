"""Times the reference forward pass per stage and reports peak resident memory.

  MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 \
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    flock /tmp/sphereocc-cpu.lock /usr/bin/python3 tools/reference/bench_forward.py --threads 2

PyTorch at its best on CPU: torch.no_grad, `--threads` intra-op threads,
contiguous layout (channels_last for backbone and neck measured no faster on
this machine, docs/reference.md; --channels-last on forces it, auto picks
by a timed trial). The default is the baseline configuration
(ResNet-101-DCN, 2496x512, 200x200x16; --config sphereocc for InternImage-T), seeded weights (or --weights W) and
the seeded synthetic image. Stages are timed between the model's block
boundaries: backbone, FPN, lifting per level (transfer conv + encoder),
CSRR (all levels), SER (all levels), decoder (deblocks and heads).
Medians over --repeat runs after one warm-up run. Peak RSS is the process's
maximum resident set (getrusage), which includes the weights.

--autocast-bf16 runs the forward under torch.autocast("cpu", bfloat16),
PyTorch's own bf16. PyTorch 1.13's CPU autocast cannot run the model as it
is: torchvision's deform_conv2d and group_norm refuse mixed bf16 and float
operands, so for this peer both run in float on float casts of their
operands (the rest of the model as autocast chooses).
"""
import argparse
import os
import resource
import statistics
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sphereocc_ref import config as config_module  # noqa: E402
from sphereocc_ref import images, init, store  # noqa: E402
from sphereocc_ref.model import SphereOcc  # noqa: E402


def stage_of(name):
    """Returns: the stage that ends at block boundary `name`, or None for an inner boundary."""
    head = name.split(".")[0]
    if name == "backbone.c5":
        return "backbone"
    if name == "fpn.p2":
        return "fpn"
    if head == "lifting":
        return f"lifting.{name.split('.')[1]}"
    if head in ("csrr", "ser"):
        return head
    if name == "logits.3":
        return "decoder"
    return None


def autocast_compatible():
    """Makes deform_conv2d and group_norm take autocast's bf16 activations (see the docstring)."""
    import torch.nn.functional as F
    import torchvision
    deform_conv2d, group_norm = torchvision.ops.deform_conv2d, F.group_norm

    def deform_conv2d_float(*args, **kwargs):
        as_float = [a.float() if torch.is_tensor(a) else a for a in args]
        with torch.autocast("cpu", enabled=False):
            return deform_conv2d(*as_float, **{k: v.float() if torch.is_tensor(v) else v for k, v in kwargs.items()})

    torchvision.ops.deform_conv2d = deform_conv2d_float
    F.group_norm = lambda x, *args, **kwargs: group_norm(x.float(), *args, **kwargs)


def timed_forward(model, x, autocast=False):
    """Returns: {stage: seconds} of one forward pass."""
    times = {}
    last = [time.perf_counter()]

    def record(name, tensor):
        stage = stage_of(name)
        if stage is not None:
            now = time.perf_counter()
            times[stage] = times.get(stage, 0.0) + now - last[0]
            last[0] = now

    start = time.perf_counter()
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=autocast):
        model(x, record)
    times["total"] = time.perf_counter() - start
    return times


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="baseline")
    p.add_argument("--weights")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--channels-last", choices=("auto", "on", "off"), default="off")
    p.add_argument("--autocast-bf16", action="store_true")
    args = p.parse_args()
    if args.autocast_bf16:
        autocast_compatible()
    torch.set_num_threads(args.threads)
    if args.weights:
        model = store.load(args.weights)
    else:
        model = SphereOcc(config_module.load(args.config))
        init.initialise(model, args.seed)
        model.eval()
    c = model.config
    x = images.normalise(images.synthetic_image(c.image_width, c.image_height, args.seed), c)
    rss_weights = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    layout = args.channels_last
    if layout == "auto":
        trial = {}
        for mode in ("off", "on"):
            memory_format = torch.channels_last if mode == "on" else torch.contiguous_format
            model.img_backbone.to(memory_format=memory_format)
            model.img_neck.to(memory_format=memory_format)
            xi = x.contiguous(memory_format=memory_format)
            with torch.no_grad():
                for _ in range(2):  # the second run is timed: the first pays one-time setup
                    start = time.perf_counter()
                    model.img_neck(model.img_backbone(xi))
                    trial[mode] = time.perf_counter() - start
        layout = min(trial, key=trial.get)
        print(f"channels_last trial (backbone + FPN): off {trial['off']:.3f} s, on {trial['on']:.3f} s")
    memory_format = torch.channels_last if layout == "on" else torch.contiguous_format
    model.img_backbone.to(memory_format=memory_format)
    model.img_neck.to(memory_format=memory_format)
    x = x.contiguous(memory_format=memory_format)

    timed_forward(model, x, args.autocast_bf16)
    runs = [timed_forward(model, x, args.autocast_bf16) for _ in range(args.repeat)]
    rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    print(f"config {args.weights or args.config}: {c.backbone_name()}, {c.image_width}x{c.image_height}, output "
          f"{'x'.join(map(str, c.output_size()))}, CSRR {'on' if c.csrr else 'off'}, SER {'on' if c.ser else 'off'}, "
          f"padding {c.padding}")
    print(f"torch {torch.__version__}, {args.threads} threads, channels_last {layout}, "
          f"{'autocast bf16' if args.autocast_bf16 else 'float32'}, "
          f"median of {args.repeat} runs after 1 warm-up")
    order = ["backbone", "fpn"] + [f"lifting.{l}" for l in range(c.levels)] + ["csrr", "ser", "decoder", "total"]
    for stage in order:
        if stage in runs[0]:
            values = [r[stage] for r in runs]
            print(f"{stage:12s} {statistics.median(values) * 1e3:10.1f} ms   (min {min(values) * 1e3:.1f})")
    print(f"peak RSS {rss_peak:.0f} MiB (after building the model: {rss_weights:.0f} MiB)")


if __name__ == "__main__":
    main()
